#include <sbd_cloth/core/obstacle_mesh.h>
#include <sbd_cloth/core/obstacles.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sbd_cloth {

Obstacle Obstacle::plane(const Vec3& point, const Vec3& normal, double friction) {
  Obstacle o;
  o.shape = Shape::kPlane;
  o.pose = Isometry3::Identity();
  o.pose.linear() = Quat::FromTwoVectors(Vec3::UnitZ(), normal.normalized()).toRotationMatrix();
  o.pose.translation() = point;
  o.friction = friction;
  return o;
}

Obstacle Obstacle::sphere(const Vec3& center, double radius, double friction) {
  Obstacle o;
  o.shape = Shape::kSphere;
  o.pose = Isometry3::Identity();
  o.pose.translation() = center;
  o.radius = radius;
  o.friction = friction;
  return o;
}

Obstacle Obstacle::box(const Isometry3& pose, const Vec3& half_extents, double friction) {
  Obstacle o;
  o.shape = Shape::kBox;
  o.pose = pose;
  o.half_extents = half_extents;
  o.friction = friction;
  return o;
}

Obstacle Obstacle::capsule(const Isometry3& pose, double half_length, double radius, double friction) {
  Obstacle o;
  o.shape = Shape::kCapsule;
  o.pose = pose;
  o.half_length = half_length;
  o.radius = radius;
  o.friction = friction;
  return o;
}

Obstacle Obstacle::cylinder(const Isometry3& pose, double half_length, double radius, double friction) {
  Obstacle o = capsule(pose, half_length, radius, friction);
  o.shape = Shape::kCylinder;
  return o;
}

Obstacle Obstacle::triangleMesh(const Isometry3& pose, std::shared_ptr<const TriangleMeshShape> mesh,
                                double friction) {
  Obstacle o;
  o.shape = Shape::kMesh;
  o.pose = pose;
  o.mesh = std::move(mesh);
  o.friction = friction;
  return o;
}

std::string Obstacle::validate() const {
  if (!isFiniteRigidTransform(pose)) return "pose is not a finite rigid transform";
  if (!(friction >= 0.0) || !std::isfinite(friction)) return "friction must be a finite number >= 0";
  if (!(padding >= 0.0) || !std::isfinite(padding)) return "padding must be a finite number >= 0 m";
  switch (shape) {
    case Shape::kMesh:
      return mesh ? "" : "a mesh obstacle needs its triangle mesh";
    case Shape::kCylinder:
      if (!(radius > 0.0 && std::isfinite(radius))) return "cylinder radius must be > 0";
      return half_length > 0.0 && std::isfinite(half_length) ? "" : "cylinder half length must be > 0";
    case Shape::kPlane:
      return "";
    case Shape::kSphere:
      return radius > 0.0 && std::isfinite(radius) ? "" : "sphere radius must be > 0";
    case Shape::kBox:
      return half_extents.allFinite() && (half_extents.array() > 0.0).all()
                 ? ""
                 : "box half extents must all be > 0";
    case Shape::kCapsule:
      if (!(radius > 0.0 && std::isfinite(radius))) return "capsule radius must be > 0";
      return half_length >= 0.0 && std::isfinite(half_length) ? "" : "capsule half length must be >= 0";
  }
  return "unknown shape";
}

