#include <sbd_cloth/core/cloth_solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>

#include "parallel.h"
#include "stages.h"

namespace sbd_cloth {

ClothSolver::ClothSolver(const ClothMesh& mesh, const SolverOptions& options) : options_(options) {
  const std::string problems = options.validate();
  if (!problems.empty()) throw std::invalid_argument("solver options: " + problems);
  validateMesh(mesh, "mesh");
  parallel_ = std::make_unique<TbbChunks>(resolveThreadCount(options.threads));
  topology_ = std::make_unique<MeshTopology>(mesh);

  const std::size_t vertex_count = mesh.vertexCount();
  triangles_ = makeStrainTriangles(mesh);
  masses_.assign(vertex_count, 0.0);
  // Lumped mass: a third of each triangle's mass to each corner. The material area is the rest area.
  for (const StrainTriangleRest& tri : triangles_) {
    for (VertexIndex v : tri.vertices) masses_[v] += options.areal_density * tri.rest_area / 3.0;
  }
  state_.positions = mesh.positions;
  state_.previous_positions = state_.positions;
  state_.velocities.assign(vertex_count, Vec3::Zero());
  state_.inverse_masses.resize(vertex_count);
  holder_.resize(vertex_count);
  for (std::size_t v = 0; v < vertex_count; ++v) {
    total_mass_ += masses_[v];
    state_.inverse_masses[v] = masses_[v] > 0.0 ? 1.0 / masses_[v] : 0.0;
    holder_[v] = masses_[v] > 0.0 ? kFree : kIsolated;
  }
  state_.held_impulse.assign(vertex_count, Vec3::Zero());
  held_force_.assign(vertex_count, Vec3::Zero());
  good_positions_ = state_.positions;
  damping_sums_.resize((vertex_count + kVerticesPerChunk - 1) / kVerticesPerChunk + 1);
  metrics_calculator_ = std::make_unique<MetricsCalculator>(*topology_, mesh.positions, triangles_);
  ring_search_ = std::make_unique<KRingSearch>(*topology_);
  buildStages(mesh);
}

double ClothSolver::selfCollisionThickness() const {
  return options_.self_collision.thickness > 0.0
             ? options_.self_collision.thickness
             : defaultSelfCollisionThickness(topology_->meanRestEdgeLength());
}

const SelfCollision* ClothSolver::selfCollision() const { return self_collision_->detector(); }

ObstacleContacts& ClothSolver::obstacleContacts() { return contacts_->contacts(); }
const ObstacleContacts& ClothSolver::obstacleContacts() const { return contacts_->contacts(); }

// The stages in the order they run (docs/algorithm.md, "Solver stages"). Bending first, so that the strain
// triangles have the last word in each iteration: where a tight spring ends, the triangles then smooth the
// step it leaves instead of the spring undoing them (measured on a 100 x 100 cloth dropped from one corner:
// max edge stretch 1.15 this way, 1.30 the other way round). The fold stops, self-collision and then the
// obstacle contacts last, once per substep: the obstacles have the last word, so a table holds the layer lying
// on it.
void ClothSolver::buildStages(const ClothMesh& mesh) {
  const BendingOptions& bending = options_.bending;
  // One copy of the rest positions and triangles for the stages that keep them.
  const std::shared_ptr<const RestShape> rest = makeRestShape(mesh);
  double rest_area = 0.0;
  for (const StrainTriangleRest& tri : triangles_) rest_area += tri.rest_area;
  switch (bending.model) {
    case BendingModel::kNone:
      break;
    case BendingModel::kCrossover:
      stages_.push_back(std::make_unique<SpringStage>(
          std::make_unique<SpringNetwork>(SpringNetwork::crossover(
              mesh, *topology_, bending.spring_compliance, rest_area, bending.compression_springs)),
          "crossover springs"));
      break;
    case BendingModel::kAdaptive:
    case BendingModel::kLod:
      bending_levels_ = chooseBendingLevels(*topology_, bending);
      stages_.push_back(std::make_unique<SpringStage>(
          std::make_unique<SpringNetwork>(SpringNetwork::rings(*topology_, rest, bending.model,
                                                               bending_levels_, bending.spring_compliance,
                                                               rest_area, bending.compression_springs)),
          bending.model == BendingModel::kLod ? "lod springs" : "adaptive springs"));
      break;
    case BendingModel::kDihedral:
      stages_.push_back(std::make_unique<DihedralStage>(
          makeDihedralElements(interiorEdgeStencils(mesh, *topology_), mesh.positions)));
      break;
    case BendingModel::kIsometric:
      stages_.push_back(std::make_unique<IsometricStage>(
          makeIsometricElements(interiorEdgeStencils(mesh, *topology_), mesh.positions)));
      break;
  }
  for (const auto& stage : stages_) {
    bending_stages_.push_back(stage.get());
    if (const auto* springs = dynamic_cast<const SpringStage*>(stage.get())) springs_ = &springs->network();
  }
  // The physical rigidity after the model's springs or elements (which, for lod, spread load near the pins).
  auto rigidity = std::make_unique<BendingRigidityStage>(std::make_unique<BendingRigidity>(rest, *topology_));
  rigidity_ = rigidity.get();
  stages_.push_back(std::move(rigidity));
  stages_.push_back(std::make_unique<StrainTriangleStage>(triangles_, state_.vertexCount()));
  // After the iterations, before the contacts: no triangle leaves the substep folded over all its neighbours.
  stages_.push_back(std::make_unique<FoldStopStage>(FoldStops(rest, *topology_)));
  auto self_collision = std::make_unique<SelfCollisionStage>(rest, *topology_);
  self_collision_ = self_collision.get();
  stages_.push_back(std::move(self_collision));
  if (options_.self_collision.enabled) self_collision_->enable(selfCollisionThickness());
  // Then no mesh edge leaves the substep stretched beyond options.stretch_limit: after the stops, whose
  // openings move vertices, and after self-collision, whose contacts otherwise had the last word against the
  // cloth. A cloth hanging from one corner gathers to its pin closer than the thickness; contacts holding a
  // boundary vertex three cells from the pin a thickness off edges one and two cells away stretched its edge
  // to 2.14 over 20 steps at 60 x 60 until it went through, and the cloth stayed tangled (docs/results.md).
  // Layers the limit pulls closer than the thickness are still on their sides.
  stages_.push_back(std::make_unique<StretchLimitStage>(*topology_, mesh.positions));
  auto contacts = std::make_unique<ObstacleContactStage>(masses_);
  contacts_ = contacts.get();
  stages_.push_back(std::move(contacts));
}

const SpringNetwork* ClothSolver::springNetwork() const { return springs_; }

const BendingRigidity& ClothSolver::bendingRigidity() const { return rigidity_->rigidity(); }

namespace {

void checkStepLength(double dt, const char* caller) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw std::invalid_argument(std::string(caller) + ": dt must be a positive number of seconds, got " +
                                std::to_string(dt));
}

}  // namespace

