// Reads the cloth's rest mesh from ROS parameters (ROS adapter) and builds it with the core loaders.
//
// Keys, relative to the NodeHandle passed in (the node's private namespace, so "/sbd_cloth/mesh/..."):
//   mesh/type  string: grid (default) | obj | inline
//   grid:   mesh/size [width, height] m (default [1, 1]); mesh/resolution [nx, ny] vertices per side
//           (default [20, 20]); mesh/origin [x, y, z] m, position of vertex 0 (default [0, 0, 0]);
//           mesh/plane xy (lying flat, default) | xz (hanging, second axis pointing down -z)
//   obj:    mesh/file path or package://<package>/<path> (required); mesh/scale (default 1); mesh/origin
//   inline: mesh/vertices (3 numbers per vertex, m); mesh/triangles (3 indices per triangle);
//           mesh/uvs (optional, 2 numbers per vertex)
//   every type: mesh/max_vertices (default kDefaultMaxVertices): a larger mesh is refused (a grid before it is
//           built, an OBJ or inline mesh once read), before the solver is built
// Every error message starts with the full parameter key and says what was expected and what was given.
#pragma once

#include <ros/node_handle.h>
#include <sbd_cloth/core/mesh.h>
#include <sbd_cloth/ros/parameters.h>

#include <string>
#include <vector>

namespace sbd_cloth {

/// Default of mesh/max_vertices. Measured here with the default lod bending: a 500 x 500 grid starts in about
/// 8 s with 0.95 GB peak RSS; 1000 x 1000 took about 100 s and 6.9 GB peak (4.6 GB running, 24 s per tick).
constexpr int kDefaultMaxVertices = 250000;

/// A mesh built from parameters, with what to tell the user about it.
struct LoadedMesh {
  ClothMesh mesh;
  /// One line naming the source and its settings, e.g. "grid 25 x 25 vertices, 1 x 1 m, plane xz, origin
  /// (-0.5, 0, 1.5) m", for the startup log.
  std::string description;
  /// Keys under mesh/ that the chosen type does not use (typos, leftovers), then the core's meshWarnings().
  /// Not errors: the node logs them with ROS_WARN and runs.
  std::vector<std::string> warnings;
};

/// Reads mesh/* from nh and builds the mesh. Defaults: a 20 x 20 grid of 1 x 1 m lying in the xy plane.
/// \throw ParameterError on a wrong type, length or value of a key (unknown mesh/type or mesh/plane, missing
///        mesh/file, unknown package in a package:// URL), or a mesh of more than mesh/max_vertices vertices.
/// \throw MeshError from the core loaders, with the message qualified by the full key (for example
///        "/sbd_cloth/mesh/triangles: triangle 1 has vertex index 7, but there are only 4 vertices").
LoadedMesh loadMeshParameters(const ros::NodeHandle& nh);

/// Turns the value of mesh/file into an absolute path: package://<package>/<path> via ros::package::getPath,
/// file://<path> and absolute paths as they are, relative paths against the working directory (under
/// roslaunch that is $ROS_HOME, so prefer package:// or absolute paths). Does not check that the file exists.
/// `key` is the full parameter key, used in errors.
/// \throw ParameterError on an empty value, a malformed URL or an unknown package.
std::string resolveMeshPath(const std::string& value, const std::string& key);

}  // namespace sbd_cloth
