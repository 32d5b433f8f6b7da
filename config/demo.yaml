# launch/demo.launch: a 1 m x 1 m cloth (25 x 25 vertices) held flat 1.2 m above the floor, pinned at two adjacent
# corners; it swings down and its free half lands and drapes on a table top at z = 0.8 m. Keys as in config/default.yaml, which
# documents each one; what is not set here takes its default.
frame_id: world
rate: 60.0
publish_rate: 30.0
# The two corners of the first row: vertex (0, 0) and (24, 0), at y = -0.5 m.
pins: [0, 24]
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [25, 25]
  # Lying flat (xy) 1.2 m above the floor, centred on the z axis: x, y = -0.5 .. 0.5 m.
  origin: [-0.5, -0.5, 1.2]
  plane: xy
# The table top, 0.8 m above the floor (the slab marker is 2 m x 2 m; the obstacle is the infinite plane).
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.8], normal: [0.0, 0.0, 1.0], friction: 0.5}
