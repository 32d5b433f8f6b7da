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
# Without self-collision (the node's default is on): these tests are about finite states and the rate under
# extreme grasps. With it, the core untangles a teleported cloth within about 10 steps, but in this node run it
# stayed partly tangled, half its steps ran out of the self-collision budget, and the 1 s windows fell to
# 53 Hz of 60 under a load of 5 (docs/results.md, "self_collision").
self_collision: {enabled: false}