double ClothSolver::bendingRigidityRatio(double dt) const {
  checkStepLength(dt, "ClothSolver::bendingRigidityRatio");
  if (!(options_.bending_rigidity > 0.0) || options_.iterations > 1 || options_.implicit_rigidity) return 0.0;
  return bendingRigidity().numericalRatio(options_.bending_rigidity, dt / options_.substeps,
                                          state_.inverse_masses);
}

int ClothSolver::substepsForExactRigidity(double dt) const {
  const double ratio = bendingRigidityRatio(dt);
  if (ratio <= 1.0) return options_.substeps;
  // r ~ h^2 = (dt / substeps)^2: the ratio at one substep is ratio * substeps^2.
  const double ratio_at_one = ratio * options_.substeps * options_.substeps;
  int substeps = static_cast<int>(std::ceil(std::sqrt(ratio_at_one)));
  while (ratio_at_one / (static_cast<double>(substeps) * substeps) > 1.0) ++substeps;  // sqrt's rounding
  return substeps;
}

std::vector<const ConstraintStage*> ClothSolver::stages() const {
  std::vector<const ConstraintStage*> list;
  for (const auto& stage : stages_) list.push_back(stage.get());
  return list;
}

std::size_t ClothSolver::bendingConstraintCount() const {
  std::size_t count = 0;
  for (const ConstraintStage* stage : bending_stages_) count += stage->constraintCount();
  return count;
}

