// Physical bending rigidity of the cloth: a plate bending energy G/2 * integral of |II|^2 (the Kirchhoff
// plate with Poisson's ratio 0, II the second fundamental form) that the mesh reproduces at every resolution,
// so the same rigidity G (N m, the flexural rigidity per unit width that the cantilever test measures, G = W
// c^3) gives the same bending on every mesh.
//
// Discretisation (docs/algorithm.md "Bending rigidity" has the derivation and the measurements): for each
// interior edge e, Bergou, Wardetzky, Harmon, Zorin, Grinspun 2006 ("A Quadratic Bending Model for
// Inextensible Surfaces") give the linear hinge measure v_e = sum_i K_i x_i with the cotangent weights K of
// the edge's four vertices. For a surface near its flat rest state, v_e = 1/2 <II, P_e> n, P_e = sum_i K_i
// p_i p_i^T from the rest positions p_i in the triangle's plane, exactly for a quadratic surface on any
// triangulation. Each triangle fits II by least squares to the relations of its own hinged edges and those
// of the triangles across them (up to 9; exact for a quadratic patch), and adds the fit's residual (zero for
// a quadratic patch) to its energy: E_t = G/2 A (|II_11|^2 + |II_22|^2 + 2 |II_12|^2 + |r|^2 / A^2). Without
// the residual, the hinge patterns a triangle's fit does not see make the plate soft (a clamped strip
// drooped 1.5 to 1.8 times the elastica's, the more the narrower); with it, the strip converges on the
// elastica with an error that halves with the cell size. Every term is a fixed linear combination of a few
// positions, i.e. a linear XPBD vector constraint. (Imposing t^T II t = 0 on a free edge, the moment-free
// condition, instead of fitting boundary triangles to their neighbours' hinges, left the boundary row's curl
// unseen.) Measured (test_bending_rigidity): the energy of a cylinder is the plate's G/2 kappa^2 A in every
// direction on both grid triangulations and on grids jittered by +-30 % of the spacing, up to the cylinder's
// turn per cell phi: the elements compare hinge vectors that point along normals turned against each other
// across their patch, and store about 1 + 2 phi^2 (bent along the grid) to 1 + 3.5 phi^2 (along the diagonal)
// times the plate's energy, so folds a few cells across are too stiff (docs/results.md "Large turns per
// cell"). Bergou's own per-edge energy depends on the bending direction (3x more along a grid diagonal), and
// a vertex Laplacian energy (mean curvature only, Poisson's ratio 1) lets free edges curl at no cost: a
// 4-cell cantilever strip then droops twice the elastica's.
#pragma once

#include <sbd_cloth/core/constraint_stage.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/core/topology.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace sbd_cloth {

/// The constraints of one triangle, each a linear vector constraint C_k = scale_k sum_i a_ki x_stencil(i) with
/// XPBD compliance 1 / G: rows 0-2 are II_11, II_22, II_12 (scale sqrt(A), sqrt(A), sqrt(2 A)), the
/// following rows the residual of the least-squares fit of II to the hinges (zero for a quadratic patch; scale
/// 1 / sqrt(A), see the file comment).
struct RigidityElement {
  std::uint32_t first_vertex;  ///< stencil entries [first_vertex, first_vertex + vertex_count)
  std::uint32_t vertex_count;
  std::uint32_t row_count;  ///< 0 where the fit is singular (the element then adds nothing)
  std::uint32_t triangle;   ///< the rest mesh's triangle
};

/// One element's rows as a fit gives them: row k is scale[k] * sum_i coefficient[k * vertex_count + i] x_i.
struct RigidityElementRows {
  /// Bounded on any mesh: a triangle's own 3 hinged edges and the 2 outer edges of each of the 3 triangles
  /// across them; its 3 corners, the 3 vertices across, and the 6 beyond those triangles' outer edges. Fixed
  /// capacities keep the fits off the heap.
  static constexpr int kMaxHinges = 9;
  static constexpr int kMaxStencil = 12;
  int row_count = 0;  ///< 3 + (hinges - 3)
  std::array<double, kMaxHinges> scale;
  std::array<double, kMaxHinges * kMaxStencil> coefficient;  ///< 1/m^2
};

