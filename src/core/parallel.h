// The solver's threads: a oneTBB task_arena of a fixed size, private to src/core (the public headers only see
// ParallelChunks of constraint_stage.h).
//
// Determinism: forChunks() splits [0, count) into chunks whose bounds depend only on count and the chunk
// size, never on the thread count, and each call's bodies touch disjoint data (vertex-disjoint batches of one
// colour, or one vertex range each), so every thread count gives bit-identical results. Reductions keep one
// partial result per chunk and sum the chunks in chunk order afterwards (updateVelocities()'s damping sums).
// The loops without a reduction split into one equal part per thread (ParallelChunks::forEqualParts()): their
// writes are disjoint, so where the parts begin changes nothing.
#pragma once

#include <sbd_cloth/core/constraint_stage.h>

#include <memory>

namespace sbd_cloth {

class TbbChunks : public ParallelChunks {
 public:
  /// `threads` >= 1 (SolverOptions::threads resolved: 0 = all cores is resolved by the caller).
  explicit TbbChunks(int threads);
  ~TbbChunks() override;
  int threads() const override { return threads_; }
  void forChunks(std::size_t count, std::size_t chunk, const ChunkBody& body) const override;
  /// One parallel region for all the colours instead of one per colour (see parallel.cpp).
  void forColours(const std::size_t* colour_begin, std::size_t colours, std::size_t minimum,
                  const ChunkBody& body) const override;

 private:
  int threads_;
  struct Arena;
  std::unique_ptr<Arena> arena_;  // null for one thread: chunks then run inline, in order
  /// forColours()'s counters, kept between calls so that stepping allocates nothing.
  struct ColourSweep;
  std::unique_ptr<ColourSweep> sweep_;
};

/// SolverOptions::threads resolved: 0 = the cores this process may use.
int resolveThreadCount(int requested);

}  // namespace sbd_cloth
