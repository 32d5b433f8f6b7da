#include <sbd_cloth/core/bending_rigidity.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "simd.h"

namespace sbd_cloth {
namespace {

/// The fewest matrix rows a thread gets (forEqualParts(): rows are independent, so the bounds need not be
/// fixed; 1024 rows are about 0.1 ms of work per substep, well above a task's overhead).
constexpr std::size_t kRowsPerChunk = 1024;
/// Rows whose products are summed into a stack buffer before they are applied (1.5 KB).
constexpr std::size_t kRowsPerBlock = 64;

#if SBD_CLOTH_SIMD
/// A vertex's x, y, z and an unused fourth lane (0), in one AVX register on x86-64-v3 and v4.
using Xyz = double __attribute__((vector_size(4 * sizeof(double))));

/// A buffer of four doubles a vertex (x, y, z, 0) from a 32-byte boundary, as multiplyRows() reads them.
double* alignedLanes(std::vector<double>* storage, std::size_t vertices) {
  storage->resize(4 * vertices + 4);
  double* lanes = storage->data();
  return lanes + (32 - reinterpret_cast<std::uintptr_t>(lanes) % 32) % 32 / sizeof(double);
}

void setLanes(double* lanes, std::size_t v, const Vec3& value) {
  lanes[4 * v] = value.x();
  lanes[4 * v + 1] = value.y();
  lanes[4 * v + 2] = value.z();
  lanes[4 * v + 3] = 0.0;
}
#endif

/// kx[v - first] = sum_e values[e] x[columns[e]] over row v's entries, for the rows [first, last) of a CSR
/// matrix: the rigidity's elastic force on v over -G (one iteration per substep). Two rows at a time, each
/// summed from zero in its own order (so the results are those of one Vec3 sum per row to the bit): each row
/// is one chain of dependent additions, and interleaving two halves the wait on it. With SIMD the positions
/// come as four doubles a vertex (`x4`: x, y, z, 0, from a 32-byte boundary) and the three coordinates share
/// one vector register: one load, one multiply and one add per entry instead of three of each (the product
/// took 12-22 % of a 100 x 100 step as Eigen 3-vectors, which are not vectorised; docs/results.md "Speed").
/// Without SIMD `x4` is null and `x` is read.
SBD_CLOTH_CLONES void multiplyRows(const std::uint32_t* offsets, const double* values,
                                   const VertexIndex* columns, const Vec3* x, const double* x4,
                                   std::size_t first, std::size_t last, Vec3* kx) {
  // Vectors pass by reference only: a vector type by value would change the calling convention between the
  // clones (GCC's -Wpsabi).
#if SBD_CLOTH_SIMD
  (void)x;
  using Sum = Xyz;
  const double* aligned_x4 = static_cast<const double*>(__builtin_assume_aligned(x4, 32));
  auto add = [values, columns, aligned_x4](Sum& sum, std::uint32_t e) {
    Xyz p;
    std::memcpy(&p, aligned_x4 + 4 * static_cast<std::size_t>(columns[e]), sizeof p);
    sum += values[e] * p;
  };
  auto store = [](const Sum& sum, Vec3* out) { *out = Vec3(sum[0], sum[1], sum[2]); };
#else
  (void)x4;
  using Sum = Vec3;
  auto add = [values, columns, x](Sum& sum, std::uint32_t e) { sum += values[e] * x[columns[e]]; };
  auto store = [](const Sum& sum, Vec3* out) { *out = sum; };
#endif
  for (std::size_t v = first; v < last; v += 2) {
    // The last row alone when the range's count is odd (an empty second row).
    const std::uint32_t a_begin = offsets[v], a_end = offsets[v + 1];
    const std::uint32_t b_begin = a_end, b_end = v + 1 < last ? offsets[v + 2] : a_end;
    const std::uint32_t common = std::min(a_end - a_begin, b_end - b_begin);
    Sum sum_a = {}, sum_b = {};
#if !SBD_CLOTH_SIMD
    sum_a.setZero();
    sum_b.setZero();
#endif
    for (std::uint32_t i = 0; i < common; ++i) {
      add(sum_a, a_begin + i);
      add(sum_b, b_begin + i);
    }
    for (std::uint32_t e = a_begin + common; e < a_end; ++e) add(sum_a, e);
    for (std::uint32_t e = b_begin + common; e < b_end; ++e) add(sum_b, e);
    store(sum_a, &kx[v - first]);
    if (v + 1 < last) store(sum_b, &kx[v + 1 - first]);
  }
}

/// One element's sizes, bounded on any mesh: a triangle's own 3 hinged edges and the 2 outer edges of each of
/// the 3 triangles across them; its 3 corners, the 3 vertices across, and the 6 beyond those triangles' outer
/// edges. Fixed capacities keep the 124,000 fits of a 250 x 250 cloth off the heap.
constexpr int kMaxHinges = RigidityElementRows::kMaxHinges;
constexpr int kMaxStencil = RigidityElementRows::kMaxStencil;
using HingeRows = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxHinges, 3>;

constexpr std::uint32_t kNoTriangle = ~std::uint32_t{0};
/// diagonal_entry_ of a vertex in no element (an empty row).
constexpr std::uint32_t kNoEntry = ~std::uint32_t{0};

/// An undirected edge's key: its smaller vertex index in the upper half.
std::uint64_t edgeKey(VertexIndex a, VertexIndex b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint64_t>(std::max(a, b));
}

/// cot of the angle between a and b (0 for a degenerate corner).
double cotangent(const Vec3& a, const Vec3& b) {
  const double sine = a.cross(b).norm();
  return sine > 0.0 ? a.dot(b) / sine : 0.0;
}

/// The hinged edges of one triangle's element and its stencil: topology only.
struct ElementHinges {
  int hinge_count = 0;
  std::array<std::uint64_t, kMaxHinges> edge;                 // edgeKey of the hinged edge
  std::array<std::array<VertexIndex, 4>, kMaxHinges> vertex;  // Bergou et al.'s x0, x1 (the edge), x2, x3
  std::array<std::array<int, 4>, kMaxHinges> slot;            // each vertex's stencil entry
  int stencil_count = 0;
  std::array<VertexIndex, kMaxStencil> stencil;
};

/// The hinges whose relations fit triangle ti's II: its own hinged edges and those of the triangles across
/// them (up to 9), and their vertices in stencil order. `across_edge[t][k]`: the triangle across edge k of
/// t, kNoTriangle unless that edge has exactly two.
ElementHinges gatherHinges(std::size_t ti, const std::vector<Triangle>& triangles,
                           const std::vector<std::array<std::uint32_t, 3>>& across_edge) {
  ElementHinges element;
  std::array<std::array<std::uint32_t, 2>, kMaxHinges> hinge_triangles;  // in triangle order
  auto addHinge = [&](std::uint32_t from, int k) {
    const std::uint32_t other = across_edge[from][k];
    if (other == kNoTriangle) return false;
    const Triangle& o = triangles[from];
    const std::uint64_t edge = edgeKey(o[k], o[(k + 1) % 3]);
    const auto end = element.edge.begin() + element.hinge_count;
    if (std::find(element.edge.begin(), end, edge) != end) return false;
    element.edge[element.hinge_count] = edge;
    hinge_triangles[element.hinge_count++] = {std::min(from, other), std::max(from, other)};
    return true;
  };
  std::array<std::uint32_t, 3> across;
  int across_count = 0;
  for (int k = 0; k < 3; ++k) {
    if (addHinge(static_cast<std::uint32_t>(ti), k)) across[across_count++] = across_edge[ti][k];
  }
  for (int i = 0; i < across_count; ++i) {
    for (int k = 0; k < 3; ++k) addHinge(across[i], k);
  }
  auto opposite = [&](std::uint32_t t, VertexIndex a, VertexIndex b) {
    for (VertexIndex v : triangles[t]) {
      if (v != a && v != b) return v;
    }
    return a;
  };
  auto slot = [&](VertexIndex v) {
    const auto end = element.stencil.begin() + element.stencil_count;
    const auto found = std::find(element.stencil.begin(), end, v);
    if (found != end) return static_cast<int>(found - element.stencil.begin());
    element.stencil[element.stencil_count] = v;
    return element.stencil_count++;
  };
  for (int h = 0; h < element.hinge_count; ++h) {
    const VertexIndex a = static_cast<VertexIndex>(element.edge[h] >> 32);
    const VertexIndex b = static_cast<VertexIndex>(element.edge[h] & 0xffffffffu);
    element.vertex[h] = {a, b, opposite(hinge_triangles[h][0], a, b), opposite(hinge_triangles[h][1], a, b)};
    for (int i = 0; i < 4; ++i) element.slot[h][i] = slot(element.vertex[h][i]);
  }
  return element;
}

/// Fits triangle t's rows (RigidityElement) to its hinges on the rest positions p: false, with no rows, where
/// the relations are singular. The same inputs give the same bits, which is what lets the matrix rows be
/// assembled again from fits made on demand.
bool fitRows(const Triangle& t, const ElementHinges& hinges, const std::vector<Vec3>& p,
             RigidityElementRows* rows_out) {
  RigidityElementRows& out = *rows_out;
  out.row_count = 0;
  const Vec3 u = p[t[1]] - p[t[0]];
  const Vec3 normal = u.cross(p[t[2]] - p[t[0]]);
  const double area = 0.5 * normal.norm();
  if (!(area > 0.0)) return false;
  // The triangle's plane frame: 2D rest coordinates of any stencil vertex.
  const Vec3 axis1 = u.normalized(), axis2 = normal.normalized().cross(axis1);
  auto plane = [&](VertexIndex v) {
    const Vec3 d = p[v] - p[t[0]];
    return Vec2(d.dot(axis1), d.dot(axis2));
  };
  // Relation of hinge e: <(P_11 / 2, P_22 / 2, P_12), II> = sum_i K_i x_i.
  const int hinge_count = hinges.hinge_count;
  HingeRows rows(hinge_count, 3);
  std::array<std::array<double, 4>, kMaxHinges> hinge_weights;
  for (int h = 0; h < hinge_count; ++h) {
    const std::array<VertexIndex, 4>& vertex = hinges.vertex[h];
    // Bergou et al. 2006, eq. 7 notation: edge x0-x1, opposite x2 and x3.
    const Vec3 &x0 = p[vertex[0]], &x1 = p[vertex[1]], &x2 = p[vertex[2]], &x3 = p[vertex[3]];
    const Vec3 edge = x1 - x0;
    const double c01 = cotangent(edge, x2 - x0), c02 = cotangent(edge, x3 - x0);
    const double c03 = cotangent(-edge, x2 - x1), c04 = cotangent(-edge, x3 - x1);
    hinge_weights[h] = {c03 + c04, c01 + c02, -c01 - c03, -c02 - c04};
    Eigen::Matrix2d moment = Eigen::Matrix2d::Zero();  // P_e = sum_i K_i p_i p_i^T
    for (int i = 0; i < 4; ++i) {
      const Vec2 q = plane(vertex[i]);
      moment += hinge_weights[h][i] * q * q.transpose();
    }
    rows.row(h) << 0.5 * moment(0, 0), 0.5 * moment(1, 1), moment(0, 1);
  }
  // II = (R^T R)^-1 R^T v. The residual v - R II (zero for a quadratic patch) in an orthonormal basis of its
  // (H - 3)-dimensional space, the orthogonal complement of R's columns: the last H - 3 columns of R's
  // Householder Q. (Any orthonormal basis gives the same element energy and matrix K, whose residual part is
  // W^T (I - R (R^T R)^-1 R^T) W; the eigenvectors of that projector, used before, cost 5 times as much.)
  const Eigen::Matrix3d normal_matrix = rows.transpose() * rows;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal_matrix);
  const double size = normal_matrix.cwiseAbs().maxCoeff();
  if (!lu.isInvertible() || std::abs(lu.determinant()) < 1e-12 * size * size * size) return false;
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxHinges> fit = lu.inverse() * rows.transpose();
  const Eigen::HouseholderQR<HingeRows> qr(rows);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxHinges, kMaxHinges> q =
      qr.householderQ();
  const int residual_count = hinge_count - 3;
  out.row_count = 3 + residual_count;
  // Rows: II_11, II_22, II_12, then the residuals. A residual is a hinge measure (m * 1/m^2 * m^2 = m); the
  // weight kResidualWeight / A^2 gives it II's units, so that its energy G/2 A |r|^2 / A^2 is of the size of
  // the curvature energy of a non-smooth pattern with hinges of that size.
  constexpr double kResidualWeight = 1.0;
  out.scale[0] = out.scale[1] = std::sqrt(area);
  out.scale[2] = std::sqrt(2.0 * area);
  for (int j = 0; j < residual_count; ++j) out.scale[3 + j] = std::sqrt(kResidualWeight / area);
  const int m = hinges.stencil_count;
  std::fill(out.coefficient.begin(), out.coefficient.begin() + out.row_count * m, 0.0);
  for (int h = 0; h < hinge_count; ++h) {
    for (int i = 0; i < 4; ++i) {
      const int entry = hinges.slot[h][i];
      const double weight = hinge_weights[h][i];
      for (int r = 0; r < 3; ++r) out.coefficient[r * m + entry] += fit(r, h) * weight;
      for (int j = 0; j < residual_count; ++j) out.coefficient[(3 + j) * m + entry] += q(h, 3 + j) * weight;
    }
  }
  return true;
}

/// Row i of an element's own matrix, sum over its rows k of scale_k^2 a_ki a_k: the one expression the
/// constructor and assembleRow() both sum, so that their entries agree to the bit.
void elementMatrixRow(const RigidityElementRows& rows, int m, int i, double* term) {
  std::fill(term, term + m, 0.0);
  for (int k = 0; k < rows.row_count; ++k) {
    const double* a = rows.coefficient.data() + k * m;
    const double s2_ai = rows.scale[k] * rows.scale[k] * a[i];
    for (int j = 0; j < m; ++j) term[j] += s2_ai * a[j];
  }
}

}  // namespace