namespace {

/// How deep below a mesh's surface contact still finds a vertex, m (beyond the thickness): a vertex would have
/// to cross 1 cm in one substep to tunnel through, 6 m/s at 600 substeps per second.
constexpr double kMeshSearchDepth = 0.01;

/// The signed distance of p to the shape (without its padding) and the outward normal there. A point inside
/// a box or a cylinder leaves through its nearest face, or, given `came_from` (where the point was relative
/// to the shape's current pose: its position at the previous substep moved with the shape), through the face
/// on the side it came from. The nearest face is the wrong one for a vertex the shape has driven into it: a
/// box resting on a table pushes a lying cloth, whose edge vertex is 5 mm above the box's bottom face and
/// deeper than that behind its front face after a substep of the cloth resisting; leaving through the bottom
/// face put it under the box, squeezed against the table, instead of ahead of it.
double shapeDistance(const Obstacle& obstacle, const Vec3& p, Vec3* normal, double search_radius,
                     const Vec3* came_from = nullptr) {
  const Vec3 center = obstacle.pose.translation();
  switch (obstacle.shape) {
    case Obstacle::Shape::kMesh: {
      const Vec3 local = obstacle.pose.inverse() * p;
      double distance = 0.0;
      Vec3 local_normal;
      if (!obstacle.mesh->closest(local, search_radius, &distance, &local_normal)) {
        *normal = Vec3::UnitZ();
        return std::nextafter(search_radius, 1e300);  // farther than the search radius: no contact
      }
      *normal = obstacle.pose.linear() * local_normal;
      return distance;
    }
    case Obstacle::Shape::kPlane: {
      *normal = obstacle.pose.linear().col(2);
      return normal->dot(p - center);
    }
    case Obstacle::Shape::kSphere:
    case Obstacle::Shape::kCapsule: {
      Vec3 closest = center;
      if (obstacle.shape == Obstacle::Shape::kCapsule) {
        const Vec3 axis = obstacle.pose.linear().col(2);
        closest += std::clamp(axis.dot(p - center), -obstacle.half_length, obstacle.half_length) * axis;
      }
      const Vec3 offset = p - closest;
      const double distance = offset.norm();
      // At the exact centre any direction is a valid normal; pick one deterministically.
      *normal = distance > 1e-12 ? Vec3(offset / distance) : Vec3(obstacle.pose.linear().col(0));
      return distance - obstacle.radius;
    }
    case Obstacle::Shape::kCylinder: {
      // Exact SDF of a capped cylinder (Quilez, "distance functions"): radial and axial excess combined.
      const Mat3& rotation = obstacle.pose.linear();
      const Vec3 local = rotation.transpose() * (p - center);
      const double radial = std::hypot(local.x(), local.y());
      const double dr = radial - obstacle.radius, dz = std::abs(local.z()) - obstacle.half_length;
      const Vec3 radial_dir = radial > 1e-12 ? Vec3(local.x() / radial, local.y() / radial, 0.0) : Vec3::UnitX();
      const Vec3 axial_dir(0.0, 0.0, local.z() >= 0.0 ? 1.0 : -1.0);
      if (dr > 0.0 && dz > 0.0) {
        const double distance = std::hypot(dr, dz);
        *normal = rotation * ((dr * radial_dir + dz * axial_dir) / distance);
        return distance;
      }
      if ((dr > 0.0 || dz > 0.0) || came_from == nullptr) {
        const bool through_side = dr > dz;  // outside: the positive one; inside: the nearer (larger) one
        *normal = rotation * (through_side ? radial_dir : axial_dir);
        return through_side ? dr : dz;
      }
      // Inside: through the side or the cap the point came from.
      const Vec3 came = rotation.transpose() * (*came_from - center);
      const bool came_through_side =
          std::hypot(came.x(), came.y()) - obstacle.radius > std::abs(came.z()) - obstacle.half_length;
      if (came_through_side) {
        *normal = rotation * radial_dir;
        return dr;
      }
      const double cap_side = came.z() >= 0.0 ? 1.0 : -1.0;
      *normal = rotation * Vec3(0.0, 0.0, cap_side);
      return cap_side * local.z() - obstacle.half_length;
    }
    case Obstacle::Shape::kBox: {
      const Mat3& rotation = obstacle.pose.linear();
      const Vec3 local = rotation.transpose() * (p - center);
      const Vec3 q = local.cwiseAbs() - obstacle.half_extents;
      const Vec3 outside = q.cwiseMax(0.0);
      if (outside.squaredNorm() > 0.0) {
        const Vec3 local_normal = outside.cwiseProduct(local.cwiseSign()).normalized();
        *normal = rotation * local_normal;
        return outside.norm();
      }
      // Inside: leave through the nearest face, or through the face on the side the point came from (the
      // face it is farthest outside of, or nearest to when it was inside already).
      int axis = 0;
      double side = 0.0;
      if (came_from == nullptr) {
        q.maxCoeff(&axis);
        side = local[axis] >= 0.0 ? 1.0 : -1.0;
      } else {
        const Vec3 came = rotation.transpose() * (*came_from - center);
        const Vec3 came_q = came.cwiseAbs() - obstacle.half_extents;
        const Vec3 back = came - local;  // the point's motion relative to the box, reversed
        if (came_q.maxCoeff() > 0.0 || back.squaredNorm() < 1e-24) {
          came_q.maxCoeff(&axis);  // it was outside: the face it is most outside of is the face it crossed
          side = came[axis] >= 0.0 ? 1.0 : -1.0;
        } else {
          // It was inside already (the contacts of the previous substep were averaged with a table's, or the
          // cloth pushed it back in): the face a ray from it backwards along its relative motion leaves by,
          // which stays the face it entered through while its depth behind that face grows past its distance
          // to another face.
          double first_exit = 1e300;
          for (int a = 0; a < 3; ++a) {
            if (back[a] == 0.0) continue;
            const double s = back[a] > 0.0 ? 1.0 : -1.0;
            const double t = (s * obstacle.half_extents[a] - came[a]) / back[a];
            if (t < first_exit) {
              first_exit = t;
              axis = a;
              side = s;
            }
          }
        }
      }
      Vec3 local_normal = Vec3::Zero();
      local_normal[axis] = side;
      *normal = rotation * local_normal;
      return side * local[axis] - obstacle.half_extents[axis];
    }
  }
  *normal = Vec3::UnitZ();
  return 1e300;
}

}  // namespace

