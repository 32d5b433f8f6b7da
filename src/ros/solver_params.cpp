#include <sbd_cloth/ros/parameters.h>
#include <sbd_cloth/ros/solver_params.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

namespace sbd_cloth {
namespace {

using XmlRpc::XmlRpcValue;

/// SolverOptions field (as validate() names it) -> parameter key.
constexpr std::pair<const char*, const char*> kOptionKeys[] = {
    {"substeps", "solver/substeps"},
    {"iterations", "solver/iterations"},
    {"max_speed", "solver/max_speed"},
    {"threads", "solver/threads"},
    {"gravity", "solver/gravity"},
    {"areal_density", "material/areal_density"},
    {"stretch_compliance", "material/stretch_compliance"},
    {"shear_compliance", "material/shear_compliance"},
    {"normalize_stretch", "material/normalize_stretch"},
    {"normalize_shear", "material/normalize_shear"},
    {"strain_damping", "damping/strain"},
    {"deformation_damping", "damping/deformation"},
    {"air_drag", "damping/air_drag"},
    {"collision_thickness", "contact/thickness"},
    {"bending.model", "bending/model"},
    {"bending.loose_level", "bending/loose_level"},
    {"bending.tight_level", "bending/tight_level"},
    {"bending.level_span", "bending/level_span"},
    {"bending.tight_level_offset", "bending/tight_level_offset"},
    {"bending.pin_ring", "bending/pin_ring"},
    {"bending.spring_compliance", "bending/spring_compliance"},
    {"bending.bending_compliance", "bending/bending_compliance"},
};

bool isNumber(const XmlRpcValue& value) {
  return value.getType() == XmlRpcValue::TypeInt || value.getType() == XmlRpcValue::TypeDouble;
}

double toDouble(const XmlRpcValue& value) {
  return value.getType() == XmlRpcValue::TypeInt ? static_cast<double>(static_cast<const int&>(value))
                                                 : static_cast<const double&>(value);
}

std::string fieldKey(const std::string& prefix, const std::string& field) { return prefix + "/" + field; }

double numberField(XmlRpcValue& map, const std::string& prefix, const std::string& field,
                   const std::string& meaning) {
  const XmlRpcValue& value = map[field];
  if (!isNumber(value)) {
    throw ParameterError(fieldKey(prefix, field) + ": expected a number " + meaning + ", got " +
                         describeValue(value));
  }
  return toDouble(value);
}

Vec3 vectorField(XmlRpcValue& map, const std::string& prefix, const std::string& field, const Vec3& fallback,
                 const std::string& meaning) {
  if (!map.hasMember(field)) return fallback;
  const XmlRpcValue& value = map[field];
  const std::string expected = "a list of 3 numbers " + meaning;
  if (value.getType() != XmlRpcValue::TypeArray || value.size() != 3) {
    throw ParameterError(fieldKey(prefix, field) + ": expected " + expected + ", got " +
                         describeValue(value));
  }
  Vec3 result;
  for (int i = 0; i < 3; ++i) {
    if (!isNumber(value[i]) || !std::isfinite(toDouble(value[i]))) {
      throw ParameterError(fieldKey(prefix, field) + ": expected " + expected + " (finite), but element " +
                           std::to_string(i) + " is " + describeValue(value[i]));
    }
    result[i] = toDouble(value[i]);
  }
  return result;
}

/// A required number with a lower bound: `> minimum` (strict) or `>= minimum`.
double boundedField(XmlRpcValue& map, const std::string& prefix, const std::string& field, double minimum,
                    bool strict, const char* unit, const double* fallback) {
  std::ostringstream meaning;
  meaning << (strict ? "> " : ">= ") << minimum << (unit[0] ? " " : "") << unit;
  if (!map.hasMember(field)) {
    if (fallback) return *fallback;
    throw ParameterError(fieldKey(prefix, field) + ": required (a number " + meaning.str() + ")");
  }
  const double value = numberField(map, prefix, field, meaning.str());
  if (!std::isfinite(value) || (strict ? value <= minimum : value < minimum)) {
    std::ostringstream message;
    message << fieldKey(prefix, field) << ": expected a finite number " << meaning.str() << ", got " << value;
    throw ParameterError(message.str());
  }
  return value;
}

Isometry3 poseFromCenterRpy(const Vec3& center, const Vec3& rpy) {
  Isometry3 pose = Isometry3::Identity();
  pose.linear() = (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
                   Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
                      .toRotationMatrix();
  pose.translation() = center;
  return pose;
}

Obstacle parseObstacle(XmlRpcValue& map, const std::string& prefix) {
  if (map.getType() != XmlRpcValue::TypeStruct) {
    throw ParameterError(prefix + ": expected a map {type: plane|sphere|box|capsule, ...}, got " +
                         describeValue(map));
  }
  if (!map.hasMember("type")) {
    throw ParameterError(prefix + "/type: required, one of 'plane', 'sphere', 'box', 'capsule'");
  }
  if (map["type"].getType() != XmlRpcValue::TypeString) {
    throw ParameterError(prefix + "/type: expected one of 'plane', 'sphere', 'box', 'capsule', got " +
                         describeValue(map["type"]));
  }
  const std::string type = static_cast<std::string&>(map["type"]);
  std::vector<std::string> allowed;
  if (type == "plane") {
    allowed = {"type", "point", "normal", "friction"};
  } else if (type == "sphere") {
    allowed = {"type", "center", "radius", "friction"};
  } else if (type == "box") {
    allowed = {"type", "center", "rpy", "half_extents", "friction"};
  } else if (type == "capsule") {
    allowed = {"type", "center", "rpy", "half_length", "radius", "friction"};
  } else {
    throw ParameterError(prefix + "/type: expected one of 'plane', 'sphere', 'box', 'capsule', got " +
                         describeValue(map["type"]));
  }
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it->first) == allowed.end()) {
      std::string list;
      for (const std::string& name : allowed) list += (list.empty() ? "" : ", ") + name;
      throw ParameterError(fieldKey(prefix, it->first) + ": not a field of a " + type +
                           " (its fields: " + list + ")");
    }
  }
  const double default_friction = 0.5;
  const double friction = boundedField(map, prefix, "friction", 0.0, false, "", &default_friction);
  const Vec3 center = vectorField(map, prefix, "center", Vec3::Zero(), "[x, y, z] in m");
  const Vec3 rpy = vectorField(map, prefix, "rpy", Vec3::Zero(), "[roll, pitch, yaw] in rad");
  Obstacle obstacle;
  if (type == "plane") {
    const Vec3 point = vectorField(map, prefix, "point", Vec3::Zero(), "[x, y, z] in m");
    const Vec3 normal = vectorField(map, prefix, "normal", Vec3::UnitZ(), "[x, y, z], not zero");
    if (normal.norm() < 1e-12) {
      throw ParameterError(fieldKey(prefix, "normal") + ": expected a non-zero vector, got " +
                           formatVec(normal));
    }
    obstacle = Obstacle::plane(point, normal, friction);
  } else if (type == "sphere") {
    obstacle =
        Obstacle::sphere(center, boundedField(map, prefix, "radius", 0.0, true, "m", nullptr), friction);
  } else if (type == "box") {
    const Vec3 half_extents =
        vectorField(map, prefix, "half_extents", Vec3::Zero(), "[x, y, z] in m, each > 0");
    if (!map.hasMember("half_extents") || !(half_extents.array() > 0.0).all()) {
      throw ParameterError(fieldKey(prefix, "half_extents") +
                           ": expected a list of 3 numbers > 0 in m, got " +
                           (map.hasMember("half_extents") ? describeValue(map["half_extents"]) : "nothing"));
    }
    obstacle = Obstacle::box(poseFromCenterRpy(center, rpy), half_extents, friction);
  } else {
    const double half_length = boundedField(map, prefix, "half_length", 0.0, false, "m", nullptr);
    const double radius = boundedField(map, prefix, "radius", 0.0, true, "m", nullptr);
    obstacle = Obstacle::capsule(poseFromCenterRpy(center, rpy), half_length, radius, friction);
  }
  const std::string problem = obstacle.validate();
  if (!problem.empty()) throw ParameterError(prefix + ": " + problem);
  return obstacle;
}

}  // namespace