// The rows of each element are not kept: at 250 x 250 they were 107 MB (108 coefficients per triangle), and
// on this machine first touching that much memory took 0.3 s of the start-up. The constructor fits each
// element once and adds its own matrix into K; setHeld(), energy() and the iterated solve fit again the
// elements they need (the same inputs, the same bits).
BendingRigidity::BendingRigidity(const ClothMesh& mesh, const MeshTopology& topology)
    : BendingRigidity(makeRestShape(mesh), topology) {}

BendingRigidity::BendingRigidity(std::shared_ptr<const RestShape> rest, const MeshTopology& topology)
    : rest_(std::move(rest)) {
  (void)topology;
  const std::vector<Vec3>& p = rest_->positions;
  const std::vector<Triangle>& triangles = rest_->triangles;
  const std::size_t triangle_count = triangles.size();
  // The triangle across each edge of every triangle (kNoTriangle unless the edge has exactly two), from a
  // hash map of the triangles of every edge (an ordered map of vectors took a large part of the start-up at
  // 250 x 250, and looking each hinge up in the hash map, about 20 times per triangle, 15 % of it).
  across_edge_.resize(triangle_count);
  {
    struct EdgeTriangles {
      std::uint32_t first[2] = {0, 0};
      std::uint32_t count = 0;
    };
    std::unordered_map<std::uint64_t, EdgeTriangles> edge_triangles;
    edge_triangles.reserve(3 * triangle_count);
    std::vector<std::array<EdgeTriangles*, 3>> sides(triangle_count);
    for (std::size_t t = 0; t < triangle_count; ++t) {
      for (int k = 0; k < 3; ++k) {
        EdgeTriangles& sharing = edge_triangles[edgeKey(triangles[t][k], triangles[t][(k + 1) % 3])];
        if (sharing.count < 2) sharing.first[sharing.count] = static_cast<std::uint32_t>(t);
        ++sharing.count;
        sides[t][k] = &sharing;  // unordered_map never moves its elements
      }
    }
    for (std::size_t t = 0; t < triangle_count; ++t) {
      for (int k = 0; k < 3; ++k) {
        const EdgeTriangles& sharing = *sides[t][k];
        across_edge_[t][k] = sharing.count != 2      ? kNoTriangle
                             : sharing.first[0] == t ? sharing.first[1]
                                                     : sharing.first[0];
      }
    }
  }
  // The elements and their stencils first (topology only, and each triangle's area), so that K's pattern is
  // known before any element is fitted.
  elements_.reserve(triangle_count);
  stencil_.reserve(kMaxStencil * triangle_count);
  for (std::size_t ti = 0; ti < triangle_count; ++ti) {
    const Triangle& t = triangles[ti];
    if (!(0.5 * (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm() > 0.0)) continue;
    const ElementHinges hinges = gatherHinges(ti, triangles, across_edge_);
    if (hinges.hinge_count < 3) continue;
    RigidityElement element;
    element.first_vertex = static_cast<std::uint32_t>(stencil_.size());
    element.vertex_count = static_cast<std::uint32_t>(hinges.stencil_count);
    element.row_count = 0;  // set by the fit below
    element.triangle = static_cast<std::uint32_t>(ti);
    stencil_.insert(stencil_.end(), hinges.stencil.begin(), hinges.stencil.begin() + hinges.stencil_count);
    elements_.push_back(element);
  }
  weight_.assign(elements_.size(), 1.0);
  // K in CSR with each row's columns ascending. The pattern first: row v holds every vertex that shares an
  // element's stencil with v (from the elements of each vertex, with a per-vertex mark instead of a set). (A
  // map per row, as before, took most of the start-up at 250 x 250: 2.3 million nodes, about 4 s here.)
  const std::size_t n = p.size();
  held_.assign(n, 0);
  std::vector<std::uint32_t>& element_offsets = element_offsets_;
  std::vector<std::uint32_t>& elements_of = elements_of_;
  element_offsets.assign(n + 1, 0);
  for (const RigidityElement& element : elements_) {
    for (std::uint32_t i = 0; i < element.vertex_count; ++i) ++element_offsets[stencil_[element.first_vertex + i] + 1];
  }
  for (std::size_t v = 0; v < n; ++v) element_offsets[v + 1] += element_offsets[v];
  elements_of.resize(element_offsets[n]);
  {
    // Each vertex's elements in ascending order, which assembleRow() relies on.
    std::vector<std::uint32_t> fill(element_offsets.begin(), element_offsets.end() - 1);
    for (std::uint32_t e = 0; e < elements_.size(); ++e) {
      const RigidityElement& element = elements_[e];
      for (std::uint32_t i = 0; i < element.vertex_count; ++i) elements_of[fill[stencil_[element.first_vertex + i]]++] = e;
    }
  }
  matrix_offsets_.assign(n + 1, 0);
  matrix_columns_.reserve(40 * n);  // a regular mesh's rows hold 37 columns
  std::vector<std::size_t> marked_by(n, n);
  for (std::size_t v = 0; v < n; ++v) {
    for (std::uint32_t k = element_offsets[v]; k < element_offsets[v + 1]; ++k) {
      const RigidityElement& element = elements_[elements_of[k]];
      for (std::uint32_t j = 0; j < element.vertex_count; ++j) {
        const VertexIndex column = stencil_[element.first_vertex + j];
        if (marked_by[column] == v) continue;
        marked_by[column] = v;
        matrix_columns_.push_back(column);
      }
    }
    std::sort(matrix_columns_.begin() + matrix_offsets_[v], matrix_columns_.end());
    matrix_offsets_[v + 1] = static_cast<std::uint32_t>(matrix_columns_.size());
  }
  // Then the values, element by element in ascending order: each entry adds its elements' terms in that
  // order, as assembleRow() does. (An element whose fit is singular keeps no rows and adds nothing.)
  matrix_values_.assign(matrix_columns_.size(), 0.0);
  RigidityElementRows rows;
  std::array<double, kMaxStencil> term;
  // Scratch per vertex: the CSR entry of each column of the row being added to, as in assembleRow() (a
  // binary search of the row for each of the element's columns was 8 % of the start-up's instructions at
  // 250 x 250).
  std::vector<std::uint32_t> column_entry(n);
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    RigidityElement& element = elements_[e];
    if (!fitElement(e, &rows)) continue;
    element.row_count = static_cast<std::uint32_t>(rows.row_count);
    row_count_ += element.row_count;
    const VertexIndex* stencil = stencil_.data() + element.first_vertex;
    const int m = static_cast<int>(element.vertex_count);
    for (int i = 0; i < m; ++i) {
      for (std::uint32_t k = matrix_offsets_[stencil[i]]; k < matrix_offsets_[stencil[i] + 1]; ++k)
        column_entry[matrix_columns_[k]] = k;
      elementMatrixRow(rows, m, i, term.data());
      for (int j = 0; j < m; ++j) matrix_values_[column_entry[stencil[j]]] += term[j];
    }
  }
  row_sums_.assign(n, 0.0);
  diagonal_entry_.assign(n, kNoEntry);
  for (std::size_t v = 0; v < n; ++v) {
    for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e) {
      row_sums_[v] += std::abs(matrix_values_[e]);
      if (static_cast<std::size_t>(matrix_columns_[e]) == v)
        diagonal_entry_[v] = e;  // every row has its own vertex's column
    }
  }
}

