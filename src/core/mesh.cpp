#include <sbd_cloth/core/mesh.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "mesh_internal.h"

namespace sbd_cloth {
namespace {

/// A rest triangle counts as degenerate when its area is below this fraction of its longest edge squared:
/// such a sliver has an (almost) singular Q and its strain constraint divides by (almost) zero.
constexpr double kMinRelativeArea = 1e-9;

double triangleArea(const Vec3& a, const Vec3& b, const Vec3& c) { return 0.5 * (b - a).cross(c - a).norm(); }

double signedArea2d(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 e1 = b - a;
  const Vec2 e2 = c - a;
  return 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
}

bool isDegenerate(double area, double longest_edge_squared) {
  return !(area > kMinRelativeArea * longest_edge_squared) || longest_edge_squared == 0.0;
}

double longestEdgeSquared(const Vec3& a, const Vec3& b, const Vec3& c) {
  return std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
}

double longestEdgeSquared(const Vec2& a, const Vec2& b, const Vec2& c) {
  return std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
}

}  // namespace

namespace detail {

void assignMaterialFromUvs(ClothMesh& mesh, const std::vector<std::array<Vec2, 3>>& corner_uvs,
                           const std::string& source) {
  double area_3d = 0.0;
  double area_uv = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    area_3d += triangleArea(mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]]);
    area_uv += std::abs(signedArea2d(corner_uvs[t][0], corner_uvs[t][1], corner_uvs[t][2]));
  }
  if (!(area_uv > 0.0) || !std::isfinite(area_uv)) {
    throw MeshError(source +
                    ": the texture coordinates cover zero area, cannot use them as material coordinates");
  }
  const double scale = std::sqrt(area_3d / area_uv);
  mesh.material_coords.resize(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) mesh.material_coords[t][k] = scale * corner_uvs[t][k];
  }
  mesh.material_from_uvs = true;
}

void assignPlanarMaterial(ClothMesh& mesh) {
  // Principal axes of the rest positions: the first two span the plane the cloth mostly lies in.
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : mesh.positions) mean += p;
  mean /= static_cast<double>(std::max<std::size_t>(1, mesh.positions.size()));
  Mat3 covariance = Mat3::Zero();
  for (const Vec3& p : mesh.positions) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eigen(covariance);
  const Vec3 primary = eigen.eigenvectors().col(2);  // largest eigenvalue last
  const Vec3 secondary = eigen.eigenvectors().col(1);

  mesh.material_coords.resize(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    const Vec3& x0 = mesh.positions[tri[0]];
    const Vec3 e1 = mesh.positions[tri[1]] - x0;
    const Vec3 e2 = mesh.positions[tri[2]] - x0;
    const Vec3 normal = e1.cross(e2).normalized();
    // First material axis: the dominant direction projected into the triangle's plane; fall back to the
    // second principal axis, then to the first edge, when the triangle stands (almost) perpendicular to it.
    Vec3 axis = primary - primary.dot(normal) * normal;
    if (axis.squaredNorm() < 1e-2) axis = secondary - secondary.dot(normal) * normal;
    if (axis.squaredNorm() < 1e-2) axis = e1;
    axis.normalize();
    const Vec3 second_axis = normal.cross(axis);
    mesh.material_coords[t] = {Vec2::Zero(), Vec2(e1.dot(axis), e1.dot(second_axis)),
                               Vec2(e2.dot(axis), e2.dot(second_axis))};
  }
  mesh.material_from_uvs = false;
}

