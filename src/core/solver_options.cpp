#include <sbd_cloth/core/solver_options.h>

#include <cmath>
#include <sstream>
#include <utility>

namespace sbd_cloth {
namespace {

constexpr std::pair<BendingModel, const char*> kBendingModelNames[] = {
    {BendingModel::kNone, "none"},         {BendingModel::kCrossover, "crossover"},
    {BendingModel::kDihedral, "dihedral"}, {BendingModel::kIsometric, "isometric"},
    {BendingModel::kAdaptive, "adaptive"}, {BendingModel::kLod, "lod"},
};

}  // namespace

const char* bendingModelName(BendingModel model) {
  for (const auto& [value, name] : kBendingModelNames) {
    if (value == model) return name;
  }
  return "unknown";
}

std::optional<BendingModel> parseBendingModel(const std::string& name) {
  for (const auto& [value, model_name] : kBendingModelNames) {
    if (name == model_name) return value;
  }
  return std::nullopt;
}

std::string SolverOptions::validate() const {
  std::ostringstream problems;
  auto require = [&problems](bool ok, const char* name, const char* expected, double value) {
    if (!ok) problems << name << " must be " << expected << ", got " << value << "\n";
  };
  auto finite_at_least = [](double value, double minimum) {
    return std::isfinite(value) && value >= minimum;
  };
  require(substeps >= 1, "substeps", ">= 1", substeps);
  require(iterations >= 1, "iterations", ">= 1", iterations);
  if (!gravity.allFinite()) problems << "gravity must be finite\n";
  require(std::isfinite(areal_density) && areal_density > 0.0, "areal_density", "> 0 kg/m^2", areal_density);
  require(finite_at_least(stretch_compliance, 0.0), "stretch_compliance", ">= 0 m/N", stretch_compliance);
  require(finite_at_least(shear_compliance, 0.0), "shear_compliance", ">= 0 m/N", shear_compliance);
  require(finite_at_least(bending_rigidity, 0.0), "bending_rigidity", ">= 0 N m", bending_rigidity);
  require(finite_at_least(strain_damping, 0.0), "strain_damping", ">= 0 s", strain_damping);
  require(finite_at_least(deformation_damping, 0.0), "deformation_damping", ">= 0 1/s", deformation_damping);
  require(finite_at_least(air_drag, 0.0), "air_drag", ">= 0 1/s", air_drag);
  require(std::isfinite(max_speed) && max_speed > 0.0, "max_speed", "> 0 m/s", max_speed);
  require(stretch_limit == 0.0 || (std::isfinite(stretch_limit) && stretch_limit > 1.0), "stretch_limit",
          "> 1 (times the rest length) or 0 (off)", stretch_limit);
  require(finite_at_least(collision_thickness, 0.0), "collision_thickness", ">= 0 m", collision_thickness);
  require(bending.loose_level == 0 || bending.loose_level >= 2, "bending.loose_level",
          "0 (automatic) or >= 2", bending.loose_level);
  require(bending.tight_level >= 0, "bending.tight_level", "0 (automatic) or > the loose level",
          bending.tight_level);
  if (bending.loose_level >= 2 && bending.tight_level != 0 && bending.tight_level <= bending.loose_level) {
    problems << "bending.tight_level must be greater than bending.loose_level (" << bending.loose_level
             << "), got " << bending.tight_level << "\n";
  }
  require(std::isfinite(bending.level_span) && bending.level_span > 0.0, "bending.level_span", "> 0",
          bending.level_span);
  require(bending.tight_level_offset >= 1, "bending.tight_level_offset", ">= 1", bending.tight_level_offset);
  require(bending.pin_ring >= 0, "bending.pin_ring", ">= 0", bending.pin_ring);
  require(finite_at_least(bending.spring_compliance, 0.0), "bending.spring_compliance", ">= 0 m/N",
          bending.spring_compliance);
  require(finite_at_least(bending.bending_compliance, 0.0), "bending.bending_compliance", ">= 0",
          bending.bending_compliance);
  require(finite_at_least(self_collision.thickness, 0.0), "self_collision.thickness", ">= 0 m (0 = automatic)",
          self_collision.thickness);
  require(finite_at_least(self_collision.friction, 0.0), "self_collision.friction", ">= 0",
          self_collision.friction);
  require(threads >= 0, "threads", ">= 0 (0 = all cores)", threads);
  std::string text = problems.str();
  if (!text.empty()) text.pop_back();
  return text;
}

}  // namespace sbd_cloth
