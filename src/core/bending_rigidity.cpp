#include <sbd_cloth/core/bending_rigidity.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace sbd_cloth {
namespace {

/// Matrix rows per parallel chunk: fixed, so that chunk bounds never depend on the thread count (10 chunks at
/// 100 x 100; each about 0.1 ms of work per substep, well above a task's overhead).
constexpr std::size_t kRowsPerChunk = 1024;

/// cot of the angle between a and b (0 for a degenerate corner).
double cotangent(const Vec3& a, const Vec3& b) {
  const double sine = a.cross(b).norm();
  return sine > 0.0 ? a.dot(b) / sine : 0.0;
}

}  // namespace

BendingRigidity::BendingRigidity(const ClothMesh& mesh, const MeshTopology& topology) {
  (void)topology;
  const std::vector<Vec3>& p = mesh.positions;
  // The triangles of every edge (the first two, in triangle order, and how many): a hash map, since the
  // elements below look edges up about 20 times per triangle (an ordered map of vectors took a large part of
  // the start-up at 250 x 250).
  struct EdgeTriangles {
    std::size_t first[2] = {0, 0};
    std::size_t count = 0;
    std::size_t size() const { return count; }
    std::size_t operator[](int k) const { return first[k]; }
  };
  std::unordered_map<std::uint64_t, EdgeTriangles> edge_triangles;
  edge_triangles.reserve(3 * mesh.triangles.size());
  auto key = [](VertexIndex a, VertexIndex b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint64_t>(std::max(a, b));
  };
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      EdgeTriangles& sharing = edge_triangles[key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3])];
      if (sharing.count < 2) sharing.first[sharing.count] = t;
      ++sharing.count;
    }
  }
  const auto triangles_of = [&](std::uint64_t edge) -> const EdgeTriangles& { return edge_triangles.at(edge); };
  auto opposite = [&](std::size_t t, VertexIndex a, VertexIndex b) {
    for (VertexIndex v : mesh.triangles[t]) {
      if (v != a && v != b) return v;
    }
    return a;
  };
  // Room for a regular mesh's elements (a stencil of 12 vertices and 9 rows per triangle), so that the arrays
  // (108 MB of coefficients at 250 x 250) are not copied as they grow; pages that stay unused are never touched.
  elements_.reserve(mesh.triangles.size());
  stencil_.reserve(12 * mesh.triangles.size());
  scale_.reserve(9 * mesh.triangles.size());
  coefficient_.reserve(9 * 12 * mesh.triangles.size());
  for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
    const Triangle& t = mesh.triangles[ti];
    const Vec3 u = p[t[1]] - p[t[0]];
    const Vec3 normal = u.cross(p[t[2]] - p[t[0]]);
    const double area = 0.5 * normal.norm();
    if (!(area > 0.0)) continue;
    // The triangle's plane frame: 2D rest coordinates of any stencil vertex.
    const Vec3 axis1 = u.normalized(), axis2 = normal.normalized().cross(axis1);
    auto plane = [&](VertexIndex v) {
      const Vec3 d = p[v] - p[t[0]];
      return Vec2(d.dot(axis1), d.dot(axis2));
    };
    // The hinged edges whose relations fit this triangle's II: its own and those of the triangles across
    // them (up to 9).
    std::vector<std::uint64_t> hinges;
    std::vector<std::size_t> across;
    for (int k = 0; k < 3; ++k) {
      const EdgeTriangles& sharing = triangles_of(key(t[k], t[(k + 1) % 3]));
      if (sharing.size() != 2) continue;
      hinges.push_back(key(t[k], t[(k + 1) % 3]));
      across.push_back(sharing[0] == ti ? sharing[1] : sharing[0]);
    }
    {
      for (std::size_t other : across) {
        const Triangle& o = mesh.triangles[other];
        for (int k = 0; k < 3; ++k) {
          const auto edge = key(o[k], o[(k + 1) % 3]);
          if (triangles_of(edge).size() == 2 && std::find(hinges.begin(), hinges.end(), edge) == hinges.end())
            hinges.push_back(edge);
        }
      }
    }
    if (hinges.size() < 3) continue;
    // Relation of hinge e: <(P_11 / 2, P_22 / 2, P_12), II> = sum_i K_i x_i.
    std::vector<VertexIndex> stencil;
    auto slot = [&](VertexIndex v) {
      const auto found = std::find(stencil.begin(), stencil.end(), v);
      if (found != stencil.end()) return static_cast<int>(found - stencil.begin());
      stencil.push_back(v);
      return static_cast<int>(stencil.size() - 1);
    };
    Eigen::MatrixXd rows(hinges.size(), 3);
    std::vector<std::vector<std::pair<int, double>>> hinge_weights(hinges.size());
    for (std::size_t h = 0; h < hinges.size(); ++h) {
      const VertexIndex a = static_cast<VertexIndex>(hinges[h] >> 32);
      const VertexIndex b = static_cast<VertexIndex>(hinges[h] & 0xffffffffu);
      const EdgeTriangles& sharing = triangles_of(hinges[h]);
      // Bergou et al. 2006, eq. 7 notation: edge x0-x1, opposite x2 and x3.
      const VertexIndex o0 = opposite(sharing[0], a, b), o1 = opposite(sharing[1], a, b);
      const Vec3 &x0 = p[a], &x1 = p[b], &x2 = p[o0], &x3 = p[o1];
      const Vec3 edge = x1 - x0;
      const double c01 = cotangent(edge, x2 - x0), c02 = cotangent(edge, x3 - x0);
      const double c03 = cotangent(-edge, x2 - x1), c04 = cotangent(-edge, x3 - x1);
      const VertexIndex vertex[4] = {a, b, o0, o1};
      const double weight[4] = {c03 + c04, c01 + c02, -c01 - c03, -c02 - c04};
      Eigen::Matrix2d moment = Eigen::Matrix2d::Zero();  // P_e = sum_i K_i p_i p_i^T
      for (int i = 0; i < 4; ++i) {
        const Vec2 q = plane(vertex[i]);
        moment += weight[i] * q * q.transpose();
        hinge_weights[h].push_back({slot(vertex[i]), weight[i]});
      }
      rows.row(h) << 0.5 * moment(0, 0), 0.5 * moment(1, 1), moment(0, 1);
    }
    // II = (R^T R)^-1 R^T v; the residual v - R II (zero for a quadratic patch) in an orthonormal basis of
    // its (H - 3)-dimensional space.
    const Eigen::Matrix3d normal_matrix = rows.transpose() * rows;
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal_matrix);
    const double size = normal_matrix.cwiseAbs().maxCoeff();
    if (!lu.isInvertible() || std::abs(lu.determinant()) < 1e-12 * size * size * size) continue;
    const Eigen::MatrixXd fit = lu.inverse() * rows.transpose();  // 3 x H
    const int hinge_count = static_cast<int>(hinges.size());
    const Eigen::MatrixXd projector =
        Eigen::MatrixXd::Identity(hinge_count, hinge_count) - rows * fit;  // onto the residual space
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (projector + projector.transpose()));
    std::vector<Eigen::VectorXd> residual_rows;
    for (int k = 0; k < hinge_count; ++k) {
      if (eigen.eigenvalues()[k] > 0.5) residual_rows.push_back(eigen.eigenvectors().col(k));
    }
    RigidityElement element;
    element.first_vertex = static_cast<std::uint32_t>(stencil_.size());
    element.vertex_count = static_cast<std::uint32_t>(stencil.size());
    element.first_row = static_cast<std::uint32_t>(scale_.size());
    element.row_count = static_cast<std::uint32_t>(3 + residual_rows.size());
    element.first_coefficient = static_cast<std::uint32_t>(coefficient_.size());
    // Rows: II_11, II_22, II_12, then the residuals. A residual is a hinge measure (m * 1/m^2 * m^2 = m); the
    // weight kResidualWeight / A^2 gives it II's units, so that its energy G/2 A |r|^2 / A^2 is of the size of
    // the curvature energy of a non-smooth pattern with hinges of that size.
    constexpr double kResidualWeight = 1.0;
    const double scales[3] = {std::sqrt(area), std::sqrt(area), std::sqrt(2.0 * area)};
    for (int r = 0; r < 3; ++r) scale_.push_back(scales[r]);
    for (std::size_t j = 0; j < residual_rows.size(); ++j) scale_.push_back(std::sqrt(kResidualWeight / area));
    std::vector<double> row_coefficients(element.row_count * stencil.size(), 0.0);
    for (int h = 0; h < hinge_count; ++h) {
      for (const auto& [index, weight] : hinge_weights[h]) {
        for (int r = 0; r < 3; ++r) row_coefficients[r * stencil.size() + index] += fit(r, h) * weight;
        for (std::size_t j = 0; j < residual_rows.size(); ++j) {
          row_coefficients[(3 + j) * stencil.size() + index] += residual_rows[j][h] * weight;
        }
      }
    }
    stencil_.insert(stencil_.end(), stencil.begin(), stencil.end());
    coefficient_.insert(coefficient_.end(), row_coefficients.begin(), row_coefficients.end());
    elements_.push_back(element);
    corners_.push_back({t[0], t[1], t[2]});
  }
  weight_.assign(elements_.size(), 1.0);
  // Assemble K = sum over rows of scale^2 a a^T, in CSR with each row's columns ascending. The pattern first:
  // row v holds every vertex that shares an element's stencil with v (from the elements of each vertex, with a
  // per-vertex mark instead of a set). Then each entry sums its terms in element, row, i, j order. (A map per
  // row, as before, gave the same matrix bit for bit and took most of the start-up at 250 x 250: 2.3 million
  // nodes, about 4 s here.)
  const std::size_t n = mesh.vertexCount();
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
  matrix_values_.assign(matrix_columns_.size(), 0.0);
  std::vector<std::uint32_t> entry;  // per element: the CSR index of (stencil i, stencil j)
  for (const RigidityElement& element : elements_) {
    const VertexIndex* stencil = stencil_.data() + element.first_vertex;
    const std::uint32_t m = element.vertex_count;
    entry.resize(static_cast<std::size_t>(m) * m);
    for (std::uint32_t i = 0; i < m; ++i) {
      const auto row_begin = matrix_columns_.begin() + matrix_offsets_[stencil[i]];
      const auto row_end = matrix_columns_.begin() + matrix_offsets_[stencil[i] + 1];
      for (std::uint32_t j = 0; j < m; ++j)
        entry[i * m + j] = static_cast<std::uint32_t>(std::lower_bound(row_begin, row_end, stencil[j]) -
                                                      matrix_columns_.begin());
    }
    for (std::uint32_t k = 0; k < element.row_count; ++k) {
      const double s2 = scale_[element.first_row + k] * scale_[element.first_row + k];
      const double* a = coefficient_.data() + element.first_coefficient + k * m;
      for (std::uint32_t i = 0; i < m; ++i) {
        for (std::uint32_t j = 0; j < m; ++j) matrix_values_[entry[i * m + j]] += s2 * a[i] * a[j];
      }
    }
  }
  row_sums_.assign(n, 0.0);
  for (std::size_t v = 0; v < n; ++v) {
    for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e) row_sums_[v] += std::abs(matrix_values_[e]);
  }
}

