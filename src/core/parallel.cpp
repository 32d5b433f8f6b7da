#include "parallel.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

namespace sbd_cloth {

struct TbbChunks::Arena {
  explicit Arena(int threads) : arena(threads) {}
  mutable oneapi::tbb::task_arena arena;
};

TbbChunks::TbbChunks(int threads) : threads_(threads < 1 ? 1 : threads) {
  if (threads_ > 1) arena_ = std::make_unique<Arena>(threads_);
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

int resolveThreadCount(int requested) {
  if (requested > 0) return requested;
  const int cores = oneapi::tbb::info::default_concurrency();
  return cores > 0 ? cores : 1;
}

}  // namespace sbd_cloth
