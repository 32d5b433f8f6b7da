#include "bullet_cloth.h"

#include <BulletSoftBody/btDefaultSoftBodySolver.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <chrono>
#include <ctime>
#include <memory>

namespace sbd_cloth_bench {

BulletClothRun runBulletHangingCloth(int n, int steps, double dt, int iterations, bool one_corner,
                                     int bending_distance) {
  btSoftBodyRigidBodyCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher(&configuration);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver rigid_solver;
  btDefaultSoftBodySolver soft_solver;
  btSoftRigidDynamicsWorld world(&dispatcher, &broadphase, &rigid_solver, &configuration, &soft_solver);
  const btVector3 gravity(0, 0, -9.81);
  world.setGravity(gravity);
  btSoftBodyWorldInfo& info = world.getWorldInfo();
  info.m_gravity = gravity;
  info.m_sparsesdf.Initialize();

  // Corners in the order CreatePatch expects (00, 10, 01, 11); fixeds 1 + 2 pin the two top corners.
  const int fixeds = one_corner ? 1 : 1 + 2;
  // As sbd_cloth_bench: vertical (xz) for two corners, flat (xy) for one.
  const btVector3 second_axis = one_corner ? btVector3(0, 1, 0) : btVector3(0, 0, -1);
  std::unique_ptr<btSoftBody> cloth(
      btSoftBodyHelpers::CreatePatch(info, btVector3(0, 0, 0), btVector3(1, 0, 0), second_axis,
                                     btVector3(1, 0, 0) + second_axis, n, n, fixeds, true));
  cloth->m_cfg.piterations = iterations;
  cloth->m_materials[0]->m_kLST = 1.0;  // as stiff as btSoftBody's springs go
  if (bending_distance >= 2) cloth->generateBendingConstraints(bending_distance, cloth->m_materials[0]);
  cloth->setTotalMass(0.1);  // 1 m^2 at 0.1 kg/m^2
  world.addSoftBody(cloth.get());

  BulletClothRun run;
  const btSoftBody::Node* first_node = &cloth->m_nodes[0];
  for (int i = 0; i < cloth->m_nodes.size(); ++i) {
    const btVector3& x = cloth->m_nodes[i].m_x;
    run.rest_vertices.insert(run.rest_vertices.end(), {x.x(), x.y(), x.z()});
  }
  for (int f = 0; f < cloth->m_faces.size(); ++f) {
    for (int k = 0; k < 3; ++k)
      run.triangles.push_back(static_cast<int>(cloth->m_faces[f].m_n[k] - first_node));
  }
  run.links = static_cast<std::size_t>(cloth->m_links.size());
  run.step_ms.reserve(steps);
  for (int s = 0; s < steps; ++s) {
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    world.stepSimulation(static_cast<btScalar>(dt), 1, static_cast<btScalar>(dt));
    run.step_cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    run.step_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  for (int i = 0; i < cloth->m_nodes.size(); ++i) {
    const btSoftBody::Node& node = cloth->m_nodes[i];
    run.positions.emplace_back(node.m_x.x(), node.m_x.y(), node.m_x.z());
    run.velocities.emplace_back(node.m_v.x(), node.m_v.y(), node.m_v.z());
    run.masses.push_back(node.m_im > 0 ? 1.0 / node.m_im : 0.0);
  }
  world.removeSoftBody(cloth.get());
  return run;
}

}  // namespace sbd_cloth_bench
