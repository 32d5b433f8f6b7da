# test/ros/markers_no_wireframe.test: a 51 x 51 grid (2601 vertices, one row and column above
# kAutoEdgeMaxVertices = 2500), so the default markers/edges 'auto' leaves the wireframe out. No gravity: the cloth
# stays at rest, so its marker points can be compared with ~state.
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [51, 51]
  origin: [0.0, 0.0, 1.0]
  plane: xz
solver:
  gravity: [0.0, 0.0, 0.0]
