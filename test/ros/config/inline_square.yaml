# rostest scenario test/ros/markers_inline.test: a 2-triangle unit square given inline, in a non-default
# frame and at a non-default rate.
# Frame of the published positions (default world).
frame_id: cloth_test_frame
# Timer rate, Hz (default 60).
rate: 30
mesh:
  # inline: vertices, triangles and optional uvs given as flat lists.
  type: inline
  # x, y, z per vertex, m: the square (0,0,0) (1,0,0) (1,1,0) (0,1,0) lifted to z = 0.5.
  vertices: [0.0, 0.0, 0.5,  1.0, 0.0, 0.5,  1.0, 1.0, 0.5,  0.0, 1.0, 0.5]
  # 3 vertex indices per triangle (0-based).
  triangles: [0, 1, 2,  0, 2, 3]
  # u, v per vertex (optional; rescaled so the material area equals the 3D area).
  uvs: [0.0, 0.0,  1.0, 0.0,  1.0, 1.0,  0.0, 1.0]
solver:
  # No gravity: the cloth stays at its rest shape, which the marker expectations are computed from.
  gravity: [0.0, 0.0, 0.0]
# The wireframe explicitly on (its default, 'auto', would draw it too at 4 vertices).
markers:
  edges: true
