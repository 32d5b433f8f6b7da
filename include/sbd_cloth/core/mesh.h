// The cloth's rest mesh and the loaders that build it (grid, OBJ file, inline arrays).
//
// All loaders validate what they build and throw MeshError with one message that names the source
// (file or parameter) and the offending element; a ClothMesh that a loader returned is always usable by
// the solver: finite positions, indices in range, no zero-area rest triangle in 3D or in material space.
#pragma once

#include <sbd_cloth/core/types.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace sbd_cloth {

/// Thrown by every mesh loader; what() names the source and the element, e.g.
/// "mesh/triangles: triangle 3 has vertex index 17, but there are only 9 vertices".
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A triangle mesh in its rest state, in the cloth frame.
struct ClothMesh {
  /// Rest (and initial) positions, m.
  std::vector<Vec3> positions;
  /// Vertex indices per triangle.
  std::vector<Triangle> triangles;
  /// Material (2D rest) coordinates of each triangle's three corners, m. Per corner rather than per vertex so
  /// that texture seams are allowed. Green strain is measured against these (Q = [u1-u0, u2-u0]).
  std::vector<std::array<Vec2, 3>> material_coords;
  /// True when material_coords came from the file's / parameter's texture coordinates.
  bool material_from_uvs = false;

  std::size_t vertexCount() const { return positions.size(); }
  std::size_t triangleCount() const { return triangles.size(); }
};

/// The rest positions and triangles of a mesh, which several parts of the solver read after construction (the
/// spring network, the bending rigidity, the fold stops, self-collision): the solver holds them once and
/// shares them, since at 250 x 250 each copy is 3 MB.
struct RestShape {
  std::vector<Vec3> positions;  ///< m
  std::vector<Triangle> triangles;
};
/// A shared copy of the mesh's rest positions and triangles.
std::shared_ptr<const RestShape> makeRestShape(const ClothMesh& mesh);

/// Plane a generated grid lies in.
enum class GridPlane {
  kXY,  ///< lying flat: first axis +x, second axis +y
  kXZ,  ///< hanging: first axis +x, second axis pointing down (-z)
};

/// A regular grid of nx * ny vertices; vertex (i, j) has index j * nx + i, i along the first axis.
struct GridSpec {
  double width = 1.0;          ///< extent along the first axis, m (> 0)
  double height = 1.0;         ///< extent along the second axis, m (> 0)
  int nx = 20;                 ///< vertices along the first axis (>= 2)
  int ny = 20;                 ///< vertices along the second axis (>= 2)
  Vec3 origin = Vec3::Zero();  ///< position of vertex 0, m
  GridPlane plane = GridPlane::kXY;
};

/// Builds a grid; each quad is split along alternating diagonals so the mesh has no preferred shear
/// direction. \throw MeshError if a size is not positive and finite or a resolution is below 2.
ClothMesh makeGridMesh(const GridSpec& spec);

/// Loads a Wavefront OBJ file with tinyobjloader; polygons are triangulated, all shapes are merged.
/// Texture coordinates (vt), when every face has them, become material coordinates scaled by one global
/// factor so that the material area equals the 3D rest area; otherwise the rest shape is parametrised by
/// projecting each triangle onto a tangent frame aligned with the mesh's dominant plane (zero rest strain).
/// Positions are scaled by `scale` and then shifted by `origin` (m).
/// \throw MeshError naming the file (and line, for syntax errors) on a missing file, a parse error, an index
/// out of range, a non-finite number, an empty mesh or a zero-area triangle.
ClothMesh loadObjMesh(const std::string& path, double scale = 1.0, const Vec3& origin = Vec3::Zero());

/// Builds a mesh from flat arrays: 3 numbers per vertex (m), 3 indices per triangle, optionally 2 texture
/// coordinates per vertex (any unit: rescaled as for OBJ). `source` names the parameter namespace in errors
/// (e.g. "mesh"), so messages read "mesh/vertices: ...".
/// \throw MeshError on wrong list lengths, indices out of range, non-finite numbers, an empty mesh or a
/// zero-area triangle.
ClothMesh makeInlineMesh(const std::vector<double>& vertices, const std::vector<int>& triangles,
                         const std::vector<double>& uvs = {}, const std::string& source = "mesh");

/// Checks the invariants every loader guarantees (see file comment) and throws MeshError naming `source`
/// otherwise. Loaders call it; exposed for meshes assembled by hand.
void validateMesh(const ClothMesh& mesh, const std::string& source);

/// Problems that do not stop a simulation but that a user should hear about: non-manifold edges (shared by
/// more than two triangles; simulated as they are) and isolated vertices (in no triangle; they get no mass
/// and are held fixed). One human-readable line each, at most a few examples per kind.
std::vector<std::string> meshWarnings(const ClothMesh& mesh);

}  // namespace sbd_cloth