bool BendingRigidity::fitElement(std::size_t e, RigidityElementRows* rows) const {
  const RigidityElement& element = elements_[e];
  return fitRows(rest_->triangles[element.triangle],
                 gatherHinges(element.triangle, rest_->triangles, across_edge_), rest_->positions, rows);
}

// Row v again, from fits of its elements (`fits`: element index -> its rows, for the elements of the rows
// being assembled), each entry adding the elements' terms w_e * (row i of the element's matrix) in ascending
// element order, as the constructor does: a row whose elements are all back at weight 1 has the constructor's
// values to the bit. `column_entry` (one per vertex) is scratch that maps the row's columns to their CSR
// entries.
void BendingRigidity::assembleRow(VertexIndex v, const std::vector<std::uint32_t>& fitted,
                                  const std::vector<RigidityElementRows>& fits,
                                  std::vector<std::uint32_t>& column_entry) {
  for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e)
    column_entry[matrix_columns_[e]] = e;
  double* values = matrix_values_.data();
  for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e) values[e] = 0.0;
  std::array<double, kMaxStencil> term;
  for (std::uint32_t k = element_offsets_[v]; k < element_offsets_[v + 1]; ++k) {
    const std::uint32_t e = elements_of_[k];
    const RigidityElement& element = elements_[e];
    if (element.row_count == 0) continue;
    const RigidityElementRows& rows =
        fits[std::lower_bound(fitted.begin(), fitted.end(), e) - fitted.begin()];
    const VertexIndex* stencil = stencil_.data() + element.first_vertex;
    const int m = static_cast<int>(element.vertex_count);
    const int i = static_cast<int>(std::find(stencil, stencil + m, v) - stencil);
    elementMatrixRow(rows, m, i, term.data());
    // kHeldElementWeight is a power of two, so w_e * term is exact, and 1 * term is term.
    const double weight = weight_[e];
    for (int j = 0; j < m; ++j) values[column_entry[stencil[j]]] += weight * term[j];
  }
  row_sums_[v] = 0.0;
  for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e) row_sums_[v] += std::abs(values[e]);
}