std::string solverOptionKey(const std::string& field) {
  for (const auto& [name, key] : kOptionKeys) {
    if (field == name) return key;
  }
  return "";
}

std::string solverProblemAsParameterError(const ros::NodeHandle& nh, const std::string& problem,
                                          const SolverOptions& options) {
  const std::size_t must = problem.find(" must be ");
  const std::string key = must == std::string::npos ? "" : solverOptionKey(problem.substr(0, must));
  if (key.empty()) return nh.getNamespace() + ": " + problem;
  std::string rest = problem.substr(must + std::string(" must be ").size());
  // validate() names other options in its dotted form ("bending.loose_level"): use the parameter keys.
  for (const auto& [name, other_key] : kOptionKeys) {
    const std::string dotted = name;
    for (std::size_t at = rest.find(dotted); at != std::string::npos; at = rest.find(dotted, at + 1)) {
      rest.replace(at, dotted.size(), other_key);
    }
  }
  std::string message = fullKey(nh, key) + ": expected " + rest;
  if (key == "solver/gravity" && rest.find(", got") == std::string::npos) {
    message += ", got " + formatVec(options.gravity);
  }
  return message;
}

SolverOptions loadSolverOptions(const ros::NodeHandle& nh) {
  SolverOptions o;
  o.substeps = readInt(nh, "solver/substeps", o.substeps, "(substeps per tick, >= 1)");
  o.iterations = readInt(nh, "solver/iterations", o.iterations, "(iterations per substep, >= 1)");
  o.max_speed = readDouble(nh, "solver/max_speed", o.max_speed, "(> 0, in m/s)");
  o.threads = readInt(nh, "solver/threads", o.threads, "(solver threads, >= 0; 0 = all cores)");
  const std::vector<double> gravity = readDoubleList(
      nh, "solver/gravity", 3, {o.gravity.x(), o.gravity.y(), o.gravity.z()}, "[x, y, z] in m/s^2");
  o.gravity = Vec3(gravity[0], gravity[1], gravity[2]);
  o.areal_density = readDouble(nh, "material/areal_density", o.areal_density, "(> 0, in kg/m^2)");
  o.stretch_compliance =
      readDouble(nh, "material/stretch_compliance", o.stretch_compliance, "(>= 0, in m/N)");
  o.shear_compliance = readDouble(nh, "material/shear_compliance", o.shear_compliance, "(>= 0, in m/N)");
  o.normalize_stretch = readBool(nh, "material/normalize_stretch", o.normalize_stretch, "");
  o.normalize_shear = readBool(nh, "material/normalize_shear", o.normalize_shear, "");
  o.strain_damping = readDouble(nh, "damping/strain", o.strain_damping, "(>= 0, in s)");
  o.deformation_damping = readDouble(nh, "damping/deformation", o.deformation_damping, "(>= 0, in 1/s)");
  o.air_drag = readDouble(nh, "damping/air_drag", o.air_drag, "(>= 0, in 1/s)");
  o.collision_thickness = readDouble(nh, "contact/thickness", o.collision_thickness, "(>= 0, in m)");

  BendingOptions& b = o.bending;
  const std::string model_name = readString(nh, "bending/model", bendingModelName(b.model),
                                            "(none, crossover, dihedral, isometric, adaptive or lod)");
  const std::optional<BendingModel> model = parseBendingModel(model_name);
  if (!model) {
    throw ParameterError(fullKey(nh, "bending/model") +
                         ": expected one of 'none', 'crossover', 'dihedral', 'isometric', 'adaptive', 'lod', "
                         "got the string '" +
                         model_name + "'");
  }
  b.model = *model;
  b.loose_level = readInt(nh, "bending/loose_level", b.loose_level, "(0 = automatic, or >= 2)");
  b.tight_level = readInt(nh, "bending/tight_level", b.tight_level, "(0 = automatic, or > loose_level)");
  b.level_span = readDouble(nh, "bending/level_span", b.level_span, "(> 0, fraction of the rest diagonal)");
  b.tight_level_offset = readInt(nh, "bending/tight_level_offset", b.tight_level_offset, "(>= 1)");
  b.pin_ring = readInt(nh, "bending/pin_ring", b.pin_ring, "(>= 0 rings around a held vertex)");
  b.spring_compliance = readDouble(nh, "bending/spring_compliance", b.spring_compliance, "(>= 0, in m/N)");
  b.bending_compliance = readDouble(nh, "bending/bending_compliance", b.bending_compliance, "(>= 0)");
  b.compression_springs = readBool(nh, "bending/compression_springs", b.compression_springs, "");

  const std::string problems = o.validate();
  if (!problems.empty()) {
    std::istringstream lines(problems);
    std::string line, message;
    while (std::getline(lines, line)) {
      message += (message.empty() ? "" : "; ") + solverProblemAsParameterError(nh, line, o);
    }
    throw ParameterError(message);
  }
  return o;
}

