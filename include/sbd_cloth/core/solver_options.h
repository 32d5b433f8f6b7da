// Options of the cloth solver: a plain struct with SI units and documented defaults, and a validate().
#pragma once

#include <sbd_cloth/core/types.h>

#include <optional>
#include <string>

namespace sbd_cloth {

/// How the cloth resists bending and how load spreads away from pins (docs/algorithm.md "Bending and load spreading").
enum class BendingModel {
  kNone,       ///< SBD triangles only.
  kCrossover,  ///< a distance spring across every interior edge, between the two opposite vertices
  kDihedral,   ///< a dihedral-angle constraint per interior edge (Mueller et al. 2007)
  kIsometric,  ///< isometric bending, constant-Q quadratic energy per interior edge (Bergou et al. 2006)
  kAdaptive,   ///< springs to every vertex at ring 2..k: k = loose level (free) or tight level (held)
  kLod,        ///< as kAdaptive, but only to the vertices exactly at ring k (the paper's LOD connection)
};

/// "none", "crossover", "dihedral", "isometric", "adaptive", "lod".
const char* bendingModelName(BendingModel model);
/// The model called `name`, or nothing for an unknown name.
std::optional<BendingModel> parseBendingModel(const std::string& name);

struct BendingOptions {
  BendingModel model = BendingModel::kLod;
  /// Ring level of the springs of free vertices (>= 2; 0 = automatic from the mesh, see level_span).
  int loose_level = 0;
  /// Ring level of the springs of pinned and grasped vertices (> loose level; 0 = loose level +
  /// tight_level_offset).
  int tight_level = 0;
  /// Automatic loose level: the physical span of a spring as a fraction of the rest bounding-box diagonal L,
  /// loose level = max(2, round(level_span L / mean rest edge length)), so a spring spans the same distance
  /// at every resolution.
  double level_span = 0.02;
  /// Automatic tight level = loose level + tight_level_offset (>= 1).
  int tight_level_offset = 2;
  /// Pinning or grasping a vertex also holds its neighbours up to this ring (0 = the vertex alone), so the
  /// support is a small patch instead of a point where triangles degenerate.
  int pin_ring = 1;
  /// XPBD compliance of the spring network, m/N per unit strain, as for the stretch compliance: under a
  /// uniform strain the springs store the energy of a membrane of this compliance, at every resolution.
  /// The default is the former default membrane's stretch compliance (10 kN/m). The material presets do not
  /// set it, so it is 40 times stiffer than cotton_shirting's membrane (4e-3): the springs shorten the load
  /// path near pins and grasps (the paper's job for them), and the fabric's stretch is the membrane's.
  double spring_compliance = 1e-4;
  /// The crossover springs and the loose k-ring springs also resist compression (bilateral distance
  /// constraints), which adds bending stiffness. Off by default: measured on a 100 x 100 cloth hanging from a
  /// corner, bilateral loose springs fight the strain triangles next to the pin (max edge stretch 2.0
  /// instead of 1.6). Tight springs are always tension-only.
  bool compression_springs = false;
  /// Inverse bending modulus 1 / k_b, 1/(N m), of the dihedral and isometric models (cotton: k_b about
  /// 1e-5..1e-4 N m).
  double bending_compliance = 1e4;
};

/// Self-collision: vertex-triangle and edge-edge contacts between parts of the cloth that are not close in its
/// rest shape (self_collision.h, docs/algorithm.md "Self-collision").
struct SelfCollisionOptions {
  /// On by default: without it a folded or crumpled cloth passes through itself. A cloth without self-contacts
  /// costs little more with it (its broad phase culls flat patches: 1.23x for a 100 x 100 curtain), a cloth that got
  /// through itself anyway (a grasp teleported by metres) is untangled, and a cloth crushed into a wad keeps
  /// the stage within its per-step budget (docs/results.md, "self_collision").
  bool enabled = true;
  /// Distance the cloth keeps from itself, m. 0 = automatic: half the mean rest edge length, which keeps
  /// every rest neighbour outside a vertex's own triangles (at least about 0.7 edge lengths away on a
  /// regular mesh) out of contact in the rest shape, scales with the resolution like the mesh's own detail,
  /// and is thicker than what a vertex at 2 m/s moves in one default substep at 100 x 100 (3.3 mm against
  /// 5 mm). A mesh-relative 0 rather than a length, so that one default suits every mesh and resolution.
  double thickness = 0.0;
  /// Coulomb coefficient between layers (static = kinetic), >= 0: a folded towel does not slide apart.
  double friction = 0.5;
};

struct SolverOptions {
  // --- time integration (small steps, Macklin et al. 2019) ---
  /// Substeps per step() call; each substep predicts, solves and updates velocities (>= 1).
  int substeps = 10;
  /// Gauss-Seidel iterations over all constraints per substep (>= 1). Many substeps of one iteration converge
  /// better than one substep of many iterations.
  int iterations = 1;
  /// Gravity in the cloth frame, m/s^2.
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);

