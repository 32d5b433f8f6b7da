# rostest scenario test/ros/node_rates.test: a 6 x 5 hanging grid (30 vertices, 2 * 5 * 4 = 40 triangles) pinned at
# its two top corners, stepped at 50 Hz with markers at 10 Hz, so both rates differ from their defaults.
# Simulation ticks per second, Hz.
rate: 50.0
# ~markers per second, Hz.
publish_rate: 10.0
# The two top corners, vertices (0, 0) and (5, 0).
pins: [0, 5]
mesh:
  type: grid
  # [width, height], m.
  size: [0.5, 0.4]
  # [nx, ny] vertices per side.
  resolution: [6, 5]
  # Position of vertex 0, m.
  origin: [0.0, 0.0, 1.0]
  # Hanging, second axis pointing down.
  plane: xz
