# rostest scenario test/ros/node_extreme_gravity.test: the default cloth (25 x 25, 1 m, pinned at its two top
# corners 1.5 m above the floor plane) under 100 g.
rate: 60.0
pins: [0, 24]
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [25, 25]
  origin: [-0.5, 0.0, 1.5]
  plane: xz
solver:
  gravity: [0.0, 0.0, -1000.0]
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.5}
