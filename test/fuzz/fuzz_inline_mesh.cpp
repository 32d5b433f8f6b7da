// libFuzzer target: the inline mesh parameters (mesh/vertices, mesh/triangles as flat lists) built from any
// bytes: counts, coordinates including NaN, infinities and huge values, and arbitrary int indices.
// makeInlineMesh() must either return a valid mesh, which the solver then steps without producing a NaN, or
// throw MeshError with a message.
#include <fuzzer/FuzzedDataProvider.h>
#include <sbd_cloth/core/cloth_solver.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider input(data, size);
  std::vector<double> vertices(3 * input.ConsumeIntegralInRange<int>(0, 40));
  for (double& c : vertices) {
    // Mostly small coordinates (meshes that may be valid), sometimes anything a double can hold.
    c = input.ConsumeBool() ? input.ConsumeIntegralInRange<int>(-4, 4) * 0.25
                            : input.ConsumeFloatingPoint<double>();
  }
  std::vector<int> triangles(3 * input.ConsumeIntegralInRange<int>(0, 40));
  for (int& index : triangles) {
    index = input.ConsumeBool() ? input.ConsumeIntegralInRange<int>(0, static_cast<int>(vertices.size() / 3))
                                : input.ConsumeIntegral<int>();
  }
  try {
    const sbd_cloth::ClothMesh mesh = sbd_cloth::makeInlineMesh(vertices, triangles);
    sbd_cloth::validateMesh(mesh, "fuzzed inline mesh");
    sbd_cloth::meshWarnings(mesh);
    sbd_cloth::SolverOptions options;
    options.bending.model = static_cast<sbd_cloth::BendingModel>(input.ConsumeIntegralInRange<int>(0, 5));
    sbd_cloth::ClothSolver solver(mesh, options);
    solver.pin(0);
    for (int s = 0; s < 3; ++s) solver.step(1.0 / 60.0);
    for (const sbd_cloth::Vec3& p : solver.positions()) {
      if (!p.allFinite()) std::abort();
    }
  } catch (const sbd_cloth::MeshError& error) {
    if (std::string(error.what()).empty()) std::abort();
  }
  return 0;
}