void BendingRigidity::setHeld(VertexIndex v, bool held) {
  if (static_cast<std::size_t>(v) >= held_.size() || (held_[v] != 0) == held) return;
  held_[v] = held ? 1 : 0;
  std::vector<VertexIndex> rows;
  for (std::uint32_t k = element_offsets_[v]; k < element_offsets_[v + 1]; ++k) {
    const std::uint32_t e = elements_of_[k];
    const Triangle& corners = rest_->triangles[elements_[e].triangle];
    if (corners[0] != v && corners[1] != v && corners[2] != v) continue;
    const bool inside = held_[corners[0]] && held_[corners[1]] && held_[corners[2]];
    const double weight = inside ? kHeldElementWeight : 1.0;
    if (weight == weight_[e]) continue;
    weight_[e] = weight;
    const RigidityElement& element = elements_[e];
    rows.insert(rows.end(), stencil_.begin() + element.first_vertex,
                stencil_.begin() + element.first_vertex + element.vertex_count);
  }
  if (rows.empty()) return;
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  // Each element of those rows is fitted once (about 100 for a vertex inside a regular mesh).
  std::vector<std::uint32_t> fitted;
  for (VertexIndex row : rows)
    fitted.insert(fitted.end(), elements_of_.begin() + element_offsets_[row],
                  elements_of_.begin() + element_offsets_[row + 1]);
  std::sort(fitted.begin(), fitted.end());
  fitted.erase(std::unique(fitted.begin(), fitted.end()), fitted.end());
  std::vector<RigidityElementRows> fits(fitted.size());
  for (std::size_t k = 0; k < fitted.size(); ++k) fitElement(fitted[k], &fits[k]);
  std::vector<std::uint32_t> column_entry(held_.size());
  for (VertexIndex row : rows) assembleRow(row, fitted, fits, column_entry);
}

