#include "parallel.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <thread>

namespace sbd_cloth {

struct TbbChunks::Arena {
  explicit Arena(int threads) : arena(threads) {}
  mutable oneapi::tbb::task_arena arena;
};

TbbChunks::TbbChunks(int threads) : threads_(threads < 1 ? 1 : threads) {
  if (threads_ > 1) {
    arena_ = std::make_unique<Arena>(threads_);
    sweep_ = std::make_unique<ColourSweep>();
  }
}

TbbChunks::~TbbChunks() = default;

void TbbChunks::forChunks(std::size_t count, std::size_t chunk, const ChunkBody& body) const {
  if (count == 0) return;
  if (chunk == 0) chunk = 1;
  const std::size_t chunks = (count + chunk - 1) / chunk;
  if (!arena_ || chunks == 1) {
    for (std::size_t c = 0; c < chunks; ++c) body(c, c * chunk, std::min(count, (c + 1) * chunk));
    return;
  }
  // One task per chunk (grain 1 over chunk indices, static partitioner: no stealing decides the split).
  arena_->arena.execute([&] {
    oneapi::tbb::parallel_for(
        oneapi::tbb::blocked_range<std::size_t>(0, chunks, 1),
        [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
          for (std::size_t c = range.begin(); c != range.end(); ++c)
            body(c, c * chunk, std::min(count, (c + 1) * chunk));
        },
        oneapi::tbb::static_partitioner());
  });
}

// --- forColours --------------------------------------------------------------------------------------------
//
// A Gauss-Seidel sweep over colours (the 100 x 100 lod springs have 17, the strain triangles 8) as one
// parallel_for per colour forks and joins the arena's threads 25 times a substep for 20-40 us of work per
// colour. Here a sweep is one parallel region. Each colour is cut into one part per participant (the calling
// thread and the arena's workers, each a task of the region); participant p takes part p of each colour,
// then any part of that colour nobody has taken (a participant that started late, or not at all in a busy
// arena), and then waits until every part of the colour is done before it goes on to the next. A
// participant waits only for parts already taken, which are running, so nobody waits for a participant that
// is not there. Taking the same part of every colour keeps each thread on the same vertices colour after
// colour and substep after substep (the colours' halves split the grid at the same rows): chunks of 64 or 16
// batches handed out in turn moved the cloth's data between the cores and made the two-thread step 1.2x and
// 1.7x slower than one parallel_for per colour, where this is 0.96x of it (docs/results.md, "Speed"). The
// parts of a colour write disjoint data, so the result does not depend on who runs them.

namespace {

constexpr int kSpinsBeforeYield = 2000;

void relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// A flag or counter on its own cache line: the participants write them from different cores.
struct alignas(64) Counter {
  std::atomic<std::size_t> value{0};
};

}  // namespace

struct TbbChunks::ColourSweep {
  std::size_t capacity = 0;
  std::unique_ptr<Counter[]> done;   // per colour: its parts finished
  std::unique_ptr<Counter[]> taken;  // per colour and part: 1 once a participant has taken it

  void reset(std::size_t colours, std::size_t parts) {
    if (colours * parts > capacity) {
      capacity = colours * parts;
      done = std::make_unique<Counter[]>(capacity);
      taken = std::make_unique<Counter[]>(capacity);
    }
    for (std::size_t k = 0; k < colours; ++k) done[k].value.store(0, std::memory_order_relaxed);
    for (std::size_t k = 0; k < colours * parts; ++k) taken[k].value.store(0, std::memory_order_relaxed);
  }
};

void TbbChunks::forColours(const std::size_t* colour_begin, std::size_t colours, std::size_t minimum,
                           const ChunkBody& body) const {
  if (!arena_) {
    ParallelChunks::forColours(colour_begin, colours, minimum, body);
    return;
  }
  // No more participants than the largest colour has parts of `minimum` items: on many cores the others would
  // only take empty parts and wait at every colour.
  minimum = std::max<std::size_t>(minimum, 1);
  std::size_t largest = 0;
  for (std::size_t c = 0; c < colours; ++c)
    largest = std::max(largest, colour_begin[c + 1] - colour_begin[c]);
  const std::size_t parts = std::min(static_cast<std::size_t>(threads_), (largest + minimum - 1) / minimum);
  if (parts <= 1) {
    ParallelChunks::forColours(colour_begin, colours, minimum, body);
    return;
  }
  ColourSweep& sweep = *sweep_;
  sweep.reset(colours, parts);  // published to the workers by the region's start
  auto participate = [&](std::size_t p) {
    for (std::size_t c = 0; c < colours; ++c) {
      const std::size_t first = colour_begin[c], count = colour_begin[c + 1] - first;
      if (count == 0) continue;
      const std::size_t part_size = std::max(minimum, (count + parts - 1) / parts);
      for (std::size_t q = 0; q < parts; ++q) {
        const std::size_t part = (p + q) % parts;
        // A load first: the exchange takes the cache line from the other cores even when it finds the part
        // taken.
        std::atomic<std::size_t>& taken = sweep.taken[c * parts + part].value;
        if (taken.load(std::memory_order_relaxed) != 0 || taken.exchange(1, std::memory_order_acq_rel) != 0)
          continue;
        const std::size_t begin = std::min(count, part * part_size), end = std::min(count, begin + part_size);
        if (begin < end) body(c, first + begin, first + end);
        sweep.done[c].value.fetch_add(1, std::memory_order_release);
      }
      for (int spins = 0; sweep.done[c].value.load(std::memory_order_acquire) < parts; ++spins) {
        if (spins < kSpinsBeforeYield)
          relax();
        else
          std::this_thread::yield();
      }
    }
  };
  arena_->arena.execute([&] {
    oneapi::tbb::parallel_for(
        oneapi::tbb::blocked_range<std::size_t>(0, parts, 1),
        [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
          for (std::size_t p = range.begin(); p != range.end(); ++p) participate(p);
        },
        oneapi::tbb::static_partitioner());
  });
}

int resolveThreadCount(int requested) {
  if (requested > 0) return requested;
  const int cores = oneapi::tbb::info::default_concurrency();
  return cores > 0 ? cores : 1;
}

}  // namespace sbd_cloth