double signedDistance(const Obstacle& obstacle, const Vec3& p, Vec3* normal, double search_radius) {
  return shapeDistance(obstacle, p, normal, search_radius + obstacle.padding) - obstacle.padding;
}

double contactDistance(const Obstacle& obstacle, const Vec3& p, const Vec3& came_from, Vec3* normal,
                       double search_radius) {
  return shapeDistance(obstacle, p, normal, search_radius + obstacle.padding, &came_from) - obstacle.padding;
}

namespace {

/// One obstacle a vertex is in contact with during a substep.
struct Touch {
  Vec3 normal;         // outward unit normal of the obstacle at the vertex
  double penetration;  // thickness - distance, > 0
  Vec3 surface_motion;  // the obstacle's surface motion at the vertex over the substep
  double friction;      // Coulomb coefficient
};

/// At most this many obstacles act on one vertex in a substep (more are ignored: a vertex squeezed between
/// more than eight surfaces at once is beyond what the contact model is for).
constexpr int kMaxTouches = 8;

/// Resolves a vertex's contacts at once: one Jacobi step on the contacts' normal constraints n_k . dx = p_k
/// (penetration p_k), each multiplier divided by its row's absolute sum in N N^T, sum_j |n_j . n_k| (a
/// diagonal at least the absolute row sum keeps the Jacobi step from overshooting: Gershgorin). So
/// - a vertex squeezed between two fingers closer than twice the thickness (opposite normals) settles in the
///   middle instead of being thrown from one to the other: each correction is halved, the constraint
///   averaging of Macklin et al. 2014, section 4.2;
/// - contacts at right angles (a table and the front face of a box pushing the cloth along it) each act in
///   full. Averaging them as well halved the box's push: the vertex fell behind the advancing face and, once
///   deeper than its 5 mm above the table, left the box through its bottom face, under the box;
/// - in between, the correction is between the two: two cooperating contacts (the top edges of two fingers
///   closed to less than the thickness, under the cloth above them) push together by their bisector, less
///   than their sum. Such a gap can hold a light frictionless cloth on the edges (0.12 kg/m^2 hanging 0.2 m
///   below them: held at a 4 mm gap, slid out at 5 mm; averaging every pair let it out at 4 mm, held it at 2
///   mm).
/// Friction (positional Coulomb, ibid. section 6.1) acts on the displacement relative
/// to the surfaces (their motions weighted by mu * penetration), tangential to every contact normal, with the
/// static cone of all contacts together (sum of mu_i * penetration_i: both fingers of a pinch hold). Writes
/// the normal and friction corrections each obstacle applied into `applied` (they sum to the total
/// correction).
void resolveTouches(const Touch* touches, int count, const Vec3& previous, Vec3* position, Vec3* applied) {
  Vec3 correction = Vec3::Zero();
  for (int k = 0; k < count; ++k) {
    double coupling = 0.0;  // sum over the vertex's contacts j of |n_j . n_k|, 1 for k itself
    for (int j = 0; j < count; ++j) coupling += std::abs(touches[j].normal.dot(touches[k].normal));
    applied[k] = touches[k].penetration * touches[k].normal / coupling;
    correction += applied[k];
  }
  *position += correction;
  double cone = 0.0;
  double weight = 0.0;
  Vec3 surface_motion = Vec3::Zero();
  for (int k = 0; k < count; ++k) {
    const double w = touches[k].friction * touches[k].penetration;
    cone += w;
    weight += w;
    surface_motion += w * touches[k].surface_motion;
  }
  if (weight <= 0.0) return;  // frictionless
  surface_motion /= weight;
  // Tangential: the relative displacement without its components along the contact normals (Gram-Schmidt).
  Vec3 tangential = *position - previous - surface_motion;
  Vec3 basis[3];
  int dimensions = 0;
  for (int k = 0; k < count && dimensions < 3; ++k) {
    Vec3 n = touches[k].normal;
    for (int b = 0; b < dimensions; ++b) n -= n.dot(basis[b]) * basis[b];
    const double length = n.norm();
    if (length < 1e-3) continue;  // (anti)parallel to an earlier normal: same tangent plane
    basis[dimensions++] = n / length;
  }
  for (int b = 0; b < dimensions; ++b) tangential -= tangential.dot(basis[b]) * basis[b];
  const double tangential_length = tangential.norm();
  const Vec3 friction = tangential_length <= cone ? tangential : Vec3(tangential * (cone / tangential_length));
  *position -= friction;
  for (int k = 0; k < count; ++k) {
    applied[k] -= friction * (touches[k].friction * touches[k].penetration / weight);
  }
}

}  // namespace

