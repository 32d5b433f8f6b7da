// Mesh loaders: grid counts and indexing, OBJ files (with and without texture coordinates, broken ones),
// inline arrays; every rejected input is checked for its exact error text.
#include <gtest/gtest.h>
#include <sbd_cloth/core/mesh.h>

#include <cmath>
#include <string>

namespace sbd_cloth {
namespace {

const std::string kData = SBD_CLOTH_TEST_DATA;

/// Green strain of triangle t at its rest positions: F = P Q^-1, E = (F^T F - I) / 2 (must be zero).
double restStrain(const ClothMesh& mesh, std::size_t t) {
  const Triangle& tri = mesh.triangles[t];
  const auto& u = mesh.material_coords[t];
  Eigen::Matrix<double, 3, 2> p;
  p << mesh.positions[tri[1]] - mesh.positions[tri[0]], mesh.positions[tri[2]] - mesh.positions[tri[0]];
  Mat2 q;
  q << u[1] - u[0], u[2] - u[0];
  const Eigen::Matrix<double, 3, 2> f = p * q.inverse();
  return (0.5 * (f.transpose() * f - Mat2::Identity())).cwiseAbs().maxCoeff();
}

/// Expects `call` to throw MeshError with exactly `expected` as its message.
template <typename Call>
void expectMeshError(Call call, const std::string& expected) {
  try {
    call();
    ADD_FAILURE() << "no MeshError, expected: " << expected;
  } catch (const MeshError& e) {
    EXPECT_EQ(std::string(e.what()), expected);
  }
}

TEST(GridMesh, CountsAndIndexingLyingFlat) {
  GridSpec spec;
  spec.width = 2.0;
  spec.height = 1.0;
  spec.nx = 5;
  spec.ny = 3;
  spec.origin = Vec3(1.0, 2.0, 3.0);
  const ClothMesh mesh = makeGridMesh(spec);
  ASSERT_EQ(mesh.vertexCount(), 15u);
  ASSERT_EQ(mesh.triangleCount(), 2u * 4u * 2u);
  // vertex (i, j) = j * nx + i, spacing 0.5 m along x and 0.5 m along y.
  EXPECT_TRUE(mesh.positions[0].isApprox(Vec3(1.0, 2.0, 3.0)));
  EXPECT_TRUE(mesh.positions[2 * 5 + 3].isApprox(Vec3(2.5, 3.0, 3.0)));
  EXPECT_TRUE(mesh.positions[14].isApprox(Vec3(3.0, 3.0, 3.0)));
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) EXPECT_LT(restStrain(mesh, t), 1e-12) << t;
}

TEST(GridMesh, HangingPlanePointsDown) {
  GridSpec spec;
  spec.nx = 3;
  spec.ny = 4;
  spec.width = 1.0;
  spec.height = 1.5;
  spec.plane = GridPlane::kXZ;
  const ClothMesh mesh = makeGridMesh(spec);
  EXPECT_TRUE(mesh.positions[3 * 3 + 2].isApprox(Vec3(1.0, 0.0, -1.5)));
  EXPECT_TRUE(mesh.positions[1].isApprox(Vec3(0.5, 0.0, 0.0)));
}

TEST(GridMesh, RejectsBadSpecs) {
  GridSpec spec;
  spec.nx = 1;
  expectMeshError([&] { makeGridMesh(spec); },
                  "mesh/resolution: needs at least 2 vertices per side, got [1, 20]");
  spec = GridSpec();
  spec.width = -1.0;
  expectMeshError([&] { makeGridMesh(spec); },
                  "mesh/size: width must be a positive number of metres, got -1");
  spec = GridSpec();
  spec.height = std::nan("");
  expectMeshError([&] { makeGridMesh(spec); },
                  "mesh/size: height must be a positive number of metres, got nan");
}

TEST(ObjMesh, HexagonWithTextureCoordinates) {
  const ClothMesh mesh = loadObjMesh(kData + "/hexagon_uv.obj");
  ASSERT_EQ(mesh.vertexCount(), 7u);
  ASSERT_EQ(mesh.triangleCount(), 6u);
  EXPECT_TRUE(mesh.material_from_uvs);
  // uv = xy + 0.5 is isometric, so after rescaling to the 3D area the rest strain is zero.
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) EXPECT_LT(restStrain(mesh, t), 1e-6) << t;
  // Material coordinates keep the texture's axes: the edge 1 -> 2 runs along u.
  const auto& u = mesh.material_coords[0];
  EXPECT_NEAR((u[1] - u[0]).x(), 0.5, 1e-6);
  EXPECT_NEAR((u[1] - u[0]).y(), 0.0, 1e-9);
}

TEST(ObjMesh, QuadsWithoutTextureCoordinatesAreTriangulatedAndParametrised) {
  const ClothMesh mesh = loadObjMesh(kData + "/quads_no_uv.obj", 2.0, Vec3(0, 0, 1));
  ASSERT_EQ(mesh.vertexCount(), 8u);
  ASSERT_EQ(mesh.triangleCount(), 6u);
  EXPECT_FALSE(mesh.material_from_uvs);
  EXPECT_TRUE(mesh.positions[7].isApprox(Vec3(0.6, 0.173205, 1.1), 1e-5));
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) EXPECT_LT(restStrain(mesh, t), 1e-12) << t;
  // The first material axis follows the strip's long direction (x).
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Triangle& tri = mesh.triangles[t];
    const Vec3 e1 = mesh.positions[tri[1]] - mesh.positions[tri[0]];
    const Vec2 u1 = mesh.material_coords[t][1] - mesh.material_coords[t][0];
    EXPECT_NEAR(std::abs(u1.x()), std::abs(e1.x()), 1e-9) << t;
  }
}

