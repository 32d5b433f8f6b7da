// OBJ loading: Debian's tinyobjloader parses and triangulates; a light line scan before it adds what the
// parser does not report (it reads "v 1 abc 0" as a zero and names no line for an out-of-range index): the
// file line of every syntax error, non-finite number and out-of-range index.
#include <sbd_cloth/core/mesh.h>
#include <tiny_obj_loader.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "mesh_internal.h"

namespace sbd_cloth {
namespace {

struct ObjScan {
  /// File line of every face, in file order, and how many triangles its polygon becomes.
  std::vector<int> face_lines;
  std::vector<int> face_triangle_counts;
};

class ObjScanner {
 public:
  explicit ObjScanner(const std::string& path) : path_(path) {}

  ObjScan scan(std::istream& in) {
    ObjScan result;
    std::string line;
    while (std::getline(in, line)) {
      ++line_number_;
      std::istringstream tokens(line);
      std::string keyword;
      if (!(tokens >> keyword) || keyword[0] == '#') continue;
      if (keyword == "v") {
        readNumbers(tokens, 3, "vertex");
        ++vertex_count_;
      } else if (keyword == "vt") {
        readNumbers(tokens, 1, "texture coordinate");
        ++texcoord_count_;
      } else if (keyword == "vn") {
        readNumbers(tokens, 3, "normal");
        ++normal_count_;
      } else if (keyword == "f") {
        const int corners = readFace(tokens);
        result.face_lines.push_back(line_number_);
        result.face_triangle_counts.push_back(corners - 2);
      }
    }
    return result;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw MeshError(path_ + ":" + std::to_string(line_number_) + ": " + what);
  }

  void readNumbers(std::istringstream& tokens, int required, const char* what) {
    std::string token;
    int count = 0;
    while (tokens >> token) {
      char* end = nullptr;
      const double value = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0') fail(std::string(what) + ": '" + token + "' is not a number");
      if (!std::isfinite(value)) fail(std::string(what) + ": non-finite number '" + token + "'");
      ++count;
    }
    if (count < required) {
      fail(std::string(what) + " needs " + std::to_string(required) + " numbers, got " +
           std::to_string(count));
    }
  }

  /// One index of a face corner; OBJ indices are 1-based, negative ones count back from the last definition.
  void checkIndex(const std::string& text, int defined, const char* what, const char* what_plural,
                  const std::string& corner) {
    char* end = nullptr;
    errno = 0;
    const long index = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE) {
      fail("face corner '" + corner + "': " + what + " index '" + text + "' is not an integer");
    }
    if (index == 0 || index > defined || index < -static_cast<long>(defined)) {
      fail("face corner '" + corner + "': " + what + " index " + text + " is out of range (" +
           std::to_string(defined) + " " + what_plural + " defined before this line)");
    }
  }

  int readFace(std::istringstream& tokens) {
    std::string corner;
    int corners = 0;
    while (tokens >> corner) {
      // v, v/t, v//n or v/t/n
      const std::size_t first_slash = corner.find('/');
      checkIndex(corner.substr(0, first_slash), vertex_count_, "vertex", "vertices", corner);
      if (first_slash != std::string::npos) {
        const std::size_t second_slash = corner.find('/', first_slash + 1);
        const std::string texcoord = corner.substr(first_slash + 1, second_slash - first_slash - 1);
        if (!texcoord.empty())
          checkIndex(texcoord, texcoord_count_, "texture coordinate", "texture coordinates", corner);
        if (second_slash != std::string::npos) {
          checkIndex(corner.substr(second_slash + 1), normal_count_, "normal", "normals", corner);
        }
      }
      ++corners;
    }
    if (corners < 3) fail("face needs at least 3 vertices, got " + std::to_string(corners));
    return corners;
  }

  const std::string& path_;
  int line_number_ = 0;
  int vertex_count_ = 0;
  int texcoord_count_ = 0;
  int normal_count_ = 0;
};

std::string directoryOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string("./") : path.substr(0, slash + 1);
}

}  // namespace