void BendingRigidity::keepElementRows() {
  if (rows_kept_) return;
  rows_kept_ = true;
  kept_first_coefficient_.resize(elements_.size());
  kept_first_row_.resize(elements_.size());
  std::size_t coefficient_count = 0;
  for (const RigidityElement& element : elements_)
    coefficient_count += element.row_count * element.vertex_count;
  kept_scale_.reserve(row_count_);
  kept_coefficient_.reserve(coefficient_count);
  RigidityElementRows rows;
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const RigidityElement& element = elements_[e];
    kept_first_row_[e] = static_cast<std::uint32_t>(kept_scale_.size());
    kept_first_coefficient_[e] = static_cast<std::uint32_t>(kept_coefficient_.size());
    if (element.row_count == 0) continue;
    fitElement(e, &rows);
    kept_scale_.insert(kept_scale_.end(), rows.scale.begin(), rows.scale.begin() + rows.row_count);
    kept_coefficient_.insert(kept_coefficient_.end(), rows.coefficient.begin(),
                             rows.coefficient.begin() + rows.row_count * element.vertex_count);
  }
}

// XPBD (Macklin, Mueller, Chentanez 2016, eq. 18) on each linear vector constraint C_k = scale_k sum_i a_i x_i;
// its three spatial components share one denominator, so one projection solves all three (as solveIsometric
// does). The rows of an element are solved one after the other (Gauss-Seidel).
void BendingRigidity::solve(double rigidity, double h, Vec3* x, const Vec3* x_start, const double* w,
                            double* lambda, Vec3* held_impulse, const ParallelChunks* parallel) const {
  const double alpha_tilde = 1.0 / (rigidity * h * h);
  if (!lambda) {
    // One iteration per substep: the compensated projection of every row is dlambda = -C / alpha~, i.e. the
    // elastic force applied explicitly; summed over the rows that is the force -G K x. It is taken at the
    // substep's start positions x_start (symplectic Euler), not at the predicted positions the sweep is moving:
    // at rest those differ from x_start by h^2 g on the free vertices only, so a force taken from them (as a
    // Gauss-Seidel sweep over x did before) carries a spurious h^2 G (K g)_v of relative size r_v, and the
    // settled shape depended on the substep (a 25-cell strip of 1 c: tip deflection -9.6 % of the elastica at
    // r <= 0.5, -6.9 % at r <= 0.125, -6.0 % with x_start at both). Where Gershgorin's bound
    // r_v = h^2 G w_v sum_j |K_vj| exceeds 1 the vertex's correction is divided by r_v, which keeps the step
    // stable (the scaled matrix has its spectrum in [0, 1]) at the price of a rigidity G / r_v there:
    // numericalRatio() reports the worst r_v, and more substeps (r ~ h^2) restore the exact range. (The element
    // projections this replaces became hard constraints beyond it, G r stiff, at 3-7 times the cost: measured
    // on the 64 x 64 soak cloth at 30 Hz.)
    const double h2g = h * h * rigidity;
    auto apply = [&](std::size_t v, const Vec3& kx) {
      const Vec3 correction = -h2g * kx;  // h^2 times the elastic force on v
      if (w[v] == 0.0) {
        // The holder's reaction, divided like the free vertices' moves around it (by the largest r_j of its
        // row), so that at equilibrium it is the reaction of the rigidity they actually get (G / r).
        double divisor = 1.0;
        for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e) {
          const VertexIndex j = matrix_columns_[e];
          divisor = std::max(divisor, h2g * w[j] * row_sums_[j]);
        }
        held_impulse[v] += correction / divisor;
      } else {
        x[v] += (w[v] / std::max(1.0, h2g * w[v] * row_sums_[v])) * correction;
      }
    };
    // The products a block of rows at a time (multiplyRows), then their moves: a row reads x_start only,
    // never the x another row writes, so the order of the two makes no difference to the bits.
    const std::size_t rows = matrix_offsets_.size() - 1;
    const double* x4 = nullptr;
    double* lanes = nullptr;
#if SBD_CLOTH_SIMD
    // x_start as four doubles a vertex from a 32-byte boundary, copied in the same parallel region as the
    // products, as its first phase: serial, the copy and the moves were 2 % of the 100 x 100 step, against
    // the product's 15 %, and on two threads the second waited for it.
    lanes = alignedLanes(&start_lanes_, rows);
    x4 = lanes;
    auto copyLanes = [lanes, x_start](std::size_t first, std::size_t last) {
      for (std::size_t v = first; v < last; ++v) setLanes(lanes, v, x_start[v]);
    };
#else
    auto copyLanes = [](std::size_t, std::size_t) {};
#endif
    const std::uint32_t* offsets = matrix_offsets_.data();
    const double* values = matrix_values_.data();
    const VertexIndex* columns = matrix_columns_.data();
    // The arrays by value: the chunk lambda below takes the locals' addresses, and a store to x could then alias
    // them, which made the one-thread sweep reload them after every row (1.5 % slower).
    auto rowRange = [offsets, values, columns, x_start, x4, &apply](std::size_t first, std::size_t last) {
      Vec3 kx[kRowsPerBlock];
      for (std::size_t block = first; block < last; block += kRowsPerBlock) {
        const std::size_t block_end = std::min(last, block + kRowsPerBlock);
        multiplyRows(offsets, values, columns, x_start, x4, block, block_end, kx);
        for (std::size_t v = block; v < block_end; ++v) {
          if (offsets[v + 1] > offsets[v]) apply(v, kx[v - block]);
        }
      }
    };
    // Rows are independent (each reads x_start and row_sums_, writes its own x[v] or held_impulse[v]), so the
    // parts may run on any threads in any order: the same bits for every thread count. 13 % of a one-thread
    // 100 x 100 step ran here serially before (perf, docs/results.md "Speed"). The copy is a phase of its own
    // (every row reads its neighbours' lanes): two "colours" of one sweep, [0, rows) the copy and [rows,
    // 2 rows) the rows, so that the threads meet once in between instead of forking twice.
    if (lanes && parallel) {
      const std::size_t phases[3] = {0, rows, 2 * rows};
      parallel->forColours(phases, 2, kRowsPerChunk,
                           [&](std::size_t phase, std::size_t begin, std::size_t end) {
                             if (phase == 0) {
                               copyLanes(begin, end);
                             } else {
                               rowRange(begin - rows, end - rows);
                             }
                           });
    } else if (parallel) {
      parallel->forEqualParts(rows, kRowsPerChunk,
                              [&](std::size_t, std::size_t begin, std::size_t end) { rowRange(begin, end); });
    } else {
      if (lanes) copyLanes(0, rows);
      rowRange(0, rows);
    }
    return;
  }
  // The element rows kept by keepElementRows(), which the stage calls before iterated substeps.
  if (!rows_kept_)
    throw std::logic_error("BendingRigidity::solve with lambda: keepElementRows() was not called");
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const RigidityElement& element = elements_[e];
    const VertexIndex* stencil = stencil_.data() + element.first_vertex;
    const double weight_scale = std::sqrt(weight_[e]);
    for (std::uint32_t k = 0; k < element.row_count; ++k) {
      const std::uint32_t row = kept_first_row_[e] + k;
      const double s = kept_scale_[row] * weight_scale;
      const double* a = kept_coefficient_.data() + kept_first_coefficient_[e] + k * element.vertex_count;
      Vec3 c = Vec3::Zero();
      double denominator = 0.0;
      for (std::uint32_t i = 0; i < element.vertex_count; ++i) {
        c += a[i] * x[stencil[i]];
        denominator += w[stencil[i]] * a[i] * a[i];
      }
      c *= s;
      denominator *= s * s;
      double* l = lambda + 3 * row;
      if (!(denominator + alpha_tilde > 0.0)) continue;
      const Vec3 dlambda = (-c - alpha_tilde * Vec3(l[0], l[1], l[2])) / (denominator + alpha_tilde);
      for (int axis = 0; axis < 3; ++axis) l[axis] += dlambda[axis];
      for (std::uint32_t i = 0; i < element.vertex_count; ++i) {
        const VertexIndex v = stencil[i];
        const Vec3 correction = (s * a[i]) * dlambda;
        if (w[v] == 0.0) {
          held_impulse[v] += correction;
        } else {
          x[v] += w[v] * correction;
        }
      }
    }
  }
}