std::vector<Obstacle> loadObstacles(const ros::NodeHandle& nh) {
  XmlRpcValue list;
  if (!nh.getParam("obstacles", list)) return {};
  const std::string key = fullKey(nh, "obstacles");
  if (list.getType() != XmlRpcValue::TypeArray) {
    throw ParameterError(key + ": expected a list of maps {type: plane|sphere|box|capsule, ...}, got " +
                         describeValue(list));
  }
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < list.size(); ++i) {
    obstacles.push_back(parseObstacle(list[i], key + "[" + std::to_string(i) + "]"));
  }
  return obstacles;
}

std::vector<VertexIndex> loadPins(const ros::NodeHandle& nh, std::size_t vertex_count) {
  const std::vector<int> values = readIntList(nh, "pins", "(vertex indices)");
  std::vector<VertexIndex> pins;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] < 0 || static_cast<std::size_t>(values[i]) >= vertex_count) {
      throw ParameterError(fullKey(nh, "pins") + ": expected vertex indices in 0.." +
                           std::to_string(vertex_count - 1) + ", but element " + std::to_string(i) + " is " +
                           std::to_string(values[i]) + " (the cloth has " + std::to_string(vertex_count) +
                           " vertices)");
    }
    if (std::find(pins.begin(), pins.end(), values[i]) == pins.end()) pins.push_back(values[i]);
  }
  return pins;
}

std::string describeSolverOptions(const SolverOptions& o) {
  std::ostringstream out;
  out << o.substeps << " substeps x " << o.iterations << " iteration(s), " << o.threads
      << (o.threads == 0 ? " (all cores)" : "") << " thread(s), gravity " << formatVec(o.gravity)
      << " m/s^2, areal density " << o.areal_density << " kg/m^2, stretch / shear compliance "
      << o.stretch_compliance << " / " << o.shear_compliance << " m/N, damping strain " << o.strain_damping
      << " s, deformation " << o.deformation_damping << " 1/s, air drag " << o.air_drag
      << " 1/s, contact thickness " << o.collision_thickness << " m, bending model "
      << bendingModelName(o.bending.model) << " (pin ring " << o.bending.pin_ring << ")";
  return out.str();
}

}  // namespace sbd_cloth