void ClothSolver::setOptions(const SolverOptions& options) {
  const std::string problems = options.validate();
  if (!problems.empty()) throw std::invalid_argument("solver options: " + problems);
  const BendingOptions& now = options_.bending;
  const BendingOptions& next = options.bending;
  if (options.areal_density != options_.areal_density || next.model != now.model ||
      next.loose_level != now.loose_level || next.tight_level != now.tight_level ||
      next.level_span != now.level_span || next.tight_level_offset != now.tight_level_offset ||
      next.pin_ring != now.pin_ring || next.compression_springs != now.compression_springs) {
    throw std::invalid_argument(
        "solver options: areal_density and the bending model, levels, pin ring and spring kind are fixed at "
        "construction");
  }
  const bool spring_compliance_changed = next.spring_compliance != now.spring_compliance;
  if (options.threads != options_.threads)
    parallel_ = std::make_unique<TbbChunks>(resolveThreadCount(options.threads));
  options_ = options;
  if (spring_compliance_changed) {
    for (const auto& stage : stages_) stage->optionsChanged(options_);
  }
  if (options_.self_collision.enabled) self_collision_->enable(selfCollisionThickness());
}

// --- stepping ----------------------------------------------------------------------------------------------

const StepMetrics& ClothSolver::step(double dt) {
  checkStepLength(dt, "step");
  const auto start = std::chrono::steady_clock::now();
  const int substeps = options_.substeps;
  const double h = dt / substeps;
  const long rigidity_iterations_before = rigidity_->implicitIterations();
  self_collision_->beginStep(state_, options_, dt, selfCollisionThickness());
  for (int s = 0; s < substeps; ++s) substep(h, s);
  for (KinematicGroup& group : groups_) group.start_pose = group.target_pose;

  metrics_.recovered = !stateIsFinite();
  ObstacleContacts& contacts = obstacleContacts();
  if (metrics_.recovered) contacts.discardStep();
  contacts.endStep(substeps, h);
  if (metrics_.recovered) {
    // Roll back to the last finite state, at rest, with held vertices where their holders are now.
    ++metrics_.recoveries;
    state_.positions = good_positions_;
    std::fill(state_.velocities.begin(), state_.velocities.end(), Vec3::Zero());
    for (const KinematicGroup& group : groups_) {
      if (!group.active) continue;
      for (std::size_t k = 0; k < group.vertices.size(); ++k) {
        state_.positions[group.vertices[k]] = group.target_pose * group.local_offsets[k];
      }
    }
    std::fill(state_.held_impulse.begin(), state_.held_impulse.end(), Vec3::Zero());
    rigidity_->forgetWarmStart();  // it may hold the step's non-finite moves
  } else {
    // Average constraint force over the step (impulse / (n h^2)) plus the held vertex's own weight.
    const double to_force = 1.0 / (substeps * h * h);
    for (std::size_t v = 0; v < holder_.size(); ++v) {
      if (holder_[v] == kFree || holder_[v] == kIsolated) continue;
      held_force_[v] = state_.held_impulse[v] * to_force + masses_[v] * options_.gravity;
      state_.held_impulse[v].setZero();
    }
  }
  good_positions_ = state_.positions;
  time_ += dt;
  metrics_calculator_->compute(state_.positions, state_.velocities, masses_, &metrics_, parallel_.get());
  metrics_.self_contacts = self_collision_->contacts();
  metrics_.rigidity_iterations =
      static_cast<int>(rigidity_->implicitIterations() - rigidity_iterations_before);
  metrics_.self_collision_time = self_collision_->time();
  metrics_.step_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return metrics_;
}

