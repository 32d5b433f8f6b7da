#include <sbd_cloth/ros/commands.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace sbd_cloth {
namespace {

CommandResult failure(std::string message) {
  CommandResult result;
  result.message = std::move(message);
  return result;
}

CommandResult success(std::string message, std::vector<VertexIndex> vertices) {
  CommandResult result;
  result.success = true;
  result.message = std::move(message);
  std::sort(vertices.begin(), vertices.end());
  result.vertices = std::move(vertices);
  return result;
}

std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// Elements of `a` not in `b`; both ascending.
std::vector<VertexIndex> difference(const std::vector<VertexIndex>& a, const std::vector<VertexIndex>& b) {
  std::vector<VertexIndex> result;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(result));
  return result;
}

std::string vertexCount(std::size_t n) { return std::to_string(n) + (n == 1 ? " vertex" : " vertices"); }

std::string graspCount(std::size_t n) { return std::to_string(n) + (n == 1 ? " grasp" : " grasps"); }

}  // namespace

std::string actionName(std::uint8_t action) {
  switch (action) {
    case ClothCommand::PIN:
      return "PIN";
    case ClothCommand::UNPIN:
      return "UNPIN";
    case ClothCommand::GRASP:
      return "GRASP";
    case ClothCommand::RELEASE:
      return "RELEASE";
    default:
      return "action " + std::to_string(action);
  }
}

std::string prepareCommand(const ClothCommand& command, std::size_t vertex_count,
                           const std::string& cloth_frame, const FrameLookup& lookup,
                           PreparedCommand* prepared) {
  *prepared = PreparedCommand();
  const std::uint8_t action = command.action;
  if (action < ClothCommand::PIN || action > ClothCommand::RELEASE) {
    return "unknown action " + std::to_string(action) +
           ": expected 1 (PIN), 2 (UNPIN), 3 (GRASP) or 4 (RELEASE)";
  }
  prepared->action = action;
  prepared->grasp_id = command.grasp_id;
  prepared->follow_frame = command.follow_frame;
  if (action == ClothCommand::RELEASE) return "";  // only grasp_id matters; checked against the grasps

  if (action == ClothCommand::GRASP) {
    if (command.grasp_id.empty()) return "GRASP needs a grasp_id (a unique name for the new grasp)";
    if (command.follow_frame.empty()) {
      return "GRASP needs a follow_frame (the tf frame the grasped vertices follow)";
    }
  }
  if (!command.vertices.empty()) {
    for (const std::int32_t v : command.vertices) {
      if (v < 0 || static_cast<std::size_t>(v) >= vertex_count) {
        return "vertex index " + std::to_string(v) + " is out of range: the cloth has " +
               std::to_string(vertex_count) + " vertices (0.." + std::to_string(vertex_count - 1) + ")";
      }
      if (std::find(prepared->vertices.begin(), prepared->vertices.end(), v) == prepared->vertices.end()) {
        prepared->vertices.push_back(v);
      }
    }
  } else {
    const Vec3 point(command.point.x, command.point.y, command.point.z);
    if (!point.allFinite()) return "point " + formatVec(point) + " is not finite";
    if (!std::isfinite(command.radius)) return "radius " + number(command.radius) + " is not finite";
    if (command.radius < 0.0) {
      return "radius " + number(command.radius) +
             " is negative: expected >= 0 m (0 = the vertex nearest to point)";
    }
    prepared->radius = command.radius;
    const std::string& frame = command.header.frame_id;
    if (frame.empty() || frame == cloth_frame) {
      prepared->point = point;
    } else {
      const std::optional<Isometry3> pose = lookup(frame);
      if (!pose) {
        return "header.frame_id '" + frame + "' cannot be transformed to the cloth frame '" + cloth_frame +
               "'";
      }
      prepared->point = *pose * point;
    }
  }
  if (action == ClothCommand::GRASP && command.follow_frame != cloth_frame && !lookup(command.follow_frame)) {
    return "unknown follow_frame '" + command.follow_frame +
           "': tf cannot transform it to the cloth frame '" + cloth_frame + "'";
  }
  return "";
}