  // --- material (defaults: the cotton_shirting preset of material_presets.h, sources in docs/materials.md) ---
  /// Areal density, kg/m^2. Vertex masses are lumped: each triangle gives a third of its rest-area mass to
  /// each of its vertices.
  double areal_density = 0.12;
  /// XPBD compliance of the two stretch constraints, m/N per unit strain. Divided by each triangle's rest
  /// area, so stiffness does not depend on the resolution. The constraint is S_ii - 1 = 2 e for a small
  /// strain e, so a membrane of tensile stiffness Y (N/m) has compliance 4 / Y (4e-3: Y = 1 kN/m).
  double stretch_compliance = 4e-3;
  /// XPBD compliance of the shear constraint, m/N: 1 / shear stiffness (N/m per rad of shear angle; the
  /// constraint S_12 is the shear angle for small strains). 0.04: 25 N/m.
  double shear_compliance = 0.04;
  /// Flexural rigidity per unit width, N m (G = W c^3 of the cantilever test, W the weight per area, c the
  /// bending length): curvature elements of bending_rigidity.h, alongside the bending model's springs, with
  /// the same bending at every resolution. 0 disables them.
  double bending_rigidity = 5e-6;
  /// How the rigidity is applied when the substep is too long for its explicit step on this mesh
  /// (ClothSolver::bendingRigidityRatio() > 1: a fine mesh at few substeps). false: explicitly, each vertex's
  /// move divided by its ratio r_v, which keeps the step stable but gives that vertex G / r_v (the cloth is
  /// softer than bending_rigidity says). true: implicitly (BendingRigidity::solveImplicit(): backward Euler
  /// by conjugate gradients, a few sparse products per substep instead of one), which gives the full G at
  /// every substep count. In the exact range both are the explicit step. Only with iterations = 1 (more
  /// iterations solve the rigidity's elements by XPBD). Live.
  bool implicit_rigidity = false;
  /// Stretch constraints on |f_i| - 1 instead of S_ii - 1 (SBD's normalised variant).
  bool normalize_stretch = false;
  /// Shear constraint on the cosine between the deformed material axes instead of S_12 (decouples shear
  /// from stretch).
  bool normalize_shear = false;

  // --- damping (each one independent of the time step and of the substep count) ---
  /// XPBD Rayleigh damping coefficient beta, s (Macklin et al. 2016, eq. 26): damps strain rates only, leaves
  /// rigid motion alone. Its weight gamma = alpha beta / h grows with the per-triangle compliance
  /// alpha = compliance / rest area, so a fine mesh is damped (and softened) far more by the same beta.
  /// 0 disables.
  double strain_damping = 0.0;
  /// Rate of Mueller et al. 2007 (section 3.5) rigid-motion-preserving velocity damping, 1/s: each substep
  /// moves the velocities towards the cloth's best-fit rigid motion by the fraction 1 - exp(-rate h).
  /// 0 disables.
  double deformation_damping = 1.0;
  /// Linear air drag rate, 1/s: v *= exp(-rate h) per substep (damps rigid motion too). 0 disables.
  double air_drag = 0.1;

  /// Speed limit of free vertices, m/s: faster ones are slowed to it after every substep. Nothing in cloth
  /// handling moves this fast; the limit keeps an unstable configuration (e.g. very stiff, dense springs at
  /// too few substeps) or a teleported grasp from pumping energy into the cloth without bound.
  double max_speed = 100.0;
  /// Edge length over rest length that no mesh edge leaves a substep beyond (the stretch limit,
  /// docs/algorithm.md "Stretch limit"), > 1, or 0 to switch it off. One iteration per substep carries a
  /// whip's load along a fine mesh too slowly (a 100 x 100 cloth falling from a corner stretched edges
  /// to 1.59 without it). The default 1.2 lies far beyond cloth hanging under its own weight at every preset
  /// (the softest, knit_jersey at 25.5 N/m, strains about 7 % at the top of a 1 m drop); a knit that a grasp
  /// pulls further needs a higher limit. Live: takes effect at the next substep.
  double stretch_limit = 1.2;

  // --- contact ---
  /// Distance the cloth keeps from obstacle surfaces, m.
  double collision_thickness = 0.005;

  BendingOptions bending;
  SelfCollisionOptions self_collision;

  // --- threads ---
  /// Threads the solver uses (0 = all cores this process may use). The colours of the springs and triangles
  /// and the per-vertex loops are split into chunks of a fixed size, so every thread count gives
  /// bit-identical results. Default 1: see docs/results.md ("Speed") for the measured reason.
  int threads = 1;

  /// Empty when every option is usable, else one line per problem naming the option.
  std::string validate() const;
};

}  // namespace sbd_cloth
