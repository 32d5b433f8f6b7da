#include <sbd_cloth/core/material_presets.h>

#include <cmath>

namespace sbd_cloth {

// Values and their sources: docs/materials.md (one row per preset, estimates marked there).
const std::vector<MaterialPreset>& materialPresets() {
  static const std::vector<MaterialPreset> presets = {
      {"cotton_shirting", 0.12, 1000.0, 25.0, 5e-6},
      {"denim", 0.324, 610.0, 26.7, 1.69e-5},
      {"knit_jersey", 0.187, 25.5, 18.4, 3e-6},
      {"silk", 0.05, 500.0, 10.0, 1e-6},
      {"polyester", 0.10, 1500.0, 40.0, 8e-6},
      {"wool_suiting", 0.25, 800.0, 40.0, 1e-5},
      {"terry_towel", 0.45, 300.0, 30.0, 5e-5},
  };
  return presets;
}

const MaterialPreset* findMaterialPreset(const std::string& name) {
  for (const MaterialPreset& preset : materialPresets()) {
    if (name == preset.name) return &preset;
  }
  return nullptr;
}

std::string materialPresetNames() {
  std::string names;
  for (const MaterialPreset& preset : materialPresets()) names += (names.empty() ? "" : ", ") + std::string(preset.name);
  return names;
}

void applyMaterialPreset(const MaterialPreset& preset, SolverOptions* options) {
  options->areal_density = preset.areal_density;
  options->stretch_compliance = 4.0 / preset.tensile_stiffness;
  options->shear_compliance = 1.0 / preset.shear_stiffness;
  options->bending_rigidity = preset.bending_rigidity;
}

double bendingLength(double bending_rigidity, double areal_density, double gravity) {
  return std::cbrt(bending_rigidity / (areal_density * gravity));
}

}  // namespace sbd_cloth