bool resolveContact(const Obstacle& obstacle, double thickness, const Vec3& previous, Vec3* position,
                    const Vec3& surface_motion) {
  Touch touch;
  const double distance = contactDistance(obstacle, *position, previous + surface_motion, &touch.normal,
                                          thickness + kMeshSearchDepth);
  touch.penetration = thickness - distance;
  if (touch.penetration <= 0.0) return false;
  touch.surface_motion = surface_motion;
  touch.friction = obstacle.friction;
  Vec3 applied;
  resolveTouches(&touch, 1, previous, position, &applied);
  return true;
}

Isometry3 interpolatePose(const Isometry3& from, const Isometry3& to, double fraction) {
  Isometry3 pose = Isometry3::Identity();
  pose.linear() = Quat(from.linear()).slerp(fraction, Quat(to.linear())).toRotationMatrix();
  pose.translation() = (1.0 - fraction) * from.translation() + fraction * to.translation();
  return pose;
}

// --- the contact stage -------------------------------------------------------------------------------------

namespace {

/// A sphere (centre in the obstacle's frame, radius) containing the shape grown by its padding; radius < 0
/// for a plane, which is unbounded.
void boundingSphere(const Obstacle& o, Vec3* center, double* radius) {
  *center = Vec3::Zero();
  switch (o.shape) {
    case Obstacle::Shape::kPlane: *radius = -1.0; return;
    case Obstacle::Shape::kSphere: *radius = o.radius; break;
    case Obstacle::Shape::kBox: *radius = o.half_extents.norm(); break;
    case Obstacle::Shape::kCapsule: *radius = o.half_length + o.radius; break;
    case Obstacle::Shape::kCylinder: *radius = std::hypot(o.half_length, o.radius); break;
    case Obstacle::Shape::kMesh:
      *center = 0.5 * (o.mesh->boundsMin() + o.mesh->boundsMax());
      *radius = 0.5 * (o.mesh->boundsMax() - o.mesh->boundsMin()).norm();
      break;
  }
  *radius += o.padding;
}

}  // namespace