void ClothSolver::substep(double h, int index) {
  const double fraction = static_cast<double>(index + 1) / options_.substeps;
  predictPositions(h, fraction);
  SubstepContext context;
  context.h = h;
  context.substep = index;
  context.fraction = fraction;
  context.inverse_h2 = 1.0 / (h * h);
  context.damping_over_h = options_.strain_damping / h;
  context.accumulate_lambda = options_.iterations > 1;
  context.options = &options_;
  context.parallel = parallel_.get();
  for (const auto& stage : stages_) stage->beginSubstep(state_, context);
  for (int iteration = 0; iteration < options_.iterations; ++iteration) {
    for (const auto& stage : stages_) {
      if (stage->phase() == StagePhase::kIterated) stage->solve(state_, context);
    }
  }
  for (const auto& stage : stages_) {
    if (stage->phase() == StagePhase::kAfterIterations) stage->solve(state_, context);
  }
  updateVelocities(h);
}

void ClothSolver::predictPositions(double h, double fraction) {
  const Vec3 gravity_step = h * options_.gravity;
  parallel_->forEqualParts(state_.vertexCount(), kVerticesPerChunk,
                           [&](std::size_t, std::size_t begin, std::size_t end) {
                             for (std::size_t v = begin; v < end; ++v) {
                               state_.previous_positions[v] = state_.positions[v];
                               if (state_.inverse_masses[v] > 0.0) {
                                 state_.velocities[v] += gravity_step;
                                 state_.positions[v] += h * state_.velocities[v];
                               }
                             }
                           });
  for (const KinematicGroup& group : groups_) {
    if (!group.active) continue;
    const Isometry3 pose = interpolatePose(group.start_pose, group.target_pose, fraction);
    for (std::size_t k = 0; k < group.vertices.size(); ++k)
      state_.positions[group.vertices[k]] = pose * group.local_offsets[k];
  }
}

// One pass over the vertices derives the velocities, applies the air drag and, when deformation damping is on,
// takes every sum the damping needs; a second pass damps and clamps the speeds. (Six passes did the same work
// before: the per-vertex loops were 13 % of a 100 x 100 step, and the two passes save about half of it.)
void ClothSolver::updateVelocities(double h) {
  const double inverse_h = 1.0 / h;
  const double drag = std::exp(-options_.air_drag * h);
  const bool damp = options_.deformation_damping > 0.0;
  parallel_->forChunks(
      state_.vertexCount(), kVerticesPerChunk, [&](std::size_t chunk, std::size_t begin, std::size_t end) {
        // The sums in locals, stored once a chunk: summed in damping_sums_ itself they went through memory at
        // every vertex, and Eigen's outer product through a stack temporary read back across two stores (a
        // store-forwarding stall per vertex: 7.5 % of the 100 x 100 step). Each entry is computed as Eigen
        // computed it, so the sums are the same to the bit.
        double mass = 0.0;
        Vec3 first_moment = Vec3::Zero(), momentum = Vec3::Zero(), angular_momentum = Vec3::Zero();
        Mat3 second_moment = Mat3::Zero();
        for (std::size_t v = begin; v < end; ++v) {
          Vec3& velocity = state_.velocities[v];
          velocity = (state_.positions[v] - state_.previous_positions[v]) * inverse_h;
          if (state_.inverse_masses[v] == 0.0) continue;
          velocity *= drag;
          if (!damp) {
            clampSpeed(&velocity);
            continue;
          }
          const double m = masses_[v];
          const Vec3 x = state_.positions[v];
          mass += m;
          first_moment += m * x;
          momentum += m * velocity;
          angular_momentum += m * x.cross(velocity);
          const Vec3 weighted = m * x;
          for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i) second_moment(i, j) += weighted[i] * x[j];  // as Eigen's m * (x x^T)
        }
        DampingSums& sums = damping_sums_[chunk];
        sums.mass = mass;
        sums.first_moment = first_moment;
        sums.momentum = momentum;
        sums.angular_momentum = angular_momentum;
        sums.second_moment = second_moment;
      });
  if (damp) applyDeformationDamping(h);
}

