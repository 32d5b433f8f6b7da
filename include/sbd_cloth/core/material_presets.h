// Fabric presets from published measurements (docs/materials.md gives every value's source and marks the
// estimates): areal density, tensile, shear and bending, converted to the solver's options.
#pragma once

#include <sbd_cloth/core/solver_options.h>

#include <string>
#include <vector>

namespace sbd_cloth {

struct MaterialPreset {
  const char* name;
  double areal_density;     ///< kg/m^2
  double tensile_stiffness; ///< Y, N/m (force per width per unit strain at low strain)
  double shear_stiffness;   ///< N/m per rad of shear angle
  double bending_rigidity;  ///< G, N m (flexural rigidity per unit width)
};

/// Every preset, the default (cotton_shirting, SolverOptions' material defaults) first.
const std::vector<MaterialPreset>& materialPresets();
/// The preset called `name`, or null.
const MaterialPreset* findMaterialPreset(const std::string& name);
/// "cotton_shirting, denim, ..." for messages.
std::string materialPresetNames();
/// Sets the material options of `options` from the preset: areal_density, stretch_compliance = 4 / Y
/// (the stretch constraint S_ii - 1 is twice the strain), shear_compliance = 1 / shear stiffness and
/// bending_rigidity.
void applyMaterialPreset(const MaterialPreset& preset, SolverOptions* options);
/// Bending length c = (G / (rho g))^(1/3), m (Peirce 1930), for rigidity G (N m), areal density rho (kg/m^2)
/// and gravity g (m/s^2).
double bendingLength(double bending_rigidity, double areal_density, double gravity);

}  // namespace sbd_cloth
