# rostest scenario test/ros/markers.test: a small hanging grid, 4 x 3 vertices -> 12 vertices, 12 triangles,
# 23 edges. frame_id and rate are left out on purpose, so their defaults (world, 60 Hz) are what is tested.
mesh:
  # grid (default), obj or inline.
  type: grid
  # [width, height], m: dx = 0.6 / 3 = 0.2 m, dy = 0.4 / 2 = 0.2 m.
  size: [0.6, 0.4]
  # [nx, ny] vertices per side; vertex (i, j) has index j * nx + i.
  resolution: [4, 3]
  # Position of vertex 0, m.
  origin: [1.0, 2.0, 3.0]
  # xz: hanging, second axis pointing down (-z), so vertex (i, j) = origin + (0.2 i, 0, -0.2 j).
  plane: xz
solver:
  # No gravity: the cloth stays at its rest shape, which the marker expectations are computed from.
  gravity: [0.0, 0.0, 0.0]