std::vector<VertexIndex> selectVertices(const PreparedCommand& command, const std::vector<Vec3>& positions,
                                        const std::string& cloth_frame, std::string* error) {
  error->clear();
  if (!command.vertices.empty()) {
    std::vector<VertexIndex> selection = command.vertices;
    std::sort(selection.begin(), selection.end());
    return selection;
  }
  std::vector<VertexIndex> selection;
  if (command.radius > 0.0) {
    const double r2 = command.radius * command.radius;
    for (std::size_t v = 0; v < positions.size(); ++v) {
      if ((positions[v] - command.point).squaredNorm() <= r2)
        selection.push_back(static_cast<VertexIndex>(v));
    }
  } else {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t v = 0; v < positions.size(); ++v) {
      const double d2 = (positions[v] - command.point).squaredNorm();
      if (d2 < best) {
        best = d2;
        selection.assign(1, static_cast<VertexIndex>(v));
      }
    }
  }
  if (selection.empty()) {
    *error = "no vertex within radius " + number(command.radius) + " m of point " + formatVec(command.point) +
             " (in the cloth frame '" + cloth_frame + "')";
  }
  return selection;
}

ClothCommands::ClothCommands(ClothSolver* solver, std::string cloth_frame)
    : solver_(solver), cloth_frame_(std::move(cloth_frame)) {}

const Grasp* ClothCommands::holderOf(VertexIndex v) const {
  for (const Grasp& grasp : grasps_) {
    const std::vector<VertexIndex>& members = solver_->groupVertices(grasp.group);
    if (std::find(members.begin(), members.end(), v) != members.end()) return &grasp;
  }
  return nullptr;
}

std::vector<VertexIndex> ClothCommands::graspedVertices() const {
  std::vector<VertexIndex> vertices;
  for (const Grasp& grasp : grasps_) {
    const std::vector<VertexIndex>& members = solver_->groupVertices(grasp.group);
    vertices.insert(vertices.end(), members.begin(), members.end());
  }
  std::sort(vertices.begin(), vertices.end());
  return vertices;
}

CommandResult ClothCommands::apply(const PreparedCommand& command, const FrameLookup& lookup) {
  if (command.action == ClothCommand::RELEASE) return release(command.grasp_id);
  if (command.action == ClothCommand::GRASP) {
    for (const Grasp& grasp : grasps_) {
      if (grasp.id == command.grasp_id) {
        return failure("grasp_id '" + command.grasp_id +
                       "' is already in use; RELEASE it first or choose another name");
      }
    }
  }
  std::string error;
  const std::vector<VertexIndex> selection =
      selectVertices(command, solver_->positions(), cloth_frame_, &error);
  if (!error.empty()) return failure(error);
  switch (command.action) {
    case ClothCommand::PIN:
      return pin(selection);
    case ClothCommand::UNPIN:
      return unpin(selection);
    case ClothCommand::GRASP:
      return grasp(command, selection, lookup);
    default:
      return failure("unknown action " + std::to_string(command.action) +
                     ": expected 1 (PIN), 2 (UNPIN), 3 (GRASP) or 4 (RELEASE)");
  }
}

CommandResult ClothCommands::pin(const std::vector<VertexIndex>& selection) {
  for (const VertexIndex v : selection) {
    if (const Grasp* holder = holderOf(v)) {
      return failure("vertex " + std::to_string(v) + " is held by grasp '" + holder->id +
                     "'; RELEASE it before PIN");
    }
  }
  const std::vector<VertexIndex> before = solver_->pinnedVertices();
  try {
    for (const VertexIndex v : selection) solver_->pin(v);
  } catch (const std::exception& e) {
    // Undo the part that was applied, so that a refused command changes nothing.
    for (const VertexIndex v : difference(solver_->pinnedVertices(), before)) {
      if (solver_->isPinned(v)) solver_->unpin(v);
    }
    return failure(std::string("PIN refused by the solver: ") + e.what());
  }
  const std::vector<VertexIndex> added = difference(solver_->pinnedVertices(), before);
  const std::string message =
      added.empty() ? "the selected vertices were already pinned" : "pinned " + vertexCount(added.size());
  return success(message, added);
}