// Mueller et al. 2007, "Position Based Dynamics", section 3.5: velocities move towards the best-fit rigid
// motion (centre-of-mass velocity plus angular velocity omega = I^-1 L) of the free vertices, which damps
// deformation without slowing down the cloth as a whole. The fraction 1 - exp(-rate h) makes the damping per
// second independent of the substep length. The sums come from updateVelocities() about the frame's origin and
// are moved to the centre of mass here (parallel-axis theorem: I = tr(S') 1 - S' with S' = S - M c c^T, and
// L = sum m (x cross v) - c cross P); they are taken per chunk of kVerticesPerChunk vertices and the chunks added in chunk
// order, so that they do not depend on the thread count.
void ClothSolver::applyDeformationDamping(double h) {
  const std::size_t vertex_count = state_.vertexCount();
  const std::size_t chunks = (vertex_count + kVerticesPerChunk - 1) / kVerticesPerChunk;
  DampingSums total = damping_sums_[0];
  for (std::size_t c = 1; c < chunks; ++c) {
    total.mass += damping_sums_[c].mass;
    total.first_moment += damping_sums_[c].first_moment;
    total.momentum += damping_sums_[c].momentum;
    total.angular_momentum += damping_sums_[c].angular_momentum;
    total.second_moment += damping_sums_[c].second_moment;
  }
  if (total.mass == 0.0) return;  // no free vertex: nothing to damp or clamp
  const Vec3 center = total.first_moment / total.mass;
  const Vec3 center_velocity = total.momentum / total.mass;
  const Vec3 angular_momentum = total.angular_momentum - center.cross(total.momentum);
  const Mat3 central_second_moment = total.second_moment - total.mass * (center * center.transpose());
  const Mat3 inertia = central_second_moment.trace() * Mat3::Identity() - central_second_moment;
  // A cloth collapsed to a line or a point has a singular inertia tensor; damp towards translation only then.
  const Eigen::LDLT<Mat3> ldlt(inertia);
  Vec3 omega = Vec3::Zero();
  if (ldlt.info() == Eigen::Success && ldlt.isPositive() && inertia.trace() > 0.0) {
    omega = ldlt.solve(angular_momentum);
    if (!omega.allFinite()) omega.setZero();
  }
  const double fraction = 1.0 - std::exp(-options_.deformation_damping * h);
  parallel_->forEqualParts(vertex_count, kVerticesPerChunk,
                           [&](std::size_t, std::size_t begin, std::size_t end) {
                             for (std::size_t v = begin; v < end; ++v) {
                               if (state_.inverse_masses[v] == 0.0) continue;
                               Vec3& velocity = state_.velocities[v];
                               const Vec3 rigid = center_velocity + omega.cross(state_.positions[v] - center);
                               velocity += fraction * (rigid - velocity);
                               clampSpeed(&velocity);
                             }
                           });
}

bool ClothSolver::stateIsFinite() const {
  for (std::size_t v = 0; v < state_.positions.size(); ++v) {
    if (!state_.positions[v].allFinite() || !state_.velocities[v].allFinite()) return false;
  }
  return true;
}

// --- attachments -------------------------------------------------------------------------------------------

void ClothSolver::checkVertex(VertexIndex v) const {
  if (v < 0 || static_cast<std::size_t>(v) >= state_.positions.size()) {
    throw std::out_of_range("vertex " + std::to_string(v) + " does not exist (the cloth has " +
                            std::to_string(state_.positions.size()) + " vertices)");
  }
}