TEST(ObjMesh, BrokenFilesNameFileLineAndElement) {
  expectMeshError([] { loadObjMesh(kData + "/does_not_exist.obj"); },
                  "mesh file '" + kData + "/does_not_exist.obj' cannot be opened: No such file or directory");
  expectMeshError([] { loadObjMesh(kData + "/bad_number.obj"); },
                  kData + "/bad_number.obj:3: vertex: 'abc' is not a number");
  expectMeshError([] { loadObjMesh(kData + "/index_out_of_range.obj"); },
                  kData +
                      "/index_out_of_range.obj:6: face corner '9': vertex index 9 is out of range "
                      "(4 vertices defined before this line)");
  expectMeshError([] { loadObjMesh(kData + "/nan_vertex.obj"); },
                  kData + "/nan_vertex.obj:2: vertex: non-finite number 'nan'");
  expectMeshError([] { loadObjMesh(kData + "/zero_area.obj"); },
                  kData + "/zero_area.obj:7: triangle 1 (vertices 0, 1, 3) has zero rest area");
  expectMeshError([] { loadObjMesh(kData + "/empty.obj"); }, kData + "/empty.obj: the mesh has no vertices");
  expectMeshError([] { loadObjMesh(kData + "/two_corner_face.obj"); },
                  kData + "/two_corner_face.obj:3: face needs at least 3 vertices, got 2");
  expectMeshError([] { loadObjMesh(kData + "/hexagon_uv.obj", 0.0); },
                  "mesh/scale: must be a positive number, got 0");
}

// Found by fuzz_obj_loader: binary bytes inside lines made the line scan and tinyobjloader disagree, and a
// texture-coordinate index nobody had checked was read past the end of an empty array.
TEST(ObjMesh, FuzzFoundTextureIndexBeyondTheTextureCoordinatesIsRefused) {
  expectMeshError([] { loadObjMesh(kData + "/fuzz_texcoord_index.obj"); },
                  kData + "/fuzz_texcoord_index.obj: a face refers to texture coordinate 3 of 0");
}

TEST(InlineMesh, BuildsTwoTriangleSquareWithUvs) {
  const ClothMesh mesh =
      makeInlineMesh({0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0}, {0, 1, 2, 0, 2, 3}, {0, 0, 1, 0, 1, 1, 0, 1});
  ASSERT_EQ(mesh.vertexCount(), 4u);
  ASSERT_EQ(mesh.triangleCount(), 2u);
  EXPECT_TRUE(mesh.material_from_uvs);
  // Texture coordinates in [0, 1] are scaled to the 2 m square.
  EXPECT_TRUE(mesh.material_coords[0][1].isApprox(Vec2(2.0, 0.0)));
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) EXPECT_LT(restStrain(mesh, t), 1e-12);
}

TEST(InlineMesh, RejectsBadArraysWithTheParameterName) {
  const std::vector<double> square = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  expectMeshError(
      [&] {
        makeInlineMesh({0, 0, 0, 1, 0}, {0, 1, 2});
      },
      "mesh/vertices: needs 3 numbers per vertex, got 5 numbers");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1});
      },
      "mesh/triangles: needs 3 indices per triangle, got 2 indices");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1, 2, 0, 2, 7});
      },
      "mesh/triangles: triangle 1 has vertex index 7, but there are only 4 vertices");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1, -1});
      },
      "mesh/triangles: triangle 0 has vertex index -1, but there are only 4 vertices");
  expectMeshError(
      [&] {
        makeInlineMesh({0, 0, 0, 1, 0, 0, 0, INFINITY, 0}, {0, 1, 2});
      },
      "mesh/vertices: vertex 2 has a non-finite coordinate (0, inf, 0)");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1, 1});
      },
      "mesh/triangles: triangle 0 (vertices 0, 1, 1) has zero rest area");
  expectMeshError([&] { makeInlineMesh({}, {}); },
                  "mesh/vertices: the list is empty, the mesh has no vertices");
  expectMeshError([&] { makeInlineMesh(square, {}); },
                  "mesh/triangles: the list is empty, the mesh has no triangles");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1, 2}, {0, 0, 1});
      },
      "mesh/uvs: needs 2 numbers per vertex (8 for 4 vertices), got 3");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1, 2}, {0, 0, 1, 0, 2, 0, 0, 1});
      },
      "mesh/uvs: the texture coordinates cover zero area, cannot use them as material coordinates");
  expectMeshError(
      [&] {
        makeInlineMesh(square, {0, 1, 2, 0, 2, 3}, {0, 0, 1, 0, 1, 1, 2, 2});
      },
      "mesh/uvs: triangle 1 has zero area in texture coordinates");
}

TEST(MeshWarnings, ReportsNonManifoldEdgesAndIsolatedVertices) {
  // Three triangles share the edge (0, 1); vertex 5 is in no triangle.
  const ClothMesh mesh =
      makeInlineMesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 5, 5, 5}, {0, 1, 2, 0, 1, 3, 0, 1, 4});
  const std::vector<std::string> warnings = meshWarnings(mesh);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0],
            "1 non-manifold edge(s), shared by more than two triangles: (0, 1); simulated as they are");
  EXPECT_EQ(warnings[1], "1 isolated vertex(es), in no triangle: 5; they get no mass and are held fixed");
  GridSpec spec;
  EXPECT_TRUE(meshWarnings(makeGridMesh(spec)).empty());
}

}  // namespace
}  // namespace sbd_cloth
