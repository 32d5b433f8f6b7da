// libFuzzer target: any bytes as a Wavefront OBJ file. loadObjMesh() must either return a mesh that passes
// validateMesh() and can be simulated, or throw MeshError with a message; never crash, read out of bounds,
// hit undefined behaviour (the build adds AddressSanitizer and UBSan) or throw anything else.
#include <sbd_cloth/core/cloth_solver.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace {

/// One scratch file per fuzzing process (the loader reads paths, as the node does).
const std::string& scratchPath() {
  static const std::string path = "/tmp/sbd_cloth_fuzz_obj_" + std::to_string(getpid()) + ".obj";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream file(scratchPath(), std::ios::binary | std::ios::trunc);
    file.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const sbd_cloth::ClothMesh mesh = sbd_cloth::loadObjMesh(scratchPath());
    sbd_cloth::validateMesh(mesh, "fuzzed obj");  // what the loader returns must be valid
    sbd_cloth::meshWarnings(mesh);
    // Small accepted meshes also get one solver step: whatever loads must simulate without a NaN.
    if (mesh.vertexCount() <= 200) {
      sbd_cloth::ClothSolver solver(mesh, sbd_cloth::SolverOptions());
      solver.pin(0);
      solver.step(1.0 / 60.0);
      for (const sbd_cloth::Vec3& p : solver.positions()) {
        if (!p.allFinite()) std::abort();
      }
    }
  } catch (const sbd_cloth::MeshError& error) {
    if (std::string(error.what()).empty()) std::abort();  // every refusal names its problem
  }
  return 0;
}