/// The implicit rigidity step's state between substeps (BendingRigidity::solveImplicit()): the last
/// substep's move d of every vertex and K d, its warm start. Empty (h = 0) at first, and after the holds, the
/// positions or the matrix changed.
struct RigidityWarmStart {
  std::vector<Vec3> move, matrix_times_move;
  double h = 0.0;  ///< the substep of `move`, s; 0: no warm start
  void clear() { h = 0.0; }
};

class BendingRigidity {
 public:
  /// One element per triangle of the rest mesh (skipped where its relations are singular: a degenerate
  /// triangle, or a mesh too small to fit II). Cloth is flat at rest: a curved rest mesh gives the
  /// material's metric, not a rest curvature (Bergou et al.'s model has none either).
  BendingRigidity(const ClothMesh& mesh, const MeshTopology& topology);
  /// The same, on a rest shape shared with other parts of a solver (it keeps `rest`).
  BendingRigidity(std::shared_ptr<const RestShape> rest, const MeshTopology& topology);

  std::size_t size() const { return elements_.size(); }
  /// Vector constraints in all (3 per element plus the fit residuals).
  std::size_t rows() const { return row_count_; }

  /// One sweep for rigidity G (N m, > 0) at substep h (s) on positions x.
  /// With `lambda` null (one iteration per substep, the solver's default) the elastic force -G K x_start of
  /// the assembled matrix at the substep's start positions x_start moves every free vertex by h^2 w_v G (K
  /// x_start)_v (what XPBD's projections of the elements reduce to in the compliant range, at a fraction of
  /// their cost; taken at x_start, the settled shape does not depend on h), divided by r_v = h^2 G w_v sum_j
  /// |K_vj| where r_v > 1 (Gershgorin's bound: stable, but the rigidity there is G / r_v; numericalRatio()
  /// reports the worst r_v, and r ~ h^2, so more substeps restore the exact range). With `lambda` (3 per row,
  /// iterations > 1; keepElementRows() first, else std::logic_error), standard XPBD over the elements on x,
  /// exact at convergence (x_start unused).
  /// `parallel` (optional) runs the matrix rows in chunks on the solver's threads: each row reads x_start
  /// only and writes its own vertex, so every thread count gives the same bits. The element sweep stays
  /// serial.
  void solve(double rigidity, double h, Vec3* x, const Vec3* x_start, const double* inverse_masses, double* lambda,
             Vec3* held_impulse, const ParallelChunks* parallel = nullptr) const;

  /// The same rigidity G as solve() with lambda null, taken implicitly (backward Euler on the rigidity
  /// alone), for substeps too long for the explicit step (numericalRatio() > 1): the move d of the free
  /// vertices solves (M + h^2 G K) d = -h^2 G K x, i.e. the elastic force is taken at the positions it moves
  /// them to, which is stable at every h and settles where -G K x balances the other forces, as the explicit
  /// step does in its exact range. Conjugate gradients (Hestenes and Stiefel 1952) with the diagonal as
  /// preconditioner, from the last substep's d (`warm`), until the residual's preconditioned norm is
  /// kImplicitTolerance of the right-hand side's (at least one iteration, at most kImplicitMaxIterations).
  /// Adds the holders' reaction at the moved positions to held_impulse. Every reduction is summed in fixed
  /// chunks in chunk order, so every thread count gives the same bits. Returns the iterations taken.
  int solveImplicit(double rigidity, double h, Vec3* x, const double* inverse_masses, Vec3* held_impulse,
                    RigidityWarmStart* warm, const ParallelChunks* parallel = nullptr) const;
  static constexpr double kImplicitTolerance = 1e-2;
  static constexpr int kImplicitMaxIterations = 100;

  /// Keeps every element's rows (108 coefficients per interior triangle: 107 MB at 250 x 250), which the
  /// iterated solve (a non-null `lambda`) needs; the one-iteration solve needs only the assembled matrix.
  /// Idempotent.
  void keepElementRows();

