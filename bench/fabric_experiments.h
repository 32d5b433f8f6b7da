// The fabric experiments of sbd_cloth_experiment: the Peirce cantilever (ASTM D1388) against the elastica,
// and the Cusick drape meter, per material preset and resolution (docs/results.md "Fabric").
#pragma once

#include <string>
#include <vector>

namespace sbd_cloth_bench {

struct FabricRunOptions {
  std::vector<int> sizes;            ///< resolutions n (cantilever: segments along the strip; drape: vertices
                                     ///< across the disc's diameter)
  std::vector<std::string> presets;  ///< material preset names
  double seconds = 3.0;              ///< drape meter: longest simulated time per specimen, s (it stops
                                     ///< earlier once the drape coefficient has settled)
  int specimens = 4;                 ///< drape meter: specimens (noise seeds 1..specimens) per preset and n
  bool json = false;
  std::string out_dir;  ///< drape meter: final shapes as OBJ (empty = none)
};

/// The Peirce / ASTM D1388 cantilever test and the clamped strip against the elastica.
void cantileverExperiment(const FabricRunOptions& options);
/// The Cusick drape meter: a 30 cm disc clamped between 18 cm discs.
void drapeMeterExperiment(const FabricRunOptions& options);

}  // namespace sbd_cloth_bench
