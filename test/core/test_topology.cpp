// Topology of a regular grid against hand-computed values.
//
// In the alternating-diagonal grid a vertex with (i + j) even touches all 8 surrounding vertices, one with
// (i + j) odd only its 4 axis neighbours. Graph distance from an even vertex is therefore the Chebyshev
// distance: its exact k-ring has 8k vertices in the interior; an odd vertex's 2-ring is the 5x5 block minus
// its corners and its 1-ring (25 - 4 - 1 - 4 = 16).
#include <gtest/gtest.h>
#include <sbd_cloth/core/topology.h>

#include <cmath>

namespace sbd_cloth {
namespace {

class GridTopology : public ::testing::Test {
 protected:
  static constexpr int kN = 9;
  GridTopology() : mesh_(makeMesh()), topology_(mesh_) {}
  static ClothMesh makeMesh() {
    GridSpec spec;
    spec.nx = spec.ny = kN;
    return makeGridMesh(spec);  // 1 m x 1 m, 0.125 m spacing
  }
  static VertexIndex at(int i, int j) { return j * kN + i; }
  ClothMesh mesh_;
  MeshTopology topology_;
};

TEST_F(GridTopology, EdgeAndBoundaryCounts) {
  // 2 * 9 * 8 axis edges plus one diagonal per quad.
  EXPECT_EQ(topology_.edges().size(), 144u + 64u);
  int boundary = 0;
  for (int v = 0; v < kN * kN; ++v) boundary += topology_.isBoundary(v) ? 1 : 0;
  EXPECT_EQ(boundary, 4 * (kN - 1));
  EXPECT_TRUE(topology_.isBoundary(at(0, 4)));
  EXPECT_FALSE(topology_.isBoundary(at(4, 4)));
  EXPECT_EQ(topology_.nonManifoldEdgeCount(), 0u);
  EXPECT_EQ(topology_.degree(at(4, 4)), 8);
  EXPECT_EQ(topology_.degree(at(3, 4)), 4);
  EXPECT_EQ(topology_.degree(at(0, 0)), 3);
}

TEST_F(GridTopology, MeanEdgeLengthAndBounds) {
  const double spacing = 0.125;
  EXPECT_NEAR(topology_.meanRestEdgeLength(), (144 * spacing + 64 * spacing * std::sqrt(2.0)) / 208, 1e-12);
  EXPECT_TRUE(topology_.restBounds().min.isApprox(Vec3(0, 0, 0)));
  EXPECT_TRUE(topology_.restBounds().max.isApprox(Vec3(1, 1, 0)));
}

TEST_F(GridTopology, NeighboursAreSortedAndSymmetric) {
  const auto [begin, end] = topology_.neighbours(at(4, 4));
  const std::vector<VertexIndex> ring(begin, end);
  EXPECT_EQ(ring, (std::vector<VertexIndex>{at(3, 3), at(4, 3), at(5, 3), at(3, 4), at(5, 4), at(3, 5),
                                            at(4, 5), at(5, 5)}));
}

TEST_F(GridTopology, KRingSizes) {
  KRingSearch search(topology_);
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(search.exactRing(at(4, 4), k).size(), 8u * k) << "even centre, k = " << k;
    EXPECT_EQ(search.ringsWithin(at(4, 4), k).size(),
              static_cast<std::size_t>((2 * k + 1) * (2 * k + 1) - 1));
  }
  EXPECT_EQ(search.exactRing(at(3, 4), 1).size(), 4u);
  EXPECT_EQ(search.exactRing(at(3, 4), 2).size(), 16u);
  EXPECT_EQ(search.ringsWithin(at(3, 4), 2).size(), 20u);
  // From the corner the ring is an L of 2k + 1 vertices.
  EXPECT_EQ(search.exactRing(at(0, 0), 1).size(), 3u);
  EXPECT_EQ(search.exactRing(at(0, 0), 2).size(), 5u);
  // Beyond the mesh the ring is empty, and a repeated query gives the same answer (scratch is reset).
  EXPECT_TRUE(search.exactRing(at(0, 0), 9).empty());
  const std::vector<VertexIndex> first = search.exactRing(at(4, 4), 2);
  EXPECT_EQ(search.exactRing(at(4, 4), 2), first);
  // Exact 2-ring of the even centre: the 5 x 5 block border, e.g. (2, 2) and (6, 5) in, (5, 5) out.
  EXPECT_TRUE(std::binary_search(first.begin(), first.end(), at(2, 2)));
  EXPECT_TRUE(std::binary_search(first.begin(), first.end(), at(6, 5)));
  EXPECT_FALSE(std::binary_search(first.begin(), first.end(), at(5, 5)));
}

TEST_F(GridTopology, DoublingRingsAreTheExactRingsAtDoublingDistances) {
  KRingSearch search(topology_);
  // From the corner of the 9 x 9 grid the farthest vertex is 8 rings away: rings 1, 2, 4 and 8 exist, 16 not.
  std::vector<VertexIndex> expected;
  for (int k : {1, 2, 4, 8}) {
    const std::vector<VertexIndex>& ring = search.exactRing(at(0, 0), k);
    ASSERT_FALSE(ring.empty()) << "k = " << k;
    expected.insert(expected.end(), ring.begin(), ring.end());
  }
  EXPECT_EQ(search.doublingRings(at(0, 0), 1), expected);
  // From the centre rings 3 and 6 exist (4 is the border), 12 not; an odd centre's rings are not Chebyshev.
  for (VertexIndex centre : {at(4, 4), at(3, 4)}) {
    expected.clear();
    for (int k = 3; !search.exactRing(centre, k).empty(); k *= 2) {
      const std::vector<VertexIndex>& ring = search.exactRing(centre, k);
      expected.insert(expected.end(), ring.begin(), ring.end());
    }
    EXPECT_EQ(search.doublingRings(centre, 3), expected) << "centre " << centre;
  }
  EXPECT_EQ(search.doublingRings(at(4, 4), 3).size(), 24u);  // ring 3 only: 8 * 3
  EXPECT_TRUE(search.doublingRings(at(4, 4), 5).empty());    // beyond the border
}

}  // namespace
}  // namespace sbd_cloth