void ObstacleContacts::set(const std::vector<Obstacle>& obstacles) {
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const std::string problem = obstacles[i].validate();
    if (!problem.empty()) throw std::invalid_argument("obstacle " + std::to_string(i) + ": " + problem);
  }
  obstacles_ = obstacles;
  motion_.assign(obstacles.size(), Motion());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    Motion& m = motion_[i];
    m.start = m.target = m.previous = obstacles[i].pose;
    boundingSphere(obstacles[i], &m.bound_center, &m.bound_radius);
  }
}

void ObstacleContacts::setTarget(std::size_t i, const Isometry3& pose) {
  if (i >= obstacles_.size()) {
    throw std::invalid_argument("obstacle " + std::to_string(i) + " does not exist (there are " +
                                std::to_string(obstacles_.size()) + ")");
  }
  if (!isFiniteRigidTransform(pose))
    throw std::invalid_argument("obstacle " + std::to_string(i) + ": the target is not a finite rigid transform");
  motion_[i].target = pose;
}

void ObstacleContacts::place(std::size_t i, const Isometry3& pose) {
  setTarget(i, pose);
  Motion& m = motion_[i];
  m.start = m.previous = obstacles_[i].pose = pose;
}

void ObstacleContacts::setEnabled(std::size_t i, bool enabled) {
  if (i >= obstacles_.size()) throw std::invalid_argument("obstacle " + std::to_string(i) + " does not exist");
  motion_[i].enabled = enabled;
}

Vec3 ObstacleContacts::force(std::size_t i) const {
  if (i >= obstacles_.size()) throw std::invalid_argument("obstacle " + std::to_string(i) + " does not exist");
  return motion_[i].force;
}

void ObstacleContacts::beginSubstep(double fraction) {
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    motion_[i].previous = obstacles_[i].pose;
    obstacles_[i].pose = interpolatePose(motion_[i].start, motion_[i].target, fraction);
  }
}

// The free vertices' bounding box: an obstacle farther than `thickness` from every point of it (its
// half-space, or its bounding sphere, which the per-vertex loop tests too) touches no vertex in this substep
// and is left out of the loop over the vertices (a cloth hanging above the floor spent 4 % of the node's tick
// computing the floor's distance to each vertex). The margin keeps the test on the safe side of the
// per-vertex distances' rounding, so that what the loop computes is the same with or without it; a non-finite
// position (its step is rolled back) culls nothing. False when no enabled obstacle is left.
bool ObstacleContacts::cullFarObstacles(double thickness, const std::vector<double>& inverse_masses,
                                        const std::vector<Vec3>& positions) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  Vec3 lo = Vec3::Constant(kInfinity), hi = Vec3::Constant(-kInfinity), sum = Vec3::Zero();
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (inverse_masses[v] == 0.0) continue;
    lo = lo.cwiseMin(positions[v]);
    hi = hi.cwiseMax(positions[v]);
    sum += positions[v];  // NaN and infinity reach the sum, where min and max would drop a NaN
  }
  const bool box_valid = sum.allFinite() && (lo.array() <= hi.array()).all();
  const Vec3 box_center = 0.5 * (lo + hi), box_half = 0.5 * (hi - lo);
  bool any = false;
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    Motion& m = motion_[i];
    m.reaches_cloth = true;
    if (!m.enabled) continue;
    const Obstacle& obstacle = obstacles_[i];
    if (box_valid) {
      const double margin =
          1e-9 * (1.0 + box_center.norm() + box_half.norm() + obstacle.pose.translation().norm());
      if (obstacle.shape == Obstacle::Shape::kPlane) {
        // The lowest point of the box along the normal, as contactDistance() measures it (padding included).
        const Vec3 normal = obstacle.pose.linear().col(2);
        const double lowest = normal.dot(box_center - obstacle.pose.translation()) -
                              normal.cwiseAbs().dot(box_half) - obstacle.padding;
        m.reaches_cloth = !(lowest > thickness + margin);
      } else if (m.bound_radius >= 0.0) {
        const Vec3 nearest = m.bound_world.cwiseMax(lo).cwiseMin(hi);
        m.reaches_cloth = !((m.bound_world - nearest).norm() > m.bound_radius + thickness + margin);
      }
    }
    any = any || m.reaches_cloth;
  }
  return any;
}