// Conjugate gradients on the free vertices' rows of (M + h^2 G K) d = -h^2 G K x, with the held vertices' d
// at 0 (their positions are given). Each product K p is one pass of multiplyRows() over all rows (the held
// rows' K p go into K d, from which their reaction is taken at the end); everything per vertex is computed in
// fixed chunks of kRowsPerChunk rows, and the dot products are summed per chunk and then in chunk order.
int BendingRigidity::solveImplicit(double rigidity, double h, Vec3* x, const double* w, Vec3* held_impulse,
                                   RigidityWarmStart* warm, const ParallelChunks* parallel) const {
  const std::size_t n = matrix_offsets_.size() - 1;
  const double h2g = h * h * rigidity;
  ImplicitScratch& s = implicit_;
  s.residual.resize(n);
  s.preconditioned.resize(n);
  s.a_times_p.resize(n);
  s.k_times_p.resize(n);
  const std::size_t chunks = (n + kRowsPerChunk - 1) / kRowsPerChunk;
  s.partial_a.resize(chunks);
  s.partial_b.resize(chunks);
  // The warm start: the last substep's move, scaled to this substep (d ~ h^2 at a given force).
  if (warm->h <= 0.0 || warm->move.size() != n) {
    warm->move.assign(n, Vec3::Zero());
    warm->matrix_times_move.assign(n, Vec3::Zero());
  } else if (warm->h != h) {
    const double scale = (h * h) / (warm->h * warm->h);
    for (std::size_t v = 0; v < n; ++v) {
      warm->move[v] *= scale;
      warm->matrix_times_move[v] *= scale;
    }
  }
  warm->h = h;
  Vec3* d = warm->move.data();
  Vec3* kd = warm->matrix_times_move.data();
  const std::uint32_t* offsets = matrix_offsets_.data();
  const double* values = matrix_values_.data();
  const VertexIndex* columns = matrix_columns_.data();
  const std::uint32_t* diagonal_entry = diagonal_entry_.data();
  auto diagonal = [&](std::size_t v) {
    return diagonal_entry[v] == kNoEntry ? 0.0 : values[diagonal_entry[v]];
  };
  // Per free vertex its mass and the inverse of the preconditioner's entry, computed once a solve: the
  // iterations then multiply instead of dividing.
  s.mass.resize(n);
  s.inverse_preconditioner.resize(n);
  double* mass = s.mass.data();
  double* inverse_preconditioner = s.inverse_preconditioner.data();

  // The product's input: with SIMD as lanes (the start positions first, then p), without as Vec3s.
  const Vec3* input3 = nullptr;
  double* input4 = nullptr;
#if SBD_CLOTH_SIMD
  input4 = alignedLanes(&s.p_lanes, n);
#else
  s.p.resize(n);
#endif
  auto run = [&](auto&& body) {
    auto chunk_body = [&](std::size_t chunk, std::size_t begin, std::size_t end) { body(chunk, begin, end); };
    if (parallel) {
      parallel->forChunks(n, kRowsPerChunk, chunk_body);
    } else {
      for (std::size_t chunk = 0; chunk < chunks; ++chunk)
        chunk_body(chunk, chunk * kRowsPerChunk, std::min(n, (chunk + 1) * kRowsPerChunk));
    }
  };
  auto sum = [&](const std::vector<double>& partial) {
    double total = 0.0;
    for (std::size_t chunk = 0; chunk < chunks; ++chunk) total += partial[chunk];
    return total;
  };
  // K y for the rows [begin, end) into out, a block of rows at a time.
  auto multiply = [&](std::size_t begin, std::size_t end, Vec3* out) {
    for (std::size_t block = begin; block < end; block += kRowsPerBlock)
      multiplyRows(offsets, values, columns, input3, input4, block, std::min(end, block + kRowsPerBlock),
                   out + block);
  };

  // K x (the right-hand side), from the positions as lanes.
#if SBD_CLOTH_SIMD
  run([&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) setLanes(input4, v, x[v]);
  });
