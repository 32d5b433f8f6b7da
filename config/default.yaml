# sbd_cloth_node: the shipped default cloth, a 1 m x 1 m square hanging in front of the origin from its two top
# corners. Loaded into the node's private namespace by launch/cloth.launch (<rosparam command="load">), so every
# key here is ~<key>, e.g. /sbd_cloth/mesh/size. Bad values, and keys the node does not read (a typo), stop the
# node at startup with a message naming the key. Keys left out take the default given in their comment (the core's
# SolverOptions defaults; test_parameter_defaults checks that the comments, docs/node.md and cfg/Cloth.cfg agree).

# The cloth frame: positions, markers, obstacles and gravity are in it; grasp frames are looked up in it
# (string, not empty). Default: world.
frame_id: world
# Simulation ticks per second, Hz (finite, > 0): each tick advances 1 / rate s of ROS time (so /use_sim_time
# works). Default: 60.
rate: 60.0
# ~markers messages per second, Hz (finite, > 0), published only while someone subscribes. Default: 30.
publish_rate: 30.0
markers:
  # The wireframe (namespace cloth_edges) of ~markers: true (always), false (never) or auto (on a cloth of at most
  # 2500 vertices, 50 x 50: above it the lines cost nearly as many bytes as the surface and hide its stretch
  # colours). Default: auto.
  edges: auto
# A grasp whose follow_frame had no transform for this long, s of ROS time (> 0), holds its last pose and
# warns. Default: 0.5.
grasp_frame_timeout: 0.5
# Vertices held fixed at start-up and after ~reset (indices; with bending/pin_ring > 0 their ring neighbours
# are held too). Default: [] (none). Here: the two top corners of the 25 x 25 grid.
pins: [0, 24]

mesh:
  # Where the rest mesh comes from: grid (generated), obj (Wavefront file, keys file/scale/origin) or inline
  # (keys vertices/triangles/uvs). Default: grid.
  type: grid
  # Grid extent [width along the first axis, height along the second axis], m (both > 0). Default: [1.0, 1.0].
  size: [1.0, 1.0]
  # Vertices per side [nx, ny] (integers >= 2); vertex (i, j) has index j * nx + i. Default: [20, 20].
  # Here: 25 x 25.
  resolution: [25, 25]
  # Position of vertex 0 (the grid's first corner) [x, y, z] in frame_id, m. Default: [0.0, 0.0, 0.0].
  # Here: the top-left corner, so the cloth spans x = -0.5 .. 0.5 m and z = 1.5 .. 0.5 m above the ground.
  origin: [-0.5, 0.0, 1.5]
  # Plane of the grid: xy (lying flat, second axis +y) or xz (hanging, second axis pointing down -z).
  # Default: xy.
  # Here: hanging.
  plane: xz
  # Largest vertex count the node builds (integer >= 1); a larger mesh is refused at start-up (a grid before it is
  # built). Default: 250000 (a 500 x 500 lod cloth starts in about 8 s with about 1 GB; see docs/node.md
  # "Limits and failure behaviour").
  max_vertices: 250000

solver:
  # Substeps per tick (integer >= 1); more = stiffer and more accurate, linear cost. Default: 10. Live-tunable.
  substeps: 10
  # Gauss-Seidel iterations per substep (integer >= 1). Default: 1. Live-tunable.
  iterations: 1
  # Speed limit of free vertices, m/s (> 0): bounds the energy an unstable setting or a teleported grasp can
  # pump into the cloth. Default: 100.
  max_speed: 100.0
  # No mesh edge leaves a substep longer than this times its rest length (> 1; 0 = off): one iteration per
  # substep carries a whip's load along a fine mesh too slowly, and this bounds what it leaves (docs/algorithm.md
  # "Stretch limit"). Far beyond cloth hanging under its own weight at every preset; raise it for a knit that a
  # grasp pulls further than 20 %. Default: 1.2. Live-tunable.
  stretch_limit: 1.2
  # The bending rigidity where the substep is too long for its explicit step on this mesh (a fine mesh at few
  # substeps: the node warns at start-up; 50 x 50 at 30 Hz or 100 x 100 at 60 Hz with 10 substeps): false applies
  # it explicitly at a fraction of material/bending_rigidity (the cloth is softer); true solves it implicitly
  # (conjugate gradients) at the full rigidity, for a few sparse products per substep instead of one (a
  # 100 x 100 step 1.5 times as long). Within the range both are the same step. Default: false. Live-tunable.
  implicit_rigidity: false
  # Solver threads (integer >= 0; 0 = all cores). Every count gives bit-identical results. Default: 1 (the
  # second core is the marker thread's and rviz's; on a loaded 2-core machine the second thread pays less than
  # they lose). 2 runs a 100 x 100 cloth at 60 Hz in real time where a core is free (real-time factor 1.000
  # against 0.915, docs/results.md "Speed"). Fixed after start-up.
  threads: 1
  # Gravity [x, y, z] in the cloth frame, m/s^2 (finite). Default: [0.0, 0.0, -9.81]. Live-tunable.
  gravity: [0.0, 0.0, -9.81]