void validateMeshWith(const ClothMesh& mesh, const std::string& source,
                      const std::function<std::string(std::size_t)>& triangle_prefix) {
  if (mesh.positions.empty()) throw MeshError(source + ": the mesh has no vertices");
  if (mesh.triangles.empty()) throw MeshError(source + ": the mesh has no triangles");
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!mesh.positions[v].allFinite()) {
      throw MeshError(source + ": vertex " + std::to_string(v) + " has a non-finite coordinate " +
                      formatVec(mesh.positions[v]));
    }
  }
  const auto vertex_count = static_cast<VertexIndex>(mesh.positions.size());
  // The messages are put together only for the triangle that fails (at 250 x 250 building them for every
  // triangle was 6 % of the start-up's instructions).
  const auto where = [&triangle_prefix](std::size_t t) { return triangle_prefix(t) + "triangle " + std::to_string(t); };
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    for (VertexIndex index : tri) {
      if (index < 0 || index >= vertex_count) {
        throw MeshError(where(t) + " has vertex index " + std::to_string(index) + ", but there are only " +
                        std::to_string(vertex_count) + " vertices");
      }
    }
    const Vec3& a = mesh.positions[tri[0]];
    const Vec3& b = mesh.positions[tri[1]];
    const Vec3& c = mesh.positions[tri[2]];
    if (isDegenerate(triangleArea(a, b, c), longestEdgeSquared(a, b, c))) {
      throw MeshError(where(t) + " (vertices " + std::to_string(tri[0]) + ", " + std::to_string(tri[1]) + ", " +
                      std::to_string(tri[2]) + ") has zero rest area");
    }
  }
  if (mesh.material_coords.size() != mesh.triangles.size()) {
    throw MeshError(source + ": " + std::to_string(mesh.material_coords.size()) +
                    " material coordinate triples for " + std::to_string(mesh.triangles.size()) +
                    " triangles");
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& u = mesh.material_coords[t];
    const bool finite = u[0].allFinite() && u[1].allFinite() && u[2].allFinite();
    if (!finite ||
        isDegenerate(std::abs(signedArea2d(u[0], u[1], u[2])), longestEdgeSquared(u[0], u[1], u[2]))) {
      throw MeshError(where(t) + (mesh.material_from_uvs ? " has zero area in texture coordinates"
                                              : " has zero area in material coordinates"));
    }
  }
}

}  // namespace detail

void validateMesh(const ClothMesh& mesh, const std::string& source) {
  detail::validateMeshWith(mesh, source, [&source](std::size_t) { return source + ": "; });
}

std::shared_ptr<const RestShape> makeRestShape(const ClothMesh& mesh) {
  return std::make_shared<const RestShape>(RestShape{mesh.positions, mesh.triangles});
}

ClothMesh makeGridMesh(const GridSpec& spec) {
  auto check_size = [](double value, const char* name) {
    if (!(std::isfinite(value) && value > 0.0)) {
      std::ostringstream out;
      out << "mesh/size: " << name << " must be a positive number of metres, got " << value;
      throw MeshError(out.str());
    }
  };
  check_size(spec.width, "width");
  check_size(spec.height, "height");
  if (spec.nx < 2 || spec.ny < 2) {
    throw MeshError("mesh/resolution: needs at least 2 vertices per side, got [" + std::to_string(spec.nx) +
                    ", " + std::to_string(spec.ny) + "]");
  }
  if (!spec.origin.allFinite())
    throw MeshError("mesh/origin: non-finite coordinate " + formatVec(spec.origin));

  ClothMesh mesh;
  const double dx = spec.width / (spec.nx - 1);
  const double dy = spec.height / (spec.ny - 1);
  const Vec3 second_axis = spec.plane == GridPlane::kXY ? Vec3(0, 1, 0) : Vec3(0, 0, -1);
  mesh.positions.reserve(static_cast<std::size_t>(spec.nx) * spec.ny);
  for (int j = 0; j < spec.ny; ++j) {
    for (int i = 0; i < spec.nx; ++i) {
      mesh.positions.push_back(spec.origin + Vec3(i * dx, 0, 0) + (j * dy) * second_axis);
    }
  }
  const std::size_t triangle_count = 2 * static_cast<std::size_t>(spec.nx - 1) * (spec.ny - 1);
  mesh.triangles.reserve(triangle_count);
  mesh.material_coords.reserve(triangle_count);
  auto index = [&spec](int i, int j) { return static_cast<VertexIndex>(j * spec.nx + i); };
  auto material = [dx, dy](int i, int j) { return Vec2(i * dx, j * dy); };
  auto add = [&](std::array<int, 2> p, std::array<int, 2> q, std::array<int, 2> r) {
    mesh.triangles.push_back({index(p[0], p[1]), index(q[0], q[1]), index(r[0], r[1])});
    mesh.material_coords.push_back({material(p[0], p[1]), material(q[0], q[1]), material(r[0], r[1])});
  };
  for (int j = 0; j + 1 < spec.ny; ++j) {
    for (int i = 0; i + 1 < spec.nx; ++i) {
      // Alternate the diagonal like a checkerboard so the mesh has no preferred shear direction.
      if ((i + j) % 2 == 0) {
        add({i, j}, {i + 1, j}, {i + 1, j + 1});
        add({i, j}, {i + 1, j + 1}, {i, j + 1});
      } else {
        add({i, j}, {i + 1, j}, {i, j + 1});
        add({i + 1, j}, {i + 1, j + 1}, {i, j + 1});
      }
    }
  }
  validateMesh(mesh, "mesh");
  return mesh;
}

