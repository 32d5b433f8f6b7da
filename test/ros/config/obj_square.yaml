# rostest scenario test/ros/markers_obj.test: an OBJ file found through a package:// URL, scaled and shifted.
mesh:
  # obj: a Wavefront file (keys file, scale, origin).
  type: obj
  # Path or package://<package>/<path> URL, resolved with ros::package::getPath.
  file: package://sbd_cloth/test/ros/data/square_2x2.obj
  # Factor applied to the file's coordinates (default 1).
  scale: 0.5
  # Shift applied after scaling, m (default [0, 0, 0]).
  origin: [0.0, 0.0, 1.0]
solver:
  # No gravity: the cloth stays at its rest shape, which the marker expectations are computed from.
  gravity: [0.0, 0.0, 0.0]