  /// Energy G/2 sum w_e |C|^2 of positions x, J (for tests and experiments); w_e is the element's weight
  /// (setHeld()). It fits every element again, unless keepElementRows() kept the rows (the same values).
  double energy(const std::vector<Vec3>& x, double rigidity) const;

  /// Vertex v is held (pinned or grasped: it moves rigidly with its holder) or released. A triangle whose three
  /// corners are held lies inside a rigid holder and does not bend there; its element still measures the
  /// bending of the free cloth at the holder's rim through the hinges it shares with it, of which only the
  /// free side bends, so it counts with weight kHeldElementWeight (docs/algorithm.md "Bending rigidity": at
  /// full weight a clamped 25-cell strip was 6 % too stiff, without these elements 18 % too soft). The matrix
  /// rows the changed elements reach are assembled again, in the constructor's order (a mesh whose holds are
  /// all released has the constructor's matrix to the bit).
  void setHeld(VertexIndex v, bool held);
  static constexpr double kHeldElementWeight = 0.5;

  /// max over free vertices of r_v = h^2 G w_v sum_j |K_vj| for the given inverse masses: <= 1 means the
  /// one-iteration solve applies the rigidity exactly; above, the vertex gets G / r_v.
  double numericalRatio(double rigidity, double h, const std::vector<double>& inverse_masses) const;

 private:
  // The rest mesh, from which an element is fitted again (fitElement()) where its rows are needed after the
  // constructor.
  std::shared_ptr<const RestShape> rest_;
  std::vector<std::array<std::uint32_t, 3>> across_edge_;  // per triangle and edge: the triangle across it
  std::vector<RigidityElement> elements_;
  std::vector<VertexIndex> stencil_;
  std::size_t row_count_ = 0;
  std::vector<double> weight_;  // per element: 1, or kHeldElementWeight when held
  std::vector<std::uint32_t> element_offsets_, elements_of_;  // per vertex: the elements whose stencil has it
  std::vector<char> held_;                                    // per vertex
  // keepElementRows(): per element its first row and first coefficient, per row its scale, and the
  // coefficients.
  bool rows_kept_ = false;
  std::vector<std::uint32_t> kept_first_row_, kept_first_coefficient_;
  std::vector<double> kept_scale_, kept_coefficient_;
  // The energy as one sparse symmetric matrix, E = G/2 sum_ij K_ij x_i . x_j (CSR over vertices): the
  // explicit sweep of the compliant range costs its nonzeros instead of every element's rows.
  std::vector<std::uint32_t> matrix_offsets_;
  std::vector<VertexIndex> matrix_columns_;
  std::vector<double> matrix_values_;
  std::vector<double> row_sums_;  // sum_j |K_ij| per vertex: the explicit sweep's stability bound
  std::vector<std::uint32_t>
      diagonal_entry_;  // per vertex: the CSR entry of K_vv (the implicit step's preconditioner)
  // The explicit sweep's copy of x_start, four doubles a vertex from a 32-byte boundary (x, y, z, 0), so that
  // the product loads each vertex in one instruction: scratch of solve(), which one thread calls at a time.
  mutable std::vector<double> start_lanes_;
  // solveImplicit()'s scratch: per vertex the residual, the preconditioned residual, A p and K p (K x at
  // first), the mass and the preconditioner's inverse, the search direction p (as lanes in the layout of
  // start_lanes_ with SIMD, in `p` without), and per chunk the partial sums of the reductions.
  struct ImplicitScratch {
    std::vector<Vec3> residual, preconditioned, a_times_p, k_times_p, p;
    std::vector<double> mass, inverse_preconditioner, p_lanes, partial_a, partial_b;
  };
  mutable ImplicitScratch implicit_;

  /// Fits element e's rows on the rest mesh: false where they are singular.
  bool fitElement(std::size_t e, RigidityElementRows* rows) const;
  /// Sums row v of the matrix again, and its row sum, from the fits of its elements (`fits[k]` is element
  /// `fitted[k]`'s, `fitted` ascending).
  void assembleRow(VertexIndex v, const std::vector<std::uint32_t>& fitted,
                   const std::vector<RigidityElementRows>& fits, std::vector<std::uint32_t>& column_entry);
};

}  // namespace sbd_cloth