CommandResult ClothCommands::unpin(const std::vector<VertexIndex>& selection) {
  for (const VertexIndex v : selection) {
    if (const Grasp* holder = holderOf(v)) {
      return failure("vertex " + std::to_string(v) + " is held by grasp '" + holder->id +
                     "', not by a pin; RELEASE it instead");
    }
  }
  const std::vector<VertexIndex> before = solver_->pinnedVertices();
  try {
    for (const VertexIndex v : selection) {
      if (solver_->isPinned(v)) solver_->unpin(v);
    }
  } catch (const std::exception& e) {
    return failure(std::string("UNPIN refused by the solver: ") + e.what());
  }
  const std::vector<VertexIndex> freed = difference(before, solver_->pinnedVertices());
  const std::string message =
      freed.empty() ? "none of the selected vertices was pinned" : "freed " + vertexCount(freed.size());
  return success(message, freed);
}

CommandResult ClothCommands::grasp(const PreparedCommand& command, const std::vector<VertexIndex>& selection,
                                   const FrameLookup& lookup) {
  for (const VertexIndex v : selection) {
    if (solver_->isPinned(v)) {
      return failure("vertex " + std::to_string(v) + " is pinned; UNPIN it before GRASP");
    }
    if (const Grasp* holder = holderOf(v)) {
      return failure("vertex " + std::to_string(v) + " is already held by grasp '" + holder->id + "'");
    }
  }
  const std::optional<Isometry3> pose = command.follow_frame == cloth_frame_
                                            ? std::optional<Isometry3>(Isometry3::Identity())
                                            : lookup(command.follow_frame);
  if (!pose) {
    return failure("unknown follow_frame '" + command.follow_frame +
                   "': tf cannot transform it to the cloth frame '" + cloth_frame_ + "'");
  }
  Grasp grasp;
  try {
    grasp.group = solver_->addKinematicGroup(selection, *pose);
  } catch (const std::exception& e) {
    return failure(std::string("GRASP refused by the solver: ") + e.what());
  }
  grasp.id = command.grasp_id;
  grasp.follow_frame = command.follow_frame;
  grasp.pose = *pose;
  grasps_.push_back(grasp);
  std::vector<VertexIndex> held = solver_->groupVertices(grasp.group);
  const std::string message = "grasp '" + grasp.id + "' holds " + vertexCount(held.size()) + ", following '" +
                              grasp.follow_frame + "'";
  return success(message, std::move(held));
}

CommandResult ClothCommands::release(const std::string& grasp_id) {
  std::vector<VertexIndex> released;
  std::size_t released_grasps = 0;
  for (auto it = grasps_.begin(); it != grasps_.end();) {
    if (!grasp_id.empty() && it->id != grasp_id) {
      ++it;
      continue;
    }
    const std::vector<VertexIndex>& members = solver_->groupVertices(it->group);
    released.insert(released.end(), members.begin(), members.end());
    solver_->removeKinematicGroup(it->group);
    it = grasps_.erase(it);
    ++released_grasps;
  }
  if (!grasp_id.empty() && released_grasps == 0) {
    std::string active;
    for (const Grasp& grasp : grasps_) active += (active.empty() ? "'" : ", '") + grasp.id + "'";
    return failure("unknown grasp_id '" + grasp_id + "' to RELEASE (" +
                   (active.empty() ? std::string("no active grasp") : "active grasps: " + active) + ")");
  }
  std::string message;
  if (released_grasps == 0) {
    message = "no grasp to release";
  } else if (!grasp_id.empty()) {
    message = "released grasp '" + grasp_id + "' (" + vertexCount(released.size()) + ")";
  } else {
    message = "released " + graspCount(released_grasps) + " (" + vertexCount(released.size()) + ")";
  }
  return success(message, std::move(released));
}

void ClothCommands::reset(const std::vector<Vec3>& positions, const std::vector<VertexIndex>& pins) {
  for (const Grasp& grasp : grasps_) solver_->removeKinematicGroup(grasp.group);
  grasps_.clear();
  for (const VertexIndex v : solver_->pinnedVertices()) {
    if (solver_->isPinned(v)) solver_->unpin(v);  // a pin patch is freed as a whole
  }
  solver_->setPositions(positions);
  for (const VertexIndex v : pins) solver_->pin(v);
}

}  // namespace sbd_cloth
