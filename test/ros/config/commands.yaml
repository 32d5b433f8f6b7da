# rostest scenario test/ros/node_commands.test: a 5 x 5 grid of 0.4 m x 0.4 m lying flat at z = 1 m (vertex (i, j)
# = index 5 j + i at (0.1 i, 0.1 j, 1)), pinned at vertices 0 and 4, the two corners of its first row, so it
# swings down around them while the tests pin, grasp and reset it.
rate: 60.0
# Start-up pins, also what ~reset restores.
pins: [0, 4]
mesh:
  type: grid
  size: [0.4, 0.4]
  resolution: [5, 5]
  origin: [0.0, 0.0, 1.0]
  plane: xy