const ClothSolver::KinematicGroup& ClothSolver::checkedGroup(GroupId group) const {
  if (group < 0 || static_cast<std::size_t>(group) >= groups_.size() || !groups_[group].active) {
    throw std::invalid_argument("kinematic group " + std::to_string(group) + " does not exist");
  }
  return groups_[group];
}

void ClothSolver::setHeld(VertexIndex v, int holder) {
  holder_[v] = holder;
  state_.inverse_masses[v] = 0.0;
  state_.velocities[v].setZero();
  state_.held_impulse[v].setZero();
  held_force_[v] = masses_[v] * options_.gravity;
  for (const auto& stage : stages_) stage->heldChanged(v, true);
}

void ClothSolver::release(VertexIndex v) {
  holder_[v] = kFree;
  state_.inverse_masses[v] = 1.0 / masses_[v];
  state_.held_impulse[v].setZero();
  held_force_[v].setZero();
  for (const auto& stage : stages_) stage->heldChanged(v, false);
}

std::vector<VertexIndex> ClothSolver::patch(VertexIndex v) {
  std::vector<VertexIndex> vertices{v};
  if (options_.bending.pin_ring > 0) {
    const std::vector<VertexIndex>& ring = ring_search_->ringsWithin(v, options_.bending.pin_ring);
    vertices.insert(vertices.end(), ring.begin(), ring.end());
  }
  return vertices;
}

void ClothSolver::pin(VertexIndex v) {
  checkVertex(v);
  if (holder_[v] == kIsolated || pin_patches_.count(v) != 0) return;
  if (holder_[v] >= 0) {
    throw std::invalid_argument("vertex " + std::to_string(v) + " is held by kinematic group " +
                                std::to_string(holder_[v]) + "; remove the group before pinning it");
  }
  // The patch holds the free vertices of v's pin ring; vertices already pinned by another patch stay shared,
  // grasped ones stay with their group.
  std::vector<VertexIndex>& held = pin_patches_[v];
  for (VertexIndex u : patch(v)) {
    if (holder_[u] == kFree) setHeld(u, kPinned);
    if (holder_[u] == kPinned) held.push_back(u);
  }
}

void ClothSolver::unpin(VertexIndex v) {
  checkVertex(v);
  if (holder_[v] >= 0) {
    throw std::invalid_argument("vertex " + std::to_string(v) + " is held by kinematic group " +
                                std::to_string(holder_[v]) + ", not by a pin");
  }
  if (holder_[v] != kPinned) return;
  // Remove every patch containing v, then release what no remaining patch holds.
  std::vector<VertexIndex> candidates;
  for (auto it = pin_patches_.begin(); it != pin_patches_.end();) {
    const std::vector<VertexIndex>& held = it->second;
    if (std::find(held.begin(), held.end(), v) == held.end()) {
      ++it;
      continue;
    }
    candidates.insert(candidates.end(), held.begin(), held.end());
    it = pin_patches_.erase(it);
  }
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  for (VertexIndex u : candidates) {
    bool still_held = false;
    for (const auto& [root, held] : pin_patches_) {
      still_held = still_held || std::find(held.begin(), held.end(), u) != held.end();
    }
    if (!still_held) release(u);
  }
}

bool ClothSolver::isPinned(VertexIndex v) const {
  checkVertex(v);
  return holder_[v] == kPinned;
}

std::vector<VertexIndex> ClothSolver::pinnedVertices() const {
  std::vector<VertexIndex> pinned;
  for (std::size_t v = 0; v < holder_.size(); ++v) {
    if (holder_[v] == kPinned) pinned.push_back(static_cast<VertexIndex>(v));
  }
  return pinned;
}

Vec3 ClothSolver::pinForce(VertexIndex v) const {
  checkVertex(v);
  return holder_[v] == kPinned ? held_force_[v] : Vec3::Zero();
}