#else
  input3 = x;
#endif
  Vec3* kx = s.k_times_p.data();
  Vec3* r = s.residual.data();
  Vec3* z = s.preconditioned.data();
  run([&](std::size_t chunk, std::size_t begin, std::size_t end) {
    multiply(begin, end, kx);
    double rz = 0.0, bz = 0.0;
    for (std::size_t v = begin; v < end; ++v) {
      if (w[v] == 0.0) {
        // The holder's reaction is taken at K (x + d): K x here (before the first iteration's K p overwrites
        // kx, which shares its buffer), K d after the iterations.
        held_impulse[v] += -h2g * kx[v];
        r[v].setZero();
        z[v].setZero();
        continue;
      }
      const Vec3 b = -h2g * kx[v];
      mass[v] = 1.0 / w[v];
      const double inverse_p = 1.0 / (mass[v] + h2g * diagonal(v));
      inverse_preconditioner[v] = inverse_p;
      r[v] = b - (mass[v] * d[v] + h2g * kd[v]);
      z[v] = inverse_p * r[v];
      rz += r[v].dot(z[v]);
      bz += inverse_p * b.squaredNorm();
    }
    s.partial_a[chunk] = rz;
    s.partial_b[chunk] = bz;
  });
  double rz = sum(s.partial_a);
  const double bz = sum(s.partial_b);
  const double threshold = kImplicitTolerance * kImplicitTolerance * std::max(bz, rz);

  // p = z, as the product's input.
