#include <sbd_cloth/core/material_presets.h>
#include <sbd_cloth/core/obstacle_mesh.h>
#include <sbd_cloth/ros/mesh_params.h>
#include <sbd_cloth/ros/parameters.h>
#include <sbd_cloth/ros/solver_params.h>

#include <algorithm>
#include <cctype>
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
    {"stretch_limit", "solver/stretch_limit"},
    {"implicit_rigidity", "solver/implicit_rigidity"},
    {"threads", "solver/threads"},
    {"gravity", "solver/gravity"},
    {"areal_density", "material/areal_density"},
    {"stretch_compliance", "material/stretch_compliance"},
    {"shear_compliance", "material/shear_compliance"},
    {"bending_rigidity", "material/bending_rigidity"},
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
    {"self_collision.thickness", "self_collision/thickness"},
    {"self_collision.friction", "self_collision/friction"},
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

/// A string field; `fallback` when not set.
std::string stringField(XmlRpcValue& map, const std::string& prefix, const std::string& field,
                        const std::string& fallback, const std::string& meaning) {
  if (!map.hasMember(field)) return fallback;
  if (map[field].getType() != XmlRpcValue::TypeString) {
    throw ParameterError(fieldKey(prefix, field) + ": expected " + meaning + ", got " + describeValue(map[field]));
  }
  return static_cast<std::string&>(map[field]);
}

/// `scale`: one number > 0 for all axes, or [x, y, z] each > 0.
Vec3 scaleField(XmlRpcValue& map, const std::string& prefix) {
  if (!map.hasMember("scale")) return Vec3::Ones();
  const XmlRpcValue& value = map["scale"];
  Vec3 scale = Vec3::Ones();
  if (isNumber(value)) {
    scale = Vec3::Constant(toDouble(value));
  } else {
    scale = vectorField(map, prefix, "scale", Vec3::Ones(), "[x, y, z], each > 0, or one number > 0");
  }
  if (!scale.allFinite() || !(scale.array() > 0.0).all()) {
    throw ParameterError(fieldKey(prefix, "scale") + ": expected a number > 0 or a list of 3 numbers > 0, got " +
                         describeValue(value));
  }
  return scale;
}

constexpr char kObstacleTypes[] = "'plane', 'sphere', 'box', 'capsule', 'mesh'";

ObstacleSpec parseObstacle(XmlRpcValue& map, const std::string& prefix, std::size_t index) {
  if (map.getType() != XmlRpcValue::TypeStruct) {
    throw ParameterError(prefix + ": expected a map {type: plane|sphere|box|capsule|mesh, ...}, got " +
                         describeValue(map));
  }
  if (!map.hasMember("type")) {
    throw ParameterError(prefix + "/type: required, one of " + kObstacleTypes);
  }
  if (map["type"].getType() != XmlRpcValue::TypeString) {
    throw ParameterError(prefix + "/type: expected one of " + kObstacleTypes + ", got " +
                         describeValue(map["type"]));
  }
  const std::string type = static_cast<std::string&>(map["type"]);
  std::vector<std::string> allowed;
  if (type == "plane") {
    allowed = {"type", "point", "normal"};
  } else if (type == "sphere") {
    allowed = {"type", "center", "radius"};
  } else if (type == "box") {
    allowed = {"type", "center", "rpy", "half_extents"};
  } else if (type == "capsule") {
    allowed = {"type", "center", "rpy", "half_length", "radius"};
  } else if (type == "mesh") {
    allowed = {"type", "file", "scale", "center", "rpy"};
  } else {
    throw ParameterError(prefix + "/type: expected one of " + kObstacleTypes + ", got " +
                         describeValue(map["type"]));
  }
  allowed.insert(allowed.end(), {"friction", "padding", "name", "frame"});
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it->first) == allowed.end()) {
      std::string list;
      for (const std::string& name : allowed) list += (list.empty() ? "" : ", ") + name;
      throw ParameterError(fieldKey(prefix, it->first) + ": not a field of a " + type +
                           " (its fields: " + list + ")");
    }
  }
  ObstacleSpec spec;
  spec.name = stringField(map, prefix, "name", "obstacle_" + std::to_string(index), "a string (the name in ~state)");
  if (spec.name.empty()) throw ParameterError(fieldKey(prefix, "name") + ": expected a non-empty string, got ''");
  spec.frame = stringField(map, prefix, "frame", "", "a tf frame name (a string)");
  if (map.hasMember("frame")) {
    const std::string problem = frameNameProblem(spec.frame);
    if (!problem.empty()) {
      throw ParameterError(fieldKey(prefix, "frame") + ": expected a tf frame name (" + problem + "), got '" +
                           spec.frame + "'");
    }
  }
  const double default_friction = 0.5;
  const double friction = boundedField(map, prefix, "friction", 0.0, false, "", &default_friction);
  const double default_padding = 0.0;
  const double padding = boundedField(map, prefix, "padding", 0.0, false, "m", &default_padding);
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
  } else if (type == "capsule") {
    const double half_length = boundedField(map, prefix, "half_length", 0.0, false, "m", nullptr);
    const double radius = boundedField(map, prefix, "radius", 0.0, true, "m", nullptr);
    obstacle = Obstacle::capsule(poseFromCenterRpy(center, rpy), half_length, radius, friction);
  } else {
    if (!map.hasMember("file")) {
      throw ParameterError(fieldKey(prefix, "file") +
                           ": required for a mesh (a path, file:// or package://<package>/<path> URL)");
    }
    const std::string file = stringField(map, prefix, "file", "", "a path or package://<package>/<path> URL");
    const std::string path = resolveMeshPath(file, fieldKey(prefix, "file"));
    const Vec3 scale = scaleField(map, prefix);
    try {
      obstacle = Obstacle::triangleMesh(poseFromCenterRpy(center, rpy), loadTriangleMeshFile(path, scale), friction);
    } catch (const std::runtime_error& e) {
      throw ParameterError(fieldKey(prefix, "file") + ": " + e.what());
    }
  }
  obstacle.padding = padding;
  const std::string problem = obstacle.validate();
  if (!problem.empty()) throw ParameterError(prefix + ": " + problem);
  spec.obstacle = obstacle;
  return spec;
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
  o.stretch_limit =
      readDouble(nh, "solver/stretch_limit", o.stretch_limit, "(> 1, times the rest length, or 0 = off)");
  o.threads = readInt(nh, "solver/threads", o.threads, "(solver threads, >= 0; 0 = all cores)");
  o.implicit_rigidity = readBool(nh, "solver/implicit_rigidity", o.implicit_rigidity,
                                 "(the bending rigidity solved implicitly beyond the explicit step's range)");
  const std::vector<double> gravity = readDoubleList(
      nh, "solver/gravity", 3, {o.gravity.x(), o.gravity.y(), o.gravity.z()}, "[x, y, z] in m/s^2");
  o.gravity = Vec3(gravity[0], gravity[1], gravity[2]);
  // The preset sets the material first; explicit material keys override it.
  const std::string preset_name =
      readString(nh, "material/preset", materialPresets().front().name, "(" + materialPresetNames() + ")");
  const MaterialPreset* preset = findMaterialPreset(preset_name);
  if (!preset) {
    throw ParameterError(fullKey(nh, "material/preset") + ": expected one of " + materialPresetNames() +
                         ", got the string '" + preset_name + "'");
  }
  applyMaterialPreset(*preset, &o);
  o.areal_density = readDouble(nh, "material/areal_density", o.areal_density, "(> 0, in kg/m^2)");
  o.stretch_compliance =
      readDouble(nh, "material/stretch_compliance", o.stretch_compliance, "(>= 0, in m/N)");
  o.shear_compliance = readDouble(nh, "material/shear_compliance", o.shear_compliance, "(>= 0, in m/N)");
  o.bending_rigidity = readDouble(nh, "material/bending_rigidity", o.bending_rigidity, "(>= 0, in N m)");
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

  SelfCollisionOptions& self = o.self_collision;
  self.enabled = readBool(nh, "self_collision/enabled", self.enabled, "(self-collision on or off)");
  self.thickness = readDouble(nh, "self_collision/thickness", self.thickness,
                              "(>= 0, in m; 0 = half the mean rest edge length)");
  self.friction = readDouble(nh, "self_collision/friction", self.friction, "(>= 0, Coulomb coefficient)");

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

