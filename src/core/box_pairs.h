// Private to the core: all overlapping pairs of two sets of axis-aligned boxes, by a uniform grid.
// Used by the self-collision's rest filter (at start-up and when the thickness changes) and by the
// self-intersection counter.
#pragma once

#include <sbd_cloth/core/types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sbd_cloth {
namespace detail {

struct Box {
  Vec3 min;
  Vec3 max;
  bool overlaps(const Box& other) const {
    return (min.array() <= other.max.array()).all() && (other.min.array() <= max.array()).all();
  }
};

/// A uniform grid over the boxes of set B, queried with the boxes of set A (Teschner et al. 2003, "Optimized
/// spatial hashing for collision detection of deformable objects", with a wrapped grid in place of their
/// hash). Every overlapping pair (i in A, j in B) is reported exactly once: in the cell that holds the lower
/// corner of the two boxes' intersection. The cell size is the mean largest extent of the B boxes, so a
/// typical box lies in at most 8 cells. With `same_set` (A == B) only pairs i < j are reported. Pairs come
/// in the order of i, then of the cells of box i (z, y, x), then of j, with the B boxes too large to store
/// after those.
///
/// Cells go to buckets by their coordinates modulo a power of two per axis, from the lowest cell that holds a
/// B box: a cloth's grid then fits in the table without wrapping, neighbouring cells are neighbouring
/// buckets, and a query reads a few runs of memory. With Teschner's hash of three large primes each cell
/// went to a random place of a table twice the entries' size: the two searches of the 250 x 250 cloth's rest
/// filter (1.2 million entries for its edges, a 16 MB table) took 0.7 s of its start-up, most of it filling
/// and reading that table at random (now 0.24 s, docs/results.md).
class BoxPairFinder {
 public:
  template <class Emit>
  void find(const std::vector<Box>& a, const std::vector<Box>& b, bool same_set, Emit&& emit) {
    if (a.empty() || b.empty()) return;
    double extent = 0.0;
    for (const Box& box : b) extent += (box.max - box.min).maxCoeff();
    cell_ = std::max(extent / static_cast<double>(b.size()), 1e-9);
    inverse_cell_ = 1.0 / cell_;
    // The cells are centred on the mean of the B boxes' centres, so that a flat cloth (all of its boxes
    // about one plane, as every generated grid is) lies in one layer of cells rather than across two:
    // half the entries and half the cells per query.
    Vec3 centre_sum = Vec3::Zero();
    for (const Box& box : b) centre_sum += 0.5 * (box.min + box.max);
    offset_ = centre_sum / static_cast<double>(b.size()) - Vec3::Constant(0.5 * cell_);
    if (!offset_.allFinite()) offset_.setZero();

    // Boxes over very many cells (a teleported grasp) are few and are tested against every A box instead.
    constexpr std::int64_t kMaxCellsPerBox = 4096;
    large_.clear();
    std::size_t entries = 0;
    Eigen::Array3i grid_lo = Eigen::Array3i::Constant(kFar), grid_hi = Eigen::Array3i::Constant(-kFar);
    for (std::size_t j = 0; j < b.size(); ++j) {
      const Eigen::Array3i lo = cellOf(b[j].min), hi = cellOf(b[j].max);
      const std::int64_t cells = cellCount(lo, hi);
      if (cells > kMaxCellsPerBox) {
        large_.push_back(static_cast<int>(j));
        continue;
      }
      entries += static_cast<std::size_t>(cells);
      grid_lo = grid_lo.min(lo);
      grid_hi = grid_hi.max(hi);
    }
    chooseBuckets(entries, grid_lo, grid_hi);

    // A counting sort of the boxes into their cells' buckets: counts, then a fill that leaves start_[k]
    // at the end of bucket k, shifted back into place. Within a bucket the boxes stay in the order of j. Each
    // is stored in single precision rounded outwards, so that a query reads one contiguous run of memory; the
    // exact test follows only for the few that pass.
    start_.assign(buckets_ + 1, 0);
    forEachCellOf(b, [&](std::size_t bucket, int /*j*/) { ++start_[bucket + 1]; });
    for (std::size_t k = 0; k < buckets_; ++k) start_[k + 1] += start_[k];
    sorted_.resize(entries);
    forEachCellOf(b, [&](std::size_t bucket, int j) {
      const Box& box = b[j];
      sorted_[start_[bucket]++] = StoredBox(down(box.min.x()), down(box.min.y()), down(box.min.z()),
                                            up(box.max.x()), up(box.max.y()), up(box.max.z()), j);
    });
    for (std::size_t k = buckets_; k > 0; --k) start_[k] = start_[k - 1];
    start_[0] = 0;

    for (std::size_t i = 0; i < a.size(); ++i) {
      const Box& query = a[i];
      const float qmin[3] = {down(query.min.x()), down(query.min.y()), down(query.min.z())};
      const float qmax[3] = {up(query.max.x()), up(query.max.y()), up(query.max.z())};
      // No B box lies in a cell outside the grid's range, so the query's cells are clipped to it.
      const Eigen::Array3i lo = cellOf(query.min).max(grid_lo), hi = cellOf(query.max).min(grid_hi);
      const std::int64_t cells = cellCount(lo, hi);
      if (cells > kMaxCellsPerBox) {
        // A huge query box: test it against every B box directly.
        for (std::size_t j = 0; j < b.size(); ++j) {
          if (same_set && j <= i) continue;
          if (query.overlaps(b[j])) emit(i, j);
        }
        continue;
      }
      for (int z = lo.z(); z <= hi.z(); ++z) {
        for (int y = lo.y(); y <= hi.y(); ++y) {
          for (int x = lo.x(); x <= hi.x(); ++x) {
            const std::size_t bucket = bucketOf(x, y, z);
            int k = start_[bucket];
            const int bucket_end = start_[bucket + 1];
            // A bucket's boxes are in the order of j: with one set, those up to i are passed over first.
            if (same_set) {
              while (k < bucket_end && static_cast<std::size_t>(sorted_[k].id) <= i) ++k;
            }
            for (; k < bucket_end; ++k) {
              const StoredBox& stored = sorted_[k];
              // A conservative single-precision rejection (both boxes rounded outwards); the exact test
              // decides.
              if (stored.max[0] < qmin[0] || stored.max[1] < qmin[1] || stored.max[2] < qmin[2] ||
                  stored.min[0] > qmax[0] || stored.min[1] > qmax[1] || stored.min[2] > qmax[2]) {
                continue;
              }
              const std::size_t j = static_cast<std::size_t>(stored.id);
              if (!query.overlaps(b[j])) continue;
              const Eigen::Array3i corner = cellOf(query.min.cwiseMax(b[j].min));
              if (corner.x() != x || corner.y() != y || corner.z() != z) continue;
              emit(i, j);
            }
          }
        }
      }
      for (int j : large_) {
        if (same_set && static_cast<std::size_t>(j) <= i) continue;
        // A large B box is reported from here only (it is in no bucket), unless the query is large too.
        if (query.overlaps(b[j])) emit(i, static_cast<std::size_t>(j));
      }
    }
  }