// The constructor sums the matrix element by element (one pass over the elements, each entry's CSR index
// found once per element); a row summed here adds the same terms in the same order (element, then row k), so
// an element back at weight 1 gives the constructor's values to the bit.
void BendingRigidity::assembleRow(VertexIndex v) {
  const auto row_begin = matrix_columns_.begin() + matrix_offsets_[v];
  const auto row_end = matrix_columns_.begin() + matrix_offsets_[v + 1];
  double* values = matrix_values_.data();
  for (std::uint32_t e = matrix_offsets_[v]; e < matrix_offsets_[v + 1]; ++e) values[e] = 0.0;
  for (std::uint32_t k = element_offsets_[v]; k < element_offsets_[v + 1]; ++k) {
    const std::uint32_t e = elements_of_[k];
    const RigidityElement& element = elements_[e];
    const VertexIndex* stencil = stencil_.data() + element.first_vertex;
    const std::uint32_t m = element.vertex_count;
    const std::uint32_t i = static_cast<std::uint32_t>(std::find(stencil, stencil + m, v) - stencil);
    for (std::uint32_t row = 0; row < element.row_count; ++row) {
      double s2 = scale_[element.first_row + row] * scale_[element.first_row + row];
      if (weight_[e] != 1.0) s2 *= weight_[e];
      const double* a = coefficient_.data() + element.first_coefficient + row * m;
      for (std::uint32_t j = 0; j < m; ++j) {
        values[std::lower_bound(row_begin, row_end, stencil[j]) - matrix_columns_.begin()] += s2 * a[i] * a[j];
      }
    }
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
    const std::array<VertexIndex, 3>& corners = corners_[e];
    if (corners[0] != v && corners[1] != v && corners[2] != v) continue;
    const bool inside = held_[corners[0]] && held_[corners[1]] && held_[corners[2]];
    const double weight = inside ? kHeldElementWeight : 1.0;
    if (weight == weight_[e]) continue;
    weight_[e] = weight;
    const RigidityElement& element = elements_[e];
    rows.insert(rows.end(), stencil_.begin() + element.first_vertex,
                stencil_.begin() + element.first_vertex + element.vertex_count);
  }
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  for (VertexIndex row : rows) assembleRow(row);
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
    // Two rows at a time: each row's sum is one chain of dependent additions, so interleaving two independent
    // chains about halves the time (the sums, and so the results, are the same to the bit: each row is still
    // summed in its own order, and a row reads x_start only, never the x another row writes).
    const std::size_t rows = matrix_offsets_.size() - 1;
    const double* values = matrix_values_.data();
    const VertexIndex* columns = matrix_columns_.data();
    // The arrays by value: the chunk lambda below takes the locals' addresses, and a store to x could then alias
    // them, which made the one-thread sweep reload them after every row (1.5 % slower).
    auto addTerms = [values, columns, x_start](Vec3* kx, std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t e = begin; e < end; ++e) *kx += values[e] * x_start[columns[e]];
    };
    const std::uint32_t* offsets = matrix_offsets_.data();
    auto rowRange = [values, columns, x_start, offsets, &addTerms, &apply](std::size_t first, std::size_t last) {
      for (std::size_t v = first; v < last; v += 2) {
        // The last row alone when the range's count is odd (an empty second row).
        const std::uint32_t a_begin = offsets[v], a_end = offsets[v + 1];
        const std::uint32_t b_begin = a_end, b_end = v + 1 < last ? offsets[v + 2] : a_end;
        const std::uint32_t common = std::min(a_end - a_begin, b_end - b_begin);
        Vec3 kx_a = Vec3::Zero(), kx_b = Vec3::Zero();
        for (std::uint32_t i = 0; i < common; ++i) {
          kx_a += values[a_begin + i] * x_start[columns[a_begin + i]];
          kx_b += values[b_begin + i] * x_start[columns[b_begin + i]];
        }
        addTerms(&kx_a, a_begin + common, a_end);
        addTerms(&kx_b, b_begin + common, b_end);
        if (a_end > a_begin) apply(v, kx_a);
        if (b_end > b_begin) apply(v + 1, kx_b);
      }
    };
    // Rows are independent (each reads x_start and row_sums_, writes its own x[v] or held_impulse[v]), so the
    // chunks may run on any threads in any order: the same bits for every thread count. 13 % of a one-thread
    // 100 x 100 step ran here serially before (perf, docs/results.md "Speed").
    if (parallel) {
      parallel->forChunks(rows, kRowsPerChunk,
                          [&](std::size_t, std::size_t begin, std::size_t end) { rowRange(begin, end); });
    } else {
      rowRange(0, rows);
    }
    return;
  }
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const RigidityElement& element = elements_[e];
    const VertexIndex* stencil = stencil_.data() + element.first_vertex;
    const double weight_scale = std::sqrt(weight_[e]);
    for (std::uint32_t k = 0; k < element.row_count; ++k) {
      const double s = scale_[element.first_row + k] * weight_scale;
      const double* a = coefficient_.data() + element.first_coefficient + k * element.vertex_count;
      Vec3 c = Vec3::Zero();
      double denominator = 0.0;
      for (std::uint32_t i = 0; i < element.vertex_count; ++i) {
        c += a[i] * x[stencil[i]];
        denominator += w[stencil[i]] * a[i] * a[i];
      }
      c *= s;
      denominator *= s * s;
      double* l = lambda + 3 * (element.first_row + k);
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

double BendingRigidity::energy(const std::vector<Vec3>& x, double rigidity) const {
  double total = 0.0;
  for (std::size_t e = 0; e < elements_.size(); ++e) {
    const RigidityElement& element = elements_[e];
    for (std::uint32_t k = 0; k < element.row_count; ++k) {
      const double* a = coefficient_.data() + element.first_coefficient + k * element.vertex_count;
      Vec3 c = Vec3::Zero();
      for (std::uint32_t i = 0; i < element.vertex_count; ++i) c += a[i] * x[stencil_[element.first_vertex + i]];
      total += 0.5 * rigidity * weight_[e] * (scale_[element.first_row + k] * c).squaredNorm();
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
