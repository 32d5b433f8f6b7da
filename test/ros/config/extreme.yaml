# rostest scenario test/ros/node_extreme_grasp.test: a 21 x 21 cloth of 0.5 m x 0.5 m hanging (xz) from z = 1 m,
# nothing pinned: test_extreme.py grasps it (top row, or the two top corners) and teleports / pulls the frames.
rate: 60.0
grasp_frame_timeout: 0.5
mesh:
  type: grid
  size: [0.5, 0.5]
  resolution: [21, 21]
  origin: [0.0, 0.0, 1.0]
  plane: xz