void ObstacleContacts::resolve(double thickness, const std::vector<double>& masses,
                               const std::vector<double>& inverse_masses, const std::vector<Vec3>& previous,
                               std::vector<Vec3>* positions) {
  // Per obstacle and substep: the surface's rigid motion (a point x on it was at back * x at the previous
  // substep) and its broad-phase sphere.
  backs_.resize(obstacles_.size());
  forwards_.resize(obstacles_.size());
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    Motion& m = motion_[i];
    backs_[i] = m.previous * obstacles_[i].pose.inverse();
    m.moving = !backs_[i].isApprox(Isometry3::Identity(), 1e-15);
    forwards_[i] = backs_[i].inverse();
    m.bound_world = obstacles_[i].pose * m.bound_center;
  }
  if (!cullFarObstacles(thickness, inverse_masses, *positions)) return;
  Touch touches[kMaxTouches];
  std::size_t touched[kMaxTouches];
  Vec3 applied[kMaxTouches];
  for (std::size_t v = 0; v < positions->size(); ++v) {
    if (inverse_masses[v] == 0.0) continue;
    Vec3& x = (*positions)[v];
    int count = 0;
    for (std::size_t i = 0; i < obstacles_.size() && count < kMaxTouches; ++i) {
      const Motion& m = motion_[i];
      if (!m.enabled || !m.reaches_cloth) continue;
      if (m.bound_radius >= 0.0) {
        const double reach = m.bound_radius + thickness;
        if ((x - m.bound_world).squaredNorm() > reach * reach) continue;
      }
      Touch& touch = touches[count];
      // Where the vertex was relative to the obstacle at its current pose: a vertex the obstacle drove into
      // it leaves through the face it came from (shapeDistance()).
      const Vec3 came_from = m.moving ? Vec3(forwards_[i] * previous[v]) : previous[v];
      const double distance =
          contactDistance(obstacles_[i], x, came_from, &touch.normal, thickness + kMeshSearchDepth);
      touch.penetration = thickness - distance;
      if (touch.penetration <= 0.0) continue;
      // The surface motion at the vertex (the contact point is within `thickness` of it: the difference is of
      // order thickness times the rotation per substep, negligible).
      touch.surface_motion = m.moving ? Vec3(x - backs_[i] * x) : Vec3::Zero();
      touch.friction = obstacles_[i].friction;
      touched[count++] = i;
    }
    if (count == 0) continue;
    resolveTouches(touches, count, previous[v], &x, applied);
    // The cloth pushes each obstacle opposite to the correction that obstacle made.
    for (int k = 0; k < count; ++k) motion_[touched[k]].impulse -= masses[v] * applied[k];
  }
}

void ObstacleContacts::endStep(int substeps, double h) {
  const double to_force = 1.0 / (substeps * h * h);
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    Motion& m = motion_[i];
    m.force = m.impulse * to_force;
    m.impulse.setZero();
    m.start = m.previous = obstacles_[i].pose = m.target;
  }
}

void ObstacleContacts::discardStep() {
  for (Motion& m : motion_) m.impulse.setZero();
}

}  // namespace sbd_cloth