 private:
  static constexpr int kFar = 1000000000;  // cellOf()'s clamp
  static float down(double value) { return std::nextafter(static_cast<float>(value), -INFINITY); }
  static float up(double value) { return std::nextafter(static_cast<float>(value), INFINITY); }
  struct StoredBox {
    float min[3];
    float max[3];
    int id;
    // Left uninitialised by resize(): every element is written by the fill.
    StoredBox() {}  // NOLINT(modernize-use-equals-default): = default would zero them
    StoredBox(float x0, float y0, float z0, float x1, float y1, float z1, int index)
        : min{x0, y0, z0}, max{x1, y1, z1}, id(index) {}
  };
  Eigen::Array3i cellOf(const Vec3& p) const {
    return ((p - offset_).array() * inverse_cell_).floor().cwiseMax(-1e9).cwiseMin(1e9).cast<int>();
  }
  /// Cells from lo to hi (none when hi < lo on an axis), in 64 bits: cellOf() clamps to +-1e9, and a box over
  /// that whole range spans more cells than an int holds.
  static std::int64_t cellCount(const Eigen::Array3i& lo, const Eigen::Array3i& hi) {
    return (hi.cast<std::int64_t>() - lo.cast<std::int64_t>() + 1).max(0).prod();
  }
  /// Bits of the bucket index per axis: enough for the grid's range on each while the table stays within
  /// twice the entries (as large as the hash's was); past that the longest axes wrap.
  void chooseBuckets(std::size_t entries, const Eigen::Array3i& grid_lo, const Eigen::Array3i& grid_hi) {
    int total_bits = 0;
    while ((std::size_t{1} << total_bits) < 2 * entries + 1) ++total_bits;
    int bits[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      const std::int64_t span =
          grid_hi[k] >= grid_lo[k] ? static_cast<std::int64_t>(grid_hi[k]) - grid_lo[k] + 1 : 1;
      while ((std::int64_t{1} << bits[k]) < span && bits[k] < 30) ++bits[k];
    }
    while (bits[0] + bits[1] + bits[2] > total_bits) {
      int longest = 0;
      for (int k = 1; k < 3; ++k)
        if (bits[k] > bits[longest]) longest = k;
      --bits[longest];
    }
    for (int k = 0; k < 3; ++k) {
      origin_[k] = grid_hi[k] >= grid_lo[k] ? grid_lo[k] : 0;
      mask_[k] = (std::uint32_t{1} << bits[k]) - 1;
    }
    shift_y_ = bits[0];
    shift_z_ = bits[0] + bits[1];
    buckets_ = std::size_t{1} << (bits[0] + bits[1] + bits[2]);
  }
  std::size_t bucketOf(int x, int y, int z) const {
    // Unsigned differences wrap, and the masks keep their low bits: the coordinates modulo the periods.
    const auto wrap = [this](int value, int k) {
      return (static_cast<std::uint32_t>(value) - static_cast<std::uint32_t>(origin_[k])) & mask_[k];
    };
    return static_cast<std::size_t>(wrap(x, 0)) | (static_cast<std::size_t>(wrap(y, 1)) << shift_y_) |
           (static_cast<std::size_t>(wrap(z, 2)) << shift_z_);
  }
  /// Calls visit(bucket, j) for every cell of every B box that is not large, in the order of j.
  template <class Visit>
  void forEachCellOf(const std::vector<Box>& b, Visit&& visit) const {
    std::size_t next_large = 0;
    for (std::size_t j = 0; j < b.size(); ++j) {
      if (next_large < large_.size() && static_cast<std::size_t>(large_[next_large]) == j) {
        ++next_large;
        continue;
      }
      const Eigen::Array3i lo = cellOf(b[j].min), hi = cellOf(b[j].max);
      for (int z = lo.z(); z <= hi.z(); ++z)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int x = lo.x(); x <= hi.x(); ++x) visit(bucketOf(x, y, z), static_cast<int>(j));
    }
  }

  double cell_ = 1.0, inverse_cell_ = 1.0;
  Vec3 offset_ = Vec3::Zero();  // m: the corner of cell (0, 0, 0)
  int origin_[3] = {0, 0, 0};
  std::uint32_t mask_[3] = {0, 0, 0};
  int shift_y_ = 0, shift_z_ = 0;
  std::size_t buckets_ = 1;
  std::vector<int> start_, large_;
  std::vector<StoredBox> sorted_;
};

}  // namespace detail
}  // namespace sbd_cloth
