# rostest scenario test/ros/self_collision_fold.test (and _disabled): a 25 x 25 cloth of 1 m x 1 m lying on a
# table plane at z = 0, 5 mm above it (contact/thickness); test_self_collision.py folds it in half.
rate: 60.0
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [25, 25]
  origin: [0.0, 0.0, 0.005]
  plane: xy
self_collision: {enabled: true}  # the default, named because the scenario is about it
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.5}
# The material this scenario was tuned on (the node's defaults before the cotton_shirting preset): under the test
# suite's load the hand's path reaches the node in steps, and the softer default cloth (shear 25 N/m) then
# slipped off the lower half (24 of 62 vertices over it, 3 runs of 4, while it passed alone and the
# deterministic `sbd_cloth_experiment --experiment self_collision` folds the default cloth with 290 over it).
# Here: what the fold checks is self-collision, not the fabric.
material: {areal_density: 0.1, stretch_compliance: 1.0e-4, shear_compliance: 1.0e-3, bending_rigidity: 0.0}