ClothMesh makeInlineMesh(const std::vector<double>& vertices, const std::vector<int>& triangles,
                         const std::vector<double>& uvs, const std::string& source) {
  const std::string vertices_key = source + "/vertices";
  const std::string triangles_key = source + "/triangles";
  const std::string uvs_key = source + "/uvs";
  if (vertices.empty()) throw MeshError(vertices_key + ": the list is empty, the mesh has no vertices");
  if (triangles.empty()) throw MeshError(triangles_key + ": the list is empty, the mesh has no triangles");
  if (vertices.size() % 3 != 0) {
    throw MeshError(vertices_key + ": needs 3 numbers per vertex, got " + std::to_string(vertices.size()) +
                    " numbers");
  }
  if (triangles.size() % 3 != 0) {
    throw MeshError(triangles_key + ": needs 3 indices per triangle, got " +
                    std::to_string(triangles.size()) + " indices");
  }
  const std::size_t vertex_count = vertices.size() / 3;
  if (!uvs.empty() && uvs.size() != 2 * vertex_count) {
    throw MeshError(uvs_key + ": needs 2 numbers per vertex (" + std::to_string(2 * vertex_count) + " for " +
                    std::to_string(vertex_count) + " vertices), got " + std::to_string(uvs.size()));
  }
  for (std::size_t i = 0; i < uvs.size(); ++i) {
    if (!std::isfinite(uvs[i])) {
      throw MeshError(uvs_key + ": vertex " + std::to_string(i / 2) + " has a non-finite texture coordinate");
    }
  }

  ClothMesh mesh;
  mesh.positions.resize(vertex_count);
  for (std::size_t v = 0; v < vertex_count; ++v) {
    mesh.positions[v] = Vec3(vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]);
    if (!mesh.positions[v].allFinite()) {
      throw MeshError(vertices_key + ": vertex " + std::to_string(v) + " has a non-finite coordinate " +
                      formatVec(mesh.positions[v]));
    }
  }
  mesh.triangles.resize(triangles.size() / 3);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    mesh.triangles[t] = {triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]};
    for (int index : mesh.triangles[t]) {
      if (index < 0 || static_cast<std::size_t>(index) >= vertex_count) {
        throw MeshError(triangles_key + ": triangle " + std::to_string(t) + " has vertex index " +
                        std::to_string(index) + ", but there are only " + std::to_string(vertex_count) +
                        " vertices");
      }
    }
  }
  // Zero-area checks come before the material coordinates: a collapsed triangle has no tangent frame.
  auto prefix = [&triangles_key](std::size_t) { return triangles_key + ": "; };
  mesh.material_coords.assign(mesh.triangles.size(), {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)});
  detail::validateMeshWith(mesh, triangles_key, prefix);
  if (uvs.empty()) {
    detail::assignPlanarMaterial(mesh);
  } else {
    std::vector<std::array<Vec2, 3>> corner_uvs(mesh.triangles.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        const auto v = static_cast<std::size_t>(mesh.triangles[t][k]);
        corner_uvs[t][k] = Vec2(uvs[2 * v], uvs[2 * v + 1]);
      }
    }
    detail::assignMaterialFromUvs(mesh, corner_uvs, uvs_key);
  }
  const std::string& material_key = mesh.material_from_uvs ? uvs_key : triangles_key;
  detail::validateMeshWith(mesh, material_key, [&material_key](std::size_t) { return material_key + ": "; });
  return mesh;
}

}  // namespace sbd_cloth