ClothMesh loadObjMesh(const std::string& path, double scale, const Vec3& origin) {
  if (!(std::isfinite(scale) && scale > 0.0)) {
    std::ostringstream message;
    message << "mesh/scale: must be a positive number, got " << scale;
    throw MeshError(message.str());
  }
  if (!origin.allFinite()) throw MeshError("mesh/origin: non-finite coordinate");
  std::ifstream file(path);
  if (!file) throw MeshError("mesh file '" + path + "' cannot be opened: " + std::strerror(errno));
  const ObjScan scan = ObjScanner(path).scan(file);

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warning;
  std::string error;
  const std::string base_dir = directoryOf(path);
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warning, &error, path.c_str(), base_dir.c_str(),
                        /*triangulate=*/true)) {
    throw MeshError(path + ": " + (error.empty() ? std::string("the OBJ parser failed") : error));
  }

  ClothMesh mesh;
  const std::size_t vertex_count = attrib.vertices.size() / 3;
  mesh.positions.resize(vertex_count);
  for (std::size_t v = 0; v < vertex_count; ++v) {
    mesh.positions[v] =
        origin + scale * Vec3(attrib.vertices[3 * v], attrib.vertices[3 * v + 1], attrib.vertices[3 * v + 2]);
  }
  std::vector<std::array<Vec2, 3>> corner_uvs;
  bool every_corner_has_uv = true;
  // The scan above and tinyobjloader split lines differently on odd bytes (a fuzzer found a file where they
  // disagreed), so tinyobjloader's indices are checked again before they are used.
  const std::size_t texcoord_count = attrib.texcoords.size() / 2;
  auto checkIndex = [&path](int index, std::size_t count, const char* what) {
    if (index < 0 || static_cast<std::size_t>(index) >= count) {
      throw MeshError(path + ": a face refers to " + what + " " + std::to_string(index + 1) + " of " +
                      std::to_string(count));
    }
  };
  for (const tinyobj::shape_t& shape : shapes) {
    const std::vector<tinyobj::index_t>& indices = shape.mesh.indices;
    for (std::size_t corner = 0; corner + 2 < indices.size(); corner += 3) {
      Triangle tri;
      std::array<Vec2, 3> uv;
      for (int k = 0; k < 3; ++k) {
        const tinyobj::index_t& index = indices[corner + k];
        checkIndex(index.vertex_index, vertex_count, "vertex");
        tri[k] = index.vertex_index;
        if (index.texcoord_index < 0) {
          every_corner_has_uv = false;
        } else {
          checkIndex(index.texcoord_index, texcoord_count, "texture coordinate");
          const auto t = static_cast<std::size_t>(index.texcoord_index);
          uv[k] = Vec2(attrib.texcoords[2 * t], attrib.texcoords[2 * t + 1]);
        }
      }
      mesh.triangles.push_back(tri);
      corner_uvs.push_back(uv);
    }
  }

  // Name the face's file line in triangle errors when the polygons triangulated as counted by the scan.
  std::vector<int> triangle_lines;
  for (std::size_t f = 0; f < scan.face_lines.size(); ++f) {
    triangle_lines.insert(triangle_lines.end(), scan.face_triangle_counts[f], scan.face_lines[f]);
  }
  if (triangle_lines.size() != mesh.triangles.size()) triangle_lines.clear();
  auto prefix = [&path, &triangle_lines](std::size_t t) {
    return triangle_lines.empty() ? path + ": " : path + ":" + std::to_string(triangle_lines[t]) + ": ";
  };

  // Geometry first: a zero-area triangle has no tangent frame and its texture area is meaningless.
  mesh.material_coords.assign(mesh.triangles.size(), {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)});
  detail::validateMeshWith(mesh, path, prefix);
  if (every_corner_has_uv && !mesh.triangles.empty()) {
    detail::assignMaterialFromUvs(mesh, corner_uvs, path);
  } else {
    detail::assignPlanarMaterial(mesh);
  }
  detail::validateMeshWith(mesh, path, prefix);
  return mesh;
}

}  // namespace sbd_cloth
