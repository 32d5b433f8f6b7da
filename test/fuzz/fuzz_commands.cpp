// libFuzzer target: a sequence of up to eight ClothCommands built from any bytes (any action, vertex lists
// with any int32, points and radii including NaN and infinities, random frame names and grasp ids), each
// checked by prepareCommand() and, when accepted, applied by ClothCommands to a real solver on a 5 x 5 cloth
// with a step after each, exactly as the node does. Invariants: a refused command carries a message; an
// accepted one names only existing vertices; the solver state stays finite; nothing crashes or hits UB.
#include <fuzzer/FuzzedDataProvider.h>
#include <sbd_cloth/ros/commands.h>

#include <cstdint>
#include <cstdlib>
#include <string>

namespace {

const char* const kFrames[] = {"", "world", "gripper", "unknown_frame", "/world", "gripper "};

std::string pickString(FuzzedDataProvider& input) {
  return input.ConsumeBool() ? kFrames[input.ConsumeIntegralInRange<int>(0, 5)]
                             : input.ConsumeRandomLengthString(12);
}

double pickNumber(FuzzedDataProvider& input) {
  return input.ConsumeBool() ? input.ConsumeIntegralInRange<int>(-8, 8) * 0.125
                             : input.ConsumeFloatingPoint<double>();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sbd_cloth;
  FuzzedDataProvider input(data, size);
  GridSpec grid;
  grid.nx = grid.ny = 5;
  SolverOptions options;
  options.bending.pin_ring = input.ConsumeIntegralInRange<int>(0, 2);
  ClothSolver solver(makeGridMesh(grid), options);
  ClothCommands commands(&solver, "world");
  Isometry3 gripper = Isometry3::Identity();
  const FrameLookup lookup = [&gripper](const std::string& frame) -> std::optional<Isometry3> {
    if (frame == "world") return Isometry3::Identity();
    if (frame == "gripper") return gripper;
    return std::nullopt;
  };
  for (int c = 0; c < 8 && input.remaining_bytes() > 0; ++c) {
    ClothCommand command;
    command.action = input.ConsumeIntegral<std::uint8_t>() % 6;
    command.header.frame_id = pickString(input);
    const int listed = input.ConsumeIntegralInRange<int>(0, 4);
    for (int k = 0; k < listed; ++k) {
      command.vertices.push_back(input.ConsumeBool() ? input.ConsumeIntegralInRange<int>(-1, 26)
                                                     : input.ConsumeIntegral<std::int32_t>());
    }
    command.point.x = pickNumber(input);
    command.point.y = pickNumber(input);
    command.point.z = pickNumber(input);
    command.radius = pickNumber(input);
    command.grasp_id = pickString(input);
    command.follow_frame = pickString(input);

    PreparedCommand prepared;
    const std::string problem =
        prepareCommand(command, solver.positions().size(), "world", lookup, &prepared);
    if (problem.empty()) {
      for (VertexIndex v : prepared.vertices) {
        if (v < 0 || static_cast<std::size_t>(v) >= solver.positions().size()) std::abort();
      }
      const CommandResult result = commands.apply(prepared, lookup);
      if (!result.success && result.message.empty()) std::abort();
      for (VertexIndex v : result.vertices) {
        if (v < 0 || static_cast<std::size_t>(v) >= solver.positions().size()) std::abort();
      }
    }
    gripper.translation() += Vec3(0.01 * input.ConsumeIntegralInRange<int>(-10, 10), 0.0, 0.0);
    for (Grasp& grasp : commands.grasps()) solver.setGroupTarget(grasp.group, gripper);
    solver.step(1.0 / 60.0);
    for (const Vec3& p : solver.positions()) {
      if (!p.allFinite()) std::abort();
    }
  }
  return 0;
}
