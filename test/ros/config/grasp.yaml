# rostest scenario test/ros/node_grasp.test: a 9 x 9 grid of 0.4 m x 0.4 m hanging (xz) from z = 1 m, x = 0 .. 0.4
# m, nothing pinned and no gravity at start-up, so it waits in place for the test's grasp of its top row; the test
# then turns gravity on with dynamic_reconfigure. Mass 0.1 kg/m^2 * 0.16 m^2 = 0.016 kg, weight 0.15696 N.
rate: 60.0
# A lost grasp frame is noticed after 0.3 s.
grasp_frame_timeout: 0.3
mesh:
  type: grid
  size: [0.4, 0.4]
  resolution: [9, 9]
  origin: [0.0, 0.0, 1.0]
  plane: xz
solver:
  # No gravity until the test switches it on (live tuning).
  gravity: [0.0, 0.0, 0.0]
material:
  areal_density: 0.1
damping:
  # Strong damping, so that the hanging cloth comes to rest within a few seconds.
  deformation: 5.0
  air_drag: 1.0