GroupId ClothSolver::addKinematicGroup(const std::vector<VertexIndex>& vertices, const Isometry3& pose) {
  if (vertices.empty()) throw std::invalid_argument("kinematic group: the vertex list is empty");
  if (!isFiniteRigidTransform(pose))
    throw std::invalid_argument("kinematic group: the pose is not a finite rigid transform");
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    const VertexIndex v = vertices[k];
    checkVertex(v);
    if (holder_[v] != kFree) {
      const std::string reason = holder_[v] == kPinned ? "is pinned"
                                 : holder_[v] == kIsolated
                                     ? "is in no triangle"
                                     : "is already in group " + std::to_string(holder_[v]);
      throw std::invalid_argument("kinematic group: vertex " + std::to_string(v) + " " + reason);
    }
    if (std::find(vertices.begin(), vertices.begin() + k, v) != vertices.begin() + k) {
      throw std::invalid_argument("kinematic group: vertex " + std::to_string(v) + " is listed twice");
    }
  }
  // The grasp holds a patch, as a pin does: the listed vertices first, then their free ring neighbours.
  std::vector<VertexIndex> members = vertices;
  std::vector<char> member(state_.positions.size(), 0);
  for (VertexIndex v : vertices) member[v] = 1;
  for (VertexIndex v : vertices) {
    for (VertexIndex u : patch(v)) {
      if (holder_[u] == kFree && !member[u]) {
        member[u] = 1;
        members.push_back(u);
      }
    }
  }
  // Reuse a released slot so ids stay small over long sessions of grasp and release.
  GroupId id = 0;
  while (static_cast<std::size_t>(id) < groups_.size() && groups_[id].active) ++id;
  if (static_cast<std::size_t>(id) == groups_.size()) groups_.emplace_back();
  KinematicGroup& group = groups_[id];
  group.active = true;
  group.vertices = members;
  group.local_offsets.clear();
  const Isometry3 inverse = pose.inverse();
  for (VertexIndex v : members) {
    group.local_offsets.push_back(inverse * state_.positions[v]);
    setHeld(v, id);
  }
  group.start_pose = group.target_pose = pose;
  return id;
}

void ClothSolver::setGroupTarget(GroupId group, const Isometry3& pose) {
  checkedGroup(group);
  if (!isFiniteRigidTransform(pose)) {
    throw std::invalid_argument("kinematic group " + std::to_string(group) +
                                ": the target is not a finite rigid transform");
  }
  groups_[group].target_pose = pose;
}

void ClothSolver::removeKinematicGroup(GroupId group) {
  checkedGroup(group);
  KinematicGroup& g = groups_[group];
  for (VertexIndex v : g.vertices) release(v);
  g.active = false;
  g.vertices.clear();
  g.local_offsets.clear();
}

Vec3 ClothSolver::groupForce(GroupId group) const {
  Vec3 force = Vec3::Zero();
  for (VertexIndex v : checkedGroup(group).vertices) force += held_force_[v];
  return force;
}

const std::vector<VertexIndex>& ClothSolver::groupVertices(GroupId group) const {
  return checkedGroup(group).vertices;
}

void ClothSolver::setPositions(const std::vector<Vec3>& positions) {
  if (positions.size() != state_.positions.size()) {
    throw std::invalid_argument("setPositions: got " + std::to_string(positions.size()) + " positions for " +
                                std::to_string(state_.positions.size()) + " vertices");
  }
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (!positions[v].allFinite()) {
      throw std::invalid_argument("setPositions: vertex " + std::to_string(v) +
                                  " has a non-finite coordinate");
    }
  }
  state_.positions = positions;
  state_.previous_positions = positions;
  good_positions_ = positions;
  std::fill(state_.velocities.begin(), state_.velocities.end(), Vec3::Zero());
  rigidity_->forgetWarmStart();
}

void ClothSolver::setObstacles(const std::vector<Obstacle>& obstacles) { obstacleContacts().set(obstacles); }

}  // namespace sbd_cloth