std::string frameNameProblem(const std::string& frame) {
  if (frame.empty()) return "not empty";
  if (frame[0] == '/') return "tf2 frame names do not start with '/'";
  for (const char c : frame) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/'))
      return "letters, digits and _ - . / only";
  }
  return "";
}

std::vector<ObstacleSpec> loadObstacles(const ros::NodeHandle& nh) {
  XmlRpcValue list;
  XmlRpcValue none;
  none.setSize(0);
  declareParameter(nh, "obstacles", none);  // read as a whole: parseObstacle checks each map's fields
  if (!nh.getParam("obstacles", list)) return {};
  const std::string key = fullKey(nh, "obstacles");
  if (list.getType() != XmlRpcValue::TypeArray) {
    throw ParameterError(key + ": expected a list of maps {type: plane|sphere|box|capsule|mesh, ...}, got " +
                         describeValue(list));
  }
  std::vector<ObstacleSpec> obstacles;
  for (int i = 0; i < list.size(); ++i) {
    obstacles.push_back(parseObstacle(list[i], key + "[" + std::to_string(i) + "]", i));
    for (int j = 0; j < i; ++j) {
      if (obstacles[j].name == obstacles.back().name) {
        throw ParameterError(key + "[" + std::to_string(i) + "]/name: '" + obstacles.back().name +
                             "' is already the name of obstacle " + std::to_string(j));
      }
    }
  }
  return obstacles;
}

std::vector<VertexIndex> loadPins(const ros::NodeHandle& nh, std::size_t vertex_count) {
  XmlRpcValue none;
  none.setSize(0);
  declareParameter(nh, "pins", none);  // before readIntList, which would declare it without a default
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
      << o.stretch_compliance << " / " << o.shear_compliance << " m/N, bending rigidity "
      << o.bending_rigidity << " N m (" << (o.implicit_rigidity ? "implicit" : "explicit")
      << " beyond the explicit step's range), damping strain " << o.strain_damping << " s, deformation "
      << o.deformation_damping << " 1/s, air drag " << o.air_drag << " 1/s, stretch limit ";
  if (o.stretch_limit > 0.0)
    out << o.stretch_limit << " x rest length";
  else
    out << "off";
  out << ", contact thickness " << o.collision_thickness << " m, bending model "
      << bendingModelName(o.bending.model) << " (pin ring " << o.bending.pin_ring << "), self-collision ";
  if (o.self_collision.enabled) {
    out << "on (thickness ";
    if (o.self_collision.thickness > 0.0) out << o.self_collision.thickness << " m";
    else out << "automatic";
    out << ", friction " << o.self_collision.friction << ")";
  } else {
    out << "off";
  }
  return out.str();
}

}  // namespace sbd_cloth