material:
  # Fabric preset setting the four values below from measurements (docs/materials.md): cotton_shirting, denim,
  # knit_jersey, silk, polyester, wool_suiting or terry_towel. Keys given here override it: this file sets the
  # four below to cotton_shirting's values, so remove them when choosing another preset here.
  # Default: cotton_shirting.
  preset: cotton_shirting
  # Mass per rest area, kg/m^2 (> 0). Default: 0.12 (the cotton_shirting preset's). Fixed after start-up.
  areal_density: 0.12
  # Compliance of stretch along the material axes, m/N (>= 0): 4 / tensile stiffness in N/m (the constraint
  # S_ii - 1 is twice the strain). Default: 0.004 (the cotton_shirting preset's, 1 kN/m). Live-tunable.
  stretch_compliance: 0.004
  # Compliance of shear, m/N (>= 0): 1 / shear stiffness in N/m per rad. Default: 0.04 (the
  # cotton_shirting preset's, 25 N/m). Live-tunable.
  shear_compliance: 0.04
  # Flexural rigidity per unit width, N m (>= 0; G = W c^3, W the weight per area, c the bending length of the
  # cantilever test). Default: 5e-6 (the cotton_shirting preset's, c = 16 mm). Live-tunable.
  bending_rigidity: 5.0e-6
  # SBD's normalised stretch constraint |f_i| - 1 instead of S_ii - 1 (bool, slower path). Default: false.
  normalize_stretch: false
  # Normalised shear constraint (cosine between the deformed axes) instead of S_12 (bool). Default: false.
  normalize_shear: false

damping:
  # XPBD Rayleigh damping of strain rates, beta in s (>= 0; large values also soften the cloth). Default: 0.
  # Live-tunable.
  strain: 0.0
  # Rigid-motion-preserving damping rate, 1/s (>= 0): settles swinging without slowing the fall. Default: 1.0.
  # Live-tunable.
  deformation: 1.0
  # Air drag rate, 1/s (>= 0): v *= exp(-rate h) per substep, damps rigid motion too. Default: 0.1.
  # Live-tunable.
  air_drag: 0.1

contact:
  # Distance the cloth keeps from obstacle surfaces, m (>= 0). Default: 0.005.
  thickness: 0.005

self_collision:
  # The cloth's contacts with itself (vertex-triangle and edge-edge, docs/algorithm.md), so that it folds and
  # crumples without passing through itself (bool). Default: true. Fixed after start-up.
  enabled: true
  # Distance the cloth keeps from itself, m (>= 0); 0 = automatic: half the mean rest edge length (here
  # 1 m / 24 / 2 = 0.021 m). Default: 0. Live-tunable.
  thickness: 0.0
  # Coulomb friction coefficient between layers (>= 0). Default: 0.5. Live-tunable.
  friction: 0.5

bending:
  # Bending model: none, crossover, dihedral, isometric, adaptive or lod (see docs/algorithm.md). Default: lod.
  # Fixed after start-up, as are the levels, level_span, tight_level_offset and pin_ring.
  model: lod
  # Ring level of the springs of free vertices (integer: 0 = automatic from level_span, or >= 2). Default: 0.
  loose_level: 0
  # Ring level of the springs of held vertices (integer: 0 = loose level + tight_level_offset, or > loose level).
  # Default: 0.
  tight_level: 0
  # Automatic loose level = max(2, round(level_span * rest bounding-box diagonal / mean rest edge length)):
  # the spring span as a fraction of the diagonal (> 0). Default: 0.02.
  level_span: 0.02
  # Automatic tight level = loose level + this (integer >= 1). Default: 2.
  tight_level_offset: 2
  # A pin or grasp also holds the vertex's neighbours up to this ring (integer >= 0; 0 = the vertex alone).
  # The held patch is rigid: its triangles count half in the bending rigidity (docs/algorithm.md). Default: 1.
  pin_ring: 1
  # Compliance of the spring network, m/N per unit strain, as for material/stretch_compliance (>= 0).
  # Default: 1e-4 (the former default membrane's; 40 times stiffer than cotton_shirting's, presets leave it).
  # Live-tunable.
  spring_compliance: 1.0e-4
  # Crossover and loose springs also resist compression (adds bending stiffness; tight springs never do).
  # Default: false.
  compression_springs: false
  # Inverse bending modulus of the dihedral and isometric models, 1/(N m) (>= 0; 1e4 = 1e-4 N m, cotton-like).
  # Default: 1e4. Live-tunable.
  bending_compliance: 10000.0

# Rigid obstacles, a list of maps. Default: [] (none). Fields per type:
#   plane:   point [x, y, z] m (default [0, 0, 0]), normal [x, y, z] (default [0, 0, 1]); the half-space below
#            is solid (a table top or the floor)
#   sphere:  center [x, y, z] m (default [0, 0, 0]), radius m (required, > 0)
#   box:     center, rpy [roll, pitch, yaw] rad (default [0, 0, 0]), half_extents [x, y, z] m (required, > 0)
#   capsule: center, rpy (axis = rotated z axis), half_length m (required, >= 0), radius m (required, > 0)
#   mesh:    file (required: path, file:// or package:// URL; STL, DAE, OBJ, ...), scale (number or [x, y, z],
#            default 1), center, rpy
#   every type: friction, Coulomb coefficient (>= 0), default 0.5; padding, m the shape is grown by (>= 0),
#   default 0; name (the name in ~state), default obstacle_<i>; frame, a tf frame the obstacle moves with (its
#   pose keys are then relative to it), default none: fixed in the cloth frame
# Here: the floor.
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.5}
# The robot's collision geometry as obstacles, each following its link's tf frame (docs/node.md "The robot").
robot:
  # Name of the parameter holding the URDF, e.g. /robot_description (string). Default: "" (no robot).
  description: ""
  # links: the links to use ([string]). Default: every link with collision geometry.
  # Extra distance kept from every link, m (>= 0). Default: 0.
  padding: 0.0
  # Coulomb coefficient of every link (>= 0). Default: 0.5.
  friction: 0.5

diagnostics:
  # /diagnostics: the "cloth" status is WARN above this max edge stretch (current / rest length, > 1).
  # Default: 1.5.
  max_stretch: 1.5
  # ... and when more than this fraction of the triangles is degenerate (0 .. 1). Default: 0.01.
  degenerate_fraction: 0.01