#if SBD_CLOTH_SIMD
  auto setP = [&](std::size_t v, const Vec3& value) { setLanes(input4, v, value); };
  auto getP = [&](std::size_t v) { return Vec3(input4[4 * v], input4[4 * v + 1], input4[4 * v + 2]); };
#else
  Vec3* p = s.p.data();
  input3 = p;
  auto setP = [&](std::size_t v, const Vec3& value) { p[v] = value; };
  auto getP = [&](std::size_t v) { return p[v]; };
#endif
  run([&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) setP(v, z[v]);
  });
  Vec3* ap = s.a_times_p.data();
  Vec3* kp = s.k_times_p.data();
  int iterations = 0;
  // At least one iteration: a cloth at rest, whose warm start already meets the tolerance, then still
  // converges on the exact statics over the substeps (each iteration lowers the energy norm of the error
  // unless the residual is zero), instead of keeping whatever residual under the tolerance it arrived with.
  while ((iterations == 0 || rz > threshold) && iterations < kImplicitMaxIterations) {
    run([&](std::size_t chunk, std::size_t begin, std::size_t end) {
      multiply(begin, end, kp);
      double pap = 0.0;
      for (std::size_t v = begin; v < end; ++v) {
        if (w[v] == 0.0) continue;
        const Vec3 pv = getP(v);
        ap[v] = mass[v] * pv + h2g * kp[v];
        pap += pv.dot(ap[v]);
      }
      s.partial_a[chunk] = pap;
    });
    const double pap = sum(s.partial_a);
    if (!(pap > 0.0)) break;  // p = 0 or lost to rounding: nothing left to do
    const double alpha = rz / pap;
    run([&](std::size_t chunk, std::size_t begin, std::size_t end) {
      double rz_next = 0.0;
      for (std::size_t v = begin; v < end; ++v) {
        kd[v] += alpha * kp[v];  // on the held rows too: their reaction
        if (w[v] == 0.0) continue;
        d[v] += alpha * getP(v);
        r[v] -= alpha * ap[v];
        z[v] = inverse_preconditioner[v] * r[v];
        rz_next += r[v].dot(z[v]);
      }
      s.partial_a[chunk] = rz_next;
    });
    const double rz_next = sum(s.partial_a);
    const double beta = rz_next / rz;
    rz = rz_next;
    ++iterations;
    if (rz <= threshold) break;
    run([&](std::size_t, std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        if (w[v] != 0.0) setP(v, z[v] + beta * getP(v));
      }
    });
  }
  run([&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      if (w[v] == 0.0) {
        held_impulse[v] += -h2g * kd[v];
      } else {
        x[v] += d[v];
      }
    }
  });
  return iterations;
}

double BendingRigidity::energy(const std::vector<Vec3>& x, double rigidity) const {
  const bool kept = rows_kept_;
  double total = 0.0;
  RigidityElementRows rows;
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const RigidityElement& element = elements_[e];
    if (element.row_count == 0) continue;
    const double* coefficients = rows.coefficient.data();
    const double* scales = rows.scale.data();
    if (kept) {
      coefficients = kept_coefficient_.data() + kept_first_coefficient_[e];
      scales = kept_scale_.data() + kept_first_row_[e];
    } else if (!fitElement(e, &rows)) {
      continue;
    }
    for (std::uint32_t k = 0; k < element.row_count; ++k) {
      const double* a = coefficients + k * element.vertex_count;
      Vec3 c = Vec3::Zero();
      for (std::uint32_t i = 0; i < element.vertex_count; ++i) c += a[i] * x[stencil_[element.first_vertex + i]];
      total += 0.5 * rigidity * weight_[e] * (scales[k] * c).squaredNorm();
    }
  }
  return total;
}

double BendingRigidity::numericalRatio(double rigidity, double h, const std::vector<double>& w) const {
  double worst = 0.0;
  for (std::size_t v = 0; v < row_sums_.size(); ++v) worst = std::max(worst, h * h * rigidity * w[v] * row_sums_[v]);
  return worst;
}

}  // namespace sbd_cloth
