#include "sim/sim.h"

#include <BulletCollision/Gimpact/btGImpactCollisionAlgorithm.h>
#include <BulletCollision/Gimpact/btGImpactShape.h>
#include <BulletDynamics/ConstraintSolver/btGeneric6DofSpring2Constraint.h>
#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>
#include <LinearMath/btQuickprof.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <unordered_map>

#include "core/error.h"
#include "core/mesh_topology.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/transform.h"

namespace gf {
namespace {

// ---------------------------------------------------------------------------------------------
// Geometry helpers

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

btTransform ToBt(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.rotation();
  btMatrix3x3 basis(btScalar(R(0, 0)), btScalar(R(0, 1)), btScalar(R(0, 2)), btScalar(R(1, 0)),
                    btScalar(R(1, 1)), btScalar(R(1, 2)), btScalar(R(2, 0)), btScalar(R(2, 1)),
                    btScalar(R(2, 2)));
  return btTransform(basis, ToBt(Eigen::Vector3d(T.translation())));
}

Eigen::Isometry3d ToEigen(const btTransform& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = b[r][c];
  out.translation() = ToEigen(T.getOrigin());
  return out;
}

Eigen::Isometry3d Translate(const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = t;
  return T;
}

/// Convex hull of a point set as a closed triangle mesh (outward), via Bullet's hull computer.
TriMesh ConvexHullMesh(const Eigen::MatrixX3d& points) {
  TriMesh hull;
  if (points.rows() < 4) return hull;
  std::vector<double> coords(points.rows() * 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = points(i, k);
  btConvexHullComputer computer;
  computer.compute(coords.data(), int(3 * sizeof(double)), int(points.rows()), 0, 0);
  hull.V.resize(computer.vertices.size(), 3);
  for (int i = 0; i < computer.vertices.size(); ++i) hull.V.row(i) = ToEigen(computer.vertices[i]).transpose();
  std::vector<Eigen::Vector3i> tris;
  for (int f = 0; f < computer.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const int v0 = first->getSourceVertex();
    const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace();
    while (e->getTargetVertex() != v0) {
      tris.emplace_back(v0, e->getSourceVertex(), e->getTargetVertex());
      e = e->getNextEdgeOfFace();
    }
  }
  hull.F.resize(tris.size(), 3);
  for (size_t i = 0; i < tris.size(); ++i) hull.F.row(i) = tris[i].transpose();
  if (hull.SignedVolume() < 0) hull.F.col(1).swap(hull.F.col(2));
  return hull;
}

/// Keeps at most `max_points` of `points` by farthest-point sampling (deterministic: starts at the
/// point farthest from the centroid), so a hull keeps its extreme corners.
Eigen::MatrixX3d FarthestPoints(const Eigen::MatrixX3d& points, int max_points) {
  const Eigen::Index n = points.rows();
  if (n <= max_points) return points;
  const Eigen::RowVector3d centroid = points.colwise().mean();
  Eigen::VectorXd dist = (points.rowwise() - centroid).rowwise().squaredNorm();
  std::vector<Eigen::Index> chosen;
  Eigen::Index next;
  dist.maxCoeff(&next);
  dist.setConstant(std::numeric_limits<double>::infinity());
  for (int k = 0; k < max_points; ++k) {
    chosen.push_back(next);
    dist = dist.cwiseMin((points.rowwise() - points.row(next)).rowwise().squaredNorm());
    dist.maxCoeff(&next);
  }
  Eigen::MatrixX3d out(chosen.size(), 3);
  for (size_t i = 0; i < chosen.size(); ++i) out.row(i) = points.row(chosen[i]);
  return out;
}

/// Vertex-clustering decimation on a grid of `cell` metres; drops faces that collapse.
TriMesh ClusterDecimate(const TriMesh& mesh, double cell) {
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff();
  std::map<std::array<int64_t, 3>, int> cell_index;
  std::vector<Eigen::RowVector3d> sum;
  std::vector<int> count;
  std::vector<int> remap(mesh.num_vertices());
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    const Eigen::RowVector3d q = (mesh.V.row(i) - lo) / cell;
    const std::array<int64_t, 3> key{int64_t(std::floor(q.x())), int64_t(std::floor(q.y())),
                                     int64_t(std::floor(q.z()))};
    auto [it, inserted] = cell_index.emplace(key, int(sum.size()));
    if (inserted) {
      sum.push_back(Eigen::RowVector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += mesh.V.row(i);
    ++count[it->second];
    remap[i] = it->second;
  }
  TriMesh out;
  out.V.resize(sum.size(), 3);
  for (size_t c = 0; c < sum.size(); ++c) out.V.row(c) = sum[c] / count[c];
  std::vector<Eigen::Vector3i> faces;
  std::map<std::array<int, 3>, bool> seen;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3i t(remap[mesh.F(f, 0)], remap[mesh.F(f, 1)], remap[mesh.F(f, 2)]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    if (!seen.emplace(key, true).second) continue;
    faces.push_back(t);
  }
  out.F.resize(faces.size(), 3);
  for (size_t i = 0; i < faces.size(); ++i) out.F.row(i) = faces[i].transpose();
  return out;
}

/// Approximate convex decomposition with Bullet's HACD on a decimated copy of the mesh.
std::vector<Eigen::MatrixX3d> HacdParts(const TriMesh& mesh, const SimObjectOptions& o) {
  const Eigen::AlignedBox3d box = mesh.Bounds();
  const double extent = box.sizes().maxCoeff();
  // The coarsest grid that keeps thin walls apart is about the concavity tolerance; grow the cell
  // from fine to that bound until the face budget is met.
  TriMesh work = mesh;
  const double max_cell = 2.0 * o.hacd_concavity_m;
  for (double cell = extent / 400.0; work.num_faces() > o.decimate_faces && cell <= max_cell * 1.001;
       cell *= 1.25)
    work = ClusterDecimate(mesh, std::min(cell, max_cell));
  std::vector<HACD::Vec3<HACD::Real>> points(work.num_vertices());
  for (Eigen::Index i = 0; i < work.num_vertices(); ++i)
    points[i] = HACD::Vec3<HACD::Real>(work.V(i, 0), work.V(i, 1), work.V(i, 2));
  std::vector<HACD::Vec3<long>> triangles(work.num_faces());
  for (Eigen::Index f = 0; f < work.num_faces(); ++f)
    triangles[f] = HACD::Vec3<long>(work.F(f, 0), work.F(f, 1), work.F(f, 2));
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(1);
  hacd.SetNVerticesPerCH(size_t(o.hull_max_vertices));
  // HACD normalises the mesh so that its largest extent is its scale factor (1000).
  hacd.SetConcavity(o.hacd_concavity_m / extent * hacd.GetScaleFactor());
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(false);
  hacd.Compute();
  std::vector<std::pair<double, Eigen::MatrixX3d>> parts;
  for (size_t c = 0; c < hacd.GetNClusters(); ++c) {
    const size_t np = hacd.GetNPointsCH(c), nt = hacd.GetNTrianglesCH(c);
    std::vector<HACD::Vec3<HACD::Real>> ch_points(np);
    std::vector<HACD::Vec3<long>> ch_tris(nt);
    hacd.GetCH(c, ch_points.data(), ch_tris.data());
    Eigen::MatrixX3d P(np, 3);
    for (size_t i = 0; i < np; ++i) P.row(i) << ch_points[i].X(), ch_points[i].Y(), ch_points[i].Z();
    if (np < 4) continue;
    const TriMesh hull = ConvexHullMesh(P);
    parts.emplace_back(std::abs(hull.SignedVolume()), hull.V);
  }
  // Keep the largest parts when HACD returns more than allowed.
  std::stable_sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (int(parts.size()) > o.hacd_max_parts) parts.resize(o.hacd_max_parts);
  std::vector<Eigen::MatrixX3d> out;
  for (auto& p : parts) out.push_back(FarthestPoints(p.second, o.hull_max_vertices));
  return out;
}

/// The solid as axis-aligned boxes: voxelised by ray parity along z (so cavities, walls and
/// handles survive as they are, unlike a hull), then greedily merged into as few boxes as possible.
/// Each part is the 8 corners of one box.
std::vector<Eigen::MatrixX3d> VoxelParts(const TriMesh& mesh, const SimObjectOptions& o) {
  const Eigen::AlignedBox3d box = mesh.Bounds();
  const Eigen::Vector3d size = box.sizes();
  const double h = o.voxel_m > 0 ? o.voxel_m : std::min(0.003, size.maxCoeff() / 40);
  Eigen::Vector3i n;
  for (int k = 0; k < 3; ++k) n[k] = std::max(1, int(std::ceil(size[k] / h - 1e-9)));
  if (double(n.x()) * n.y() * n.z() > 64e6) throw ValueError("voxel grid too fine for this mesh");
  const Eigen::Vector3d origin = box.min() - 0.5 * (n.cast<double>() * h - size);
  // Column centres are nudged off the grid so that rays do not run exactly along mesh edges.
  const double nudge_x = 1.37e-4 * h, nudge_y = 2.91e-4 * h;
  std::vector<std::vector<double>> crossings(size_t(n.x()) * n.y());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertex(mesh.F(f, 0)), b = mesh.vertex(mesh.F(f, 1)), c = mesh.vertex(mesh.F(f, 2));
    const double x0 = std::min({a.x(), b.x(), c.x()}), x1 = std::max({a.x(), b.x(), c.x()});
    const double y0 = std::min({a.y(), b.y(), c.y()}), y1 = std::max({a.y(), b.y(), c.y()});
    const int i0 = std::max(0, int(std::floor((x0 - origin.x()) / h - 0.5)));
    const int i1 = std::min(n.x() - 1, int(std::ceil((x1 - origin.x()) / h - 0.5)));
    const int j0 = std::max(0, int(std::floor((y0 - origin.y()) / h - 0.5)));
    const int j1 = std::min(n.y() - 1, int(std::ceil((y1 - origin.y()) / h - 0.5)));
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(det) < 1e-18) continue;  // vertical in z: rays graze it
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double px = origin.x() + (i + 0.5) * h + nudge_x, py = origin.y() + (j + 0.5) * h + nudge_y;
        const double u = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / det;
        const double v = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / det;
        const double w = 1 - u - v;
        if (u < 0 || v < 0 || w < 0) continue;
        crossings[size_t(j) * n.x() + i].push_back(u * a.z() + v * b.z() + w * c.z());
      }
  }
  const auto index = [&](int i, int j, int k) { return (size_t(k) * n.y() + j) * n.x() + i; };
  std::vector<uint8_t> occ(size_t(n.x()) * n.y() * n.z(), 0);
  for (int j = 0; j < n.y(); ++j)
    for (int i = 0; i < n.x(); ++i) {
      auto& zs = crossings[size_t(j) * n.x() + i];
      std::sort(zs.begin(), zs.end());
      for (size_t q = 0; q + 1 < zs.size(); q += 2) {
        bool any = false;
        for (int k = 0; k < n.z(); ++k) {
          const double z = origin.z() + (k + 0.5) * h;
          if (z >= zs[q] && z <= zs[q + 1]) occ[index(i, j, k)] = 1, any = true;
        }
        // A slab thinner than a voxel that misses every centre still gets its nearest voxel, so
        // thin bottoms and lids do not vanish.
        if (!any) {
          const int k = std::clamp(int(std::floor((0.5 * (zs[q] + zs[q + 1]) - origin.z()) / h)), 0, n.z() - 1);
          occ[index(i, j, k)] = 1;
        }
      }
    }
  // Greedy merge into boxes: grow along axis a, then b, then c over unclaimed filled voxels. Try all
  // six axis orders and keep the fewest boxes (thin vertical walls merge best along z first).
  std::vector<std::array<int, 6>> best;
  const int orders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& ord : orders) {
    std::vector<uint8_t> claimed(occ.size(), 0);
    auto filled = [&](const std::array<int, 3>& q) {
      const size_t id = index(q[0], q[1], q[2]);
      return occ[id] && !claimed[id];
    };
    std::vector<std::array<int, 6>> boxes;
    std::array<int, 3> q;
    for (q[2] = 0; q[2] < n.z(); ++q[2])
      for (q[1] = 0; q[1] < n.y(); ++q[1])
        for (q[0] = 0; q[0] < n.x(); ++q[0]) {
          if (!filled(q)) continue;
          std::array<int, 3> lo = q, hi = q;
          for (int step = 0; step < 3; ++step) {
            const int a = ord[step], b = (a + 1) % 3, c = (a + 2) % 3;
            while (hi[a] + 1 < n[a]) {
              // Grow while the next slab (over the current extents of the other axes) is free.
              std::array<int, 3> r;
              bool ok = true;
              r[a] = hi[a] + 1;
              for (r[b] = lo[b]; ok && r[b] <= hi[b]; ++r[b])
                for (r[c] = lo[c]; ok && r[c] <= hi[c]; ++r[c]) ok = filled(r);
              if (!ok) break;
              ++hi[a];
            }
          }
          std::array<int, 3> r;
          for (r[2] = lo[2]; r[2] <= hi[2]; ++r[2])
            for (r[1] = lo[1]; r[1] <= hi[1]; ++r[1])
              for (r[0] = lo[0]; r[0] <= hi[0]; ++r[0]) claimed[index(r[0], r[1], r[2])] = 1;
          boxes.push_back({lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]});
        }
    if (best.empty() || boxes.size() < best.size()) best = std::move(boxes);
  }
  std::vector<Eigen::MatrixX3d> parts;
  for (const auto& b : best) {
    const Eigen::Vector3d lo = origin + h * Eigen::Vector3d(b[0], b[1], b[2]);
    const Eigen::Vector3d hi = origin + h * Eigen::Vector3d(b[3] + 1, b[4] + 1, b[5] + 1);
    Eigen::MatrixX3d P(8, 3);
    for (int c = 0; c < 8; ++c)
      P.row(c) << (c & 1 ? hi.x() : lo.x()), (c & 2 ? hi.y() : lo.y()), (c & 4 ? hi.z() : lo.z());
    parts.push_back(P);
  }
  return parts;
}

void NoProfileEnter(const char*) {}
void NoProfileLeave() {}

/// Bullet's built-in profiler is process-global; trials run in parallel, so turn it off once.
void DisableBulletProfiler() {
  static std::once_flag once;
  std::call_once(once, [] {
    btSetCustomEnterProfileZoneFunc(&NoProfileEnter);
    btSetCustomLeaveProfileZoneFunc(&NoProfileLeave);
  });
}

// ---------------------------------------------------------------------------------------------
// One trial's world


struct TrialWorld {
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMotionState>> motions;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<std::unique_ptr<btTypedConstraint>> constraints;
  std::unique_ptr<btTriangleIndexVertexArray> gimpact_mesh;
  std::vector<int> gimpact_indices;
  std::vector<btScalar> gimpact_vertices;

  ~TrialWorld() {
    if (!world) return;
    for (auto& c : constraints) world->removeConstraint(c.get());
    for (auto& b : bodies) world->removeRigidBody(b.get());
  }

  btRigidBody* AddBody(btCollisionShape* shape, double mass, const btVector3& inertia, const btTransform& T,
                       double friction, int flags = 0) {
    motions.push_back(std::make_unique<btDefaultMotionState>(T));
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), motions.back().get(), shape, inertia);
    info.m_friction = btScalar(friction);
    info.m_restitution = 0;
    bodies.push_back(std::make_unique<btRigidBody>(info));
    btRigidBody* body = bodies.back().get();
    body->setCollisionFlags(body->getCollisionFlags() | flags);
    body->setActivationState(DISABLE_DEACTIVATION);
    world->addRigidBody(body);
    return body;
  }
};

btCollisionShape* MakeObjectShape(TrialWorld* w, const SimObject& object, const Eigen::Isometry3d& T_body_obj,
                                  double margin) {
  auto hull_shape = [&](const Eigen::MatrixX3d& P) {
    auto hull = std::make_unique<btConvexHullShape>();
    for (Eigen::Index i = 0; i < P.rows(); ++i)
      hull->addPoint(ToBt(Eigen::Vector3d(T_body_obj * Eigen::Vector3d(P.row(i).transpose()))), false);
    hull->recalcLocalAabb();
    hull->setMargin(btScalar(margin));
    return hull;
  };
  if (object.collision == "gimpact") {
    const TriMesh& m = object.mesh;
    w->gimpact_vertices.resize(m.num_vertices() * 3);
    for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
      const Eigen::Vector3d p = T_body_obj * m.vertex(i);
      for (int k = 0; k < 3; ++k) w->gimpact_vertices[3 * i + k] = btScalar(p[k]);
    }
    w->gimpact_indices.assign(m.F.data(), m.F.data() + m.F.size());
    // F is column-major in Eigen: rebuild row-major triangles.
    for (Eigen::Index f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) w->gimpact_indices[3 * f + k] = m.F(f, k);
    w->gimpact_mesh = std::make_unique<btTriangleIndexVertexArray>(
        int(m.num_faces()), w->gimpact_indices.data(), 3 * sizeof(int), int(m.num_vertices()),
        w->gimpact_vertices.data(), 3 * sizeof(btScalar));
    auto shape = std::make_unique<btGImpactMeshShape>(w->gimpact_mesh.get());
    shape->setMargin(btScalar(margin));
    shape->updateBound();
    w->shapes.push_back(std::move(shape));
    return w->shapes.back().get();
  }
  if (object.collision == "voxel") {
    auto compound = std::make_unique<btCompoundShape>(true, int(object.convex_parts.size()));
    for (const auto& part : object.convex_parts) {
      const Eigen::Vector3d lo = part.colwise().minCoeff().transpose(), hi = part.colwise().maxCoeff().transpose();
      auto b = std::make_unique<btBoxShape>(ToBt(Eigen::Vector3d(0.5 * (hi - lo))));
      b->setMargin(btScalar(std::min(margin, 0.25 * (hi - lo).minCoeff())));
      compound->addChildShape(ToBt(T_body_obj * Translate(0.5 * (lo + hi))), b.get());
      w->shapes.push_back(std::move(b));
    }
    w->shapes.push_back(std::move(compound));
    return w->shapes.back().get();
  }
  if (object.convex_parts.size() == 1) {
    w->shapes.push_back(hull_shape(object.convex_parts[0]));
    return w->shapes.back().get();
  }
  auto compound = std::make_unique<btCompoundShape>(true, int(object.convex_parts.size()));
  for (const auto& part : object.convex_parts) {
    w->shapes.push_back(hull_shape(part));
    compound->addChildShape(btTransform::getIdentity(), w->shapes.back().get());
  }
  w->shapes.push_back(std::move(compound));
  return w->shapes.back().get();
}

/// Smallest signed distance of the contact points between two bodies (+inf when none), and whether
/// any exists within `within` metres.
double MinContactDistance(btDispatcher* dispatcher, const btCollisionObject* a, const btCollisionObject* b) {
  double best = std::numeric_limits<double>::infinity();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(m);
    const bool match = (man->getBody0() == a && man->getBody1() == b) || (man->getBody0() == b && man->getBody1() == a);
    if (!match) continue;
    for (int p = 0; p < man->getNumContacts(); ++p) best = std::min(best, double(man->getContactPoint(p).getDistance()));
  }
  return best;
}

struct Trial {
  const SimObject& object;
  const GripperModel& gripper;
  const SimOptions& o;
  TrialWorld w;
  btRigidBody* table = nullptr;
  btRigidBody* body = nullptr;  // the object
  btRigidBody* palm = nullptr;
  btRigidBody* finger[2] = {nullptr, nullptr};  // side -1, +1
  btSliderConstraint* slider[2] = {nullptr, nullptr};
  Eigen::Isometry3d T_body_obj = Eigen::Isometry3d::Identity();  // object frame in the body's frame
  double force_n = 0;
  double travel_max = 0;  // each pad's travel from fully open to fully closed

  Trial(const SimObject& obj, const GripperModel& g, const SimOptions& opts) : object(obj), gripper(g), o(opts) {
    force_n = o.GripForce(g);
    travel_max = 0.5 * (g.stroke_max_m - g.stroke_min_m);
  }

  Eigen::Isometry3d T_world_obj() const { return ToEigen(body->getWorldTransform()) * T_body_obj; }

  void Build(const Eigen::Isometry3d& T_world_obj0, const Eigen::Isometry3d& T_world_tool0) {
    w.config = std::make_unique<btDefaultCollisionConfiguration>();
    w.dispatcher = std::make_unique<btCollisionDispatcher>(w.config.get());
    if (object.collision == "gimpact") btGImpactCollisionAlgorithm::registerAlgorithm(w.dispatcher.get());
    w.broadphase = std::make_unique<btDbvtBroadphase>();
    w.solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    w.world = std::make_unique<btDiscreteDynamicsWorld>(w.dispatcher.get(), w.broadphase.get(), w.solver.get(),
                                                        w.config.get());
    w.world->setGravity(btVector3(0, 0, btScalar(-9.81)));
    btContactSolverInfo& info = w.world->getSolverInfo();
    info.m_numIterations = o.solver_iterations;
    info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_ENABLE_FRICTION_DIRECTION_CACHING;

    // Table: a plane through the object's lowest point.
    // A thick box rather than a plane: a plane's infinite bounds would pair it with every child of a
    // compound object in every step.
    w.shapes.push_back(std::make_unique<btBoxShape>(btVector3(1, 1, 0.05)));
    table = w.AddBody(w.shapes.back().get(), 0, btVector3(0, 0, 0), btTransform(btMatrix3x3::getIdentity(), btVector3(0, 0, -0.05)),
                      o.table_friction);

    // Object: body frame at the centre of mass along the principal axes of inertia.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(object.mass.inertia);
    Eigen::Matrix3d R = eig.eigenvectors();
    if (R.determinant() < 0) R.col(2) = -R.col(2);
    Eigen::Isometry3d T_obj_body = Eigen::Isometry3d::Identity();
    T_obj_body.linear() = R;
    T_obj_body.translation() = object.mass.center_of_mass;
    T_body_obj = T_obj_body.inverse();
    btCollisionShape* shape = MakeObjectShape(&w, object, T_body_obj, o.margin_m);
    const Eigen::Vector3d I = eig.eigenvalues().cwiseMax(1e-9);
    body = w.AddBody(shape, object.mass.mass_kg, ToBt(I), ToBt(T_world_obj0 * T_obj_body), o.object_friction);

    // Gripper: a kinematic palm (the arm's flange is position controlled) and two finger bodies
    // (finger link + pad) on prismatic joints.
    const auto boxes = GripperBoxes(gripper, gripper.stroke_max_m);
    const double margin = gripper.collision_margin_m;
    auto box_shape = [&](const GripperBox& b) {
      auto s = std::make_unique<btBoxShape>(ToBt(b.half_extents_m));
      s->setMargin(btScalar(std::min(margin, 0.5 * b.half_extents_m.minCoeff())));
      w.shapes.push_back(std::move(s));
      return w.shapes.back().get();
    };
    auto palm_shape = std::make_unique<btCompoundShape>(true, 1);
    auto finger_shape = std::array<std::unique_ptr<btCompoundShape>, 2>{std::make_unique<btCompoundShape>(true, 2),
                                                                         std::make_unique<btCompoundShape>(true, 2)};
    Eigen::Isometry3d T_tool_pad[2];
    for (const auto& b : boxes)
      if (b.part == GripperBox::Part::kPad) T_tool_pad[b.side > 0] = b.T_grasp_box;
    for (const auto& b : boxes) {
      if (b.part == GripperBox::Part::kPalm) {
        palm_shape->addChildShape(ToBt(b.T_grasp_box), box_shape(b));
      } else {
        const int k = b.side > 0;
        finger_shape[k]->addChildShape(ToBt(T_tool_pad[k].inverse() * b.T_grasp_box), box_shape(b));
      }
    }
    palm = w.AddBody(palm_shape.get(), 0, btVector3(0, 0, 0), ToBt(T_world_tool0), gripper.friction,
                     btCollisionObject::CF_KINEMATIC_OBJECT);
    w.shapes.push_back(std::move(palm_shape));
    const double finger_mass = 0.1;
    for (int k = 0; k < 2; ++k) {
      btVector3 inertia;
      finger_shape[k]->calculateLocalInertia(btScalar(finger_mass), inertia);
      finger[k] = w.AddBody(finger_shape[k].get(), finger_mass, inertia, ToBt(T_world_tool0 * T_tool_pad[k]),
                            gripper.friction, 0);
      finger[k]->setFlags(finger[k]->getFlags() | BT_DISABLE_WORLD_GRAVITY);
      finger[k]->setGravity(btVector3(0, 0, 0));
      w.shapes.push_back(std::move(finger_shape[k]));
      // Slider axis (frame x) points in the pad's closing direction: +y for side -1, -y for side +1.
      const double yaw = k == 0 ? M_PI / 2 : -M_PI / 2;
      Eigen::Isometry3d R_axis = Eigen::Isometry3d::Identity();
      R_axis.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      auto s = std::make_unique<btSliderConstraint>(*palm, *finger[k], ToBt(T_tool_pad[k] * R_axis), ToBt(R_axis),
                                                    true);
      s->setLowerLinLimit(0);
      s->setUpperLinLimit(btScalar(travel_max));
      s->setLowerAngLimit(0);
      s->setUpperAngLimit(0);
      s->setPoweredLinMotor(true);
      s->setMaxLinMotorForce(btScalar(force_n));
      s->setTargetLinMotorVelocity(btScalar(-0.2));
      slider[k] = s.get();
      w.world->addConstraint(s.get(), true);
      w.constraints.push_back(std::move(s));
    }
  }

  void SetPalm(const Eigen::Isometry3d& T_world_tool) {
    palm->getMotionState()->setWorldTransform(ToBt(T_world_tool));
  }

  double Travel(int k) {
    slider[k]->calculateTransforms(palm->getCenterOfMassTransform(), finger[k]->getCenterOfMassTransform());
    return slider[k]->getLinearPos();
  }
  double Opening() { return gripper.stroke_max_m - Travel(0) - Travel(1); }

  /// Drives both pads closed at `speed`, coupled so that they stay symmetric about the palm like the
  /// real linkage (a pad that touches first pushes the object until the other touches).
  void DriveFingers(double speed) {
    const double q0 = Travel(0), q1 = Travel(1);
    const double k_couple = 20.0;
    const double v0 = std::clamp(speed - k_couple * (q0 - q1), -2 * std::abs(speed), 2 * std::abs(speed));
    const double v1 = std::clamp(speed - k_couple * (q1 - q0), -2 * std::abs(speed), 2 * std::abs(speed));
    slider[0]->setTargetLinMotorVelocity(btScalar(v0));
    slider[1]->setTargetLinMotorVelocity(btScalar(v1));
  }

  /// Soft-finger torsional friction, which Bullet's point contacts lack (measured: a box held off
  /// its centre pivots between the pads at a third of the torque a pad patch holds; Bullet's own
  /// spinning friction locks at any setting; a torque applied between steps only slows the pivot).
  /// Once the pads hold the object, each pad gets a joint to the object that leaves every motion
  /// free but the twist about the closing axis, which a motor with zero target velocity resists up
  /// to mu * grip force * pad_torsion_m: Coulomb friction inside the solver.
  void AddPadTorsion() {
    if (o.pad_torsion_m <= 0) return;
    const double torque = gripper.friction * o.object_friction * force_n * o.pad_torsion_m;
    for (int k = 0; k < 2; ++k) {
      Eigen::Isometry3d R_axis = Eigen::Isometry3d::Identity();  // frame x = the closing axis (tool y)
      R_axis.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const btTransform frame_finger = ToBt(R_axis);
      const btTransform frame_body = body->getWorldTransform().inverse() * finger[k]->getWorldTransform() * frame_finger;
      auto c = std::make_unique<btGeneric6DofSpring2Constraint>(*finger[k], *body, frame_finger, frame_body);
      c->setLinearLowerLimit(btVector3(1, 1, 1));  // lower > upper: free
      c->setLinearUpperLimit(btVector3(-1, -1, -1));
      c->setAngularLowerLimit(btVector3(1, 1, 1));
      c->setAngularUpperLimit(btVector3(-1, -1, -1));
      c->enableMotor(3, true);
      c->setTargetVelocity(3, 0);
      c->setMaxMotorForce(3, btScalar(torque));
      w.world->addConstraint(c.get(), false);  // the pads must keep colliding with the object
      w.constraints.push_back(std::move(c));
    }
  }

  void Step() { w.world->stepSimulation(btScalar(o.time_step_s), 0); }

  bool Touches(const btRigidBody* a, const btRigidBody* b, double within = 0.002) {
    return MinContactDistance(w.dispatcher.get(), a, b) < within;
  }
  bool Held() { return Touches(finger[0], body) && Touches(finger[1], body); }

  double GripperPenetration() {
    double d = std::numeric_limits<double>::infinity();
    for (const btRigidBody* g : {palm, finger[0], finger[1]}) {
      d = std::min(d, MinContactDistance(w.dispatcher.get(), g, body));
      d = std::min(d, MinContactDistance(w.dispatcher.get(), g, table));
    }
    return -d;
  }
};

Eigen::Isometry3d PoseNoise(const SimOptions& o, uint64_t seed, uint64_t trial_id) {
  Rng rng(seed, {trial_id, 0x5151});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d t(rng.Normal(0, o.pose_noise_m), rng.Normal(0, o.pose_noise_m), rng.Normal(0, o.pose_noise_m));
  const Eigen::Vector3d axis = rng.UnitVector();
  const double angle = rng.Normal(0, o.pose_noise_deg * M_PI / 180.0);
  T.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace

// -----------------------------------------------------------------------------------------------

SimObject MakeSimObject(const TriMesh& mesh, const SimObjectOptions& o) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  if (mesh.num_faces() == 0 || mesh.num_vertices() < 4) throw ValueError("mesh has no triangles");
  SimObject obj;
  obj.mesh = mesh;
  const TriMesh hull = ConvexHullMesh(mesh.V);
  const double hull_volume = hull.num_faces() ? hull.SignedVolume() : 0.0;
  const double extent = mesh.Bounds().sizes().maxCoeff();
  if (!(hull_volume > 1e-9 * extent * extent * extent) || !(hull_volume > 1e-12))
    throw ValueError("mesh encloses no volume (flat or degenerate)");
  const bool closed = CountEdges(mesh).closed();
  double volume = closed ? mesh.SignedVolume() : 0.0;
  if (closed && volume < 0) {  // inside out
    obj.mesh.F.col(1).swap(obj.mesh.F.col(2));
    volume = -volume;
  }
  obj.watertight_mass = closed && volume > 1e-3 * hull_volume;
  const TriMesh& mass_mesh = obj.watertight_mass ? obj.mesh : hull;
  obj.mass = ComputeMassProperties(mass_mesh, 1.0);
  const double mass = o.mass_kg > 0 ? o.mass_kg : o.density_kg_m3 * obj.mass.volume_m3;
  obj.mass.inertia *= mass / obj.mass.mass_kg;
  obj.mass.mass_kg = mass;
  obj.convexity = obj.watertight_mass ? std::min(1.0, volume / hull_volume) : 0.0;

  obj.collision = o.collision;
  if (obj.collision == "auto" && !obj.watertight_mass) {
    // An open mesh has no volume of its own: estimate its convexity from its voxel solid (ray
    // parity, right where the holes are small); a mesh too open for that is taken by its hull.
    auto parts = VoxelParts(obj.mesh, o);
    double voxel_volume = 0;
    for (const auto& P : parts) voxel_volume += (P.colwise().maxCoeff() - P.colwise().minCoeff()).prod();
    obj.convexity = std::min(1.0, voxel_volume / hull_volume);
    if (obj.convexity < o.convexity_threshold && obj.convexity > 0.2) {
      obj.collision = "voxel";
      obj.convex_parts = std::move(parts);
    } else {
      obj.collision = "convex";
    }
  }
  if (obj.collision == "auto") obj.collision = obj.convexity >= o.convexity_threshold ? "convex" : "voxel";
  if (obj.collision == "voxel" && obj.convex_parts.empty()) obj.convex_parts = VoxelParts(obj.mesh, o);
  if (obj.collision == "voxel" && obj.convex_parts.empty())
    throw ValueError("the mesh's voxel solid is empty (open mesh?): use collision convex or gimpact");
  if (obj.collision == "convex") obj.convex_parts.push_back(FarthestPoints(hull.V, o.hull_max_vertices));
  if (obj.collision == "hacd") {
    obj.convex_parts = HacdParts(obj.mesh, o);
    if (obj.convex_parts.empty()) throw WorkError("HACD found no convex parts");
  }
  return obj;
}

TrialResult SimulateGrasp(const SimObject& object, const Eigen::Isometry3d& T_obj_grasp, const GripperModel& gripper,
                          const SimOptions& o, uint64_t seed, uint64_t trial_id) {
  DisableBulletProfiler();
  TrialResult result;
  Trial t(object, gripper, o);
  // World: the object frame with the table plane (z = 0) under the object's lowest point, raised by
  // the collision margin so that the resting object does not start in penetration.
  const double z_low = object.mesh.V.col(2).minCoeff();
  const Eigen::Isometry3d T_world_obj0 = Translate({0, 0, -z_low + o.margin_m});
  const Eigen::Isometry3d T_world_grasp = T_world_obj0 * T_obj_grasp * PoseNoise(o, seed, trial_id);
  const Eigen::Isometry3d T_world_pre = T_world_grasp * Translate({0, 0, -o.approach_m});
  t.Build(T_world_obj0, T_world_pre);
  const double dt = o.time_step_s;

  // Settle the object on the table while the gripper waits at the pre-grasp.
  for (int i = 0; i < int(0.5 / dt); ++i) {
    t.DriveFingers(-0.2);
    t.Step();
    if (i >= 5 && t.body->getLinearVelocity().length() < 0.005 && t.body->getAngularVelocity().length() < 0.05) break;
  }
  const Eigen::Vector3d p_obj_start = ToEigen(t.body->getCenterOfMassPosition());

  // Approach along the tool's +z.
  const int n_approach = std::max(1, int(std::ceil(o.approach_m / o.approach_speed_m_s / dt)));
  for (int i = 1; i <= n_approach; ++i) {
    const double s = double(i) / n_approach;
    t.SetPalm(T_world_grasp * Translate({0, 0, -o.approach_m * (1 - s)}));
    t.DriveFingers(-0.2);
    t.Step();
    const double moved = (ToEigen(t.body->getCenterOfMassPosition()) - p_obj_start).norm();
    if (t.GripperPenetration() > o.approach_penetration_m || moved > 2.5 * o.approach_penetration_m) {
      result.reason = "collision_on_approach";
      return result;
    }
  }

  // Close with the set force until the pads stop.
  const int n_close = std::max(1, int(std::ceil(o.close_time_s / dt)));
  int still = 0;
  double last_opening = t.Opening();
  for (int i = 0; i < n_close; ++i) {
    t.DriveFingers(0.15);
    t.Step();
    const double opening = t.Opening();
    still = std::abs(opening - last_opening) < 2e-5 ? still + 1 : 0;
    last_opening = opening;
    if (still >= 8 && i > 10) break;
  }
  result.width_m = t.Opening();
  if (result.width_m < gripper.stroke_min_m + 0.001 || !t.Held()) {
    result.reason = "nothing_between_pads";
    return result;
  }
  t.AddPadTorsion();

  // Lift straight up, shake, hold; track the object in the tool frame.
  const Eigen::Isometry3d T_world_tool_grasp = ToEigen(t.palm->getWorldTransform());
  const Eigen::Vector3d p_tool_obj0 = T_world_tool_grasp.inverse() * ToEigen(t.body->getCenterOfMassPosition());
  auto p_tool_obj = [&]() {
    return Eigen::Vector3d(ToEigen(t.palm->getWorldTransform()).inverse() * ToEigen(t.body->getCenterOfMassPosition()));
  };
  const int n_lift = std::max(1, int(std::ceil(o.lift_m / o.lift_speed_m_s / dt)));
  int lost_steps = 0;
  const int lost_limit = int(0.1 / dt) + 1;
  auto lost = [&]() {
    lost_steps = t.Touches(t.finger[0], t.body, 0.005) || t.Touches(t.finger[1], t.body, 0.005) ? 0 : lost_steps + 1;
    return lost_steps >= lost_limit;
  };
  bool dropped = false;
  for (int i = 1; i <= n_lift && !dropped; ++i) {
    // Smooth start and stop (cosine profile) so the grip is not jerked.
    const double s = 0.5 - 0.5 * std::cos(M_PI * double(i) / n_lift);
    t.SetPalm(Translate({0, 0, o.lift_m * s}) * T_world_tool_grasp);
    t.DriveFingers(0.15);
    t.Step();
    dropped = lost();
  }
  const Eigen::Isometry3d T_world_tool_up = Translate({0, 0, o.lift_m}) * T_world_tool_grasp;
  bool dropped_shaking = false;
  if (o.shake && !dropped) {
    Rng rng(seed, {trial_id, 0x5ace});
    const double phi = rng.Uniform(0, 2 * M_PI);
    const Eigen::Vector3d axis_tool(std::cos(phi), std::sin(phi), 0);  // perpendicular to the approach
    const int n_shake = int(std::ceil(o.shake_time_s / dt));
    for (int i = 1; i <= n_shake && !dropped_shaking; ++i) {
      const double time = i * dt;
      // Amplitude ramps in and out over a quarter period so that velocities stay continuous.
      const double ramp = std::min({1.0, time * o.shake_frequency_hz * 4, (o.shake_time_s - time) * o.shake_frequency_hz * 4});
      const double wave = ramp * std::sin(2 * M_PI * o.shake_frequency_hz * time);
      Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
      R.linear() = Eigen::AngleAxisd(wave * o.shake_angle_deg * M_PI / 180, axis_tool).toRotationMatrix();
      t.SetPalm(Translate({0, 0, o.shake_amplitude_m * wave}) * T_world_tool_up * R);
      t.DriveFingers(0.15);
      t.Step();
      dropped_shaking = lost();
    }
    if (!dropped_shaking) {
      t.SetPalm(T_world_tool_up);
    }
  }
  const int n_hold = int(std::ceil(o.hold_time_s / dt));
  for (int i = 0; i < n_hold && !dropped && !dropped_shaking; ++i) {
    t.SetPalm(T_world_tool_up);
    t.DriveFingers(0.15);
    t.Step();
    dropped = lost();
  }
  result.lifted_m = t.body->getCenterOfMassPosition().z() - p_obj_start.z();
  result.slip_m = (p_tool_obj() - p_tool_obj0).norm();
  const bool lifted = result.lifted_m >= o.min_lift_fraction * o.lift_m;
  if (dropped_shaking) {
    result.reason = "dropped_while_shaking";
  } else if (dropped || !lifted || result.slip_m > o.max_slip_m || !t.Held()) {
    result.reason = "slipped";
  } else {
    result.success = true;
  }
  return result;
}

std::vector<TrialResult> SimulateGrasps(const SimObject& object, const std::vector<GraspRecord>& grasps,
                                        const GripperModel& gripper, const SimOptions& options, uint64_t seed,
                                        int threads, const ProgressFn& progress) {
  if (auto why = options.Check(); !why.empty()) throw UsageError(why);
  if (auto why = gripper.Check(); !why.empty()) throw UsageError("gripper " + gripper.name + ": " + why);
  const double force = options.GripForce(gripper);
  if (force < gripper.force_min_n || force > gripper.force_max_n)
    throw UsageError("force_n " + std::to_string(force) + " is outside the gripper's force range");
  std::vector<TrialResult> results(grasps.size());
  std::atomic<size_t> done{0};
  ParallelFor(grasps.size(), threads, [&](size_t i) {
    results[i] = SimulateGrasp(object, grasps[i].T_obj_grasp, gripper, options, seed, i);
    Report(progress, ++done, grasps.size(), "sim");
  });
  return results;
}

nlohmann::json SimResultsToJson(const std::vector<TrialResult>& results, const SimObject& object,
                                const GripperModel& gripper, const SimOptions& options, uint64_t seed) {
  nlohmann::json j;
  j["results"] = nlohmann::json::array();
  std::map<std::string, int> reasons;
  int successes = 0;
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    j["results"].push_back({{"index", i}, {"success", r.success}, {"lifted_m", r.lifted_m}, {"slip_m", r.slip_m},
                            {"reason", r.reason}, {"width_m", r.width_m}});
    successes += r.success;
    if (!r.success) ++reasons[r.reason];
  }
  j["summary"] = {{"trials", results.size()},
                  {"successes", successes},
                  {"success_rate", results.empty() ? 0.0 : double(successes) / results.size()},
                  {"reasons", reasons}};
  nlohmann::json opts = nlohmann::json::object();
  for (const auto& info : DescribeOptions(options)) opts[info.key] = info.value;
  j["settings"] = {{"engine", "bullet " + std::to_string(BT_BULLET_VERSION)},
                   {"collision", object.collision},
                   {"convex_parts", object.convex_parts.size()},
                   {"convexity", object.convexity},
                   {"mass_kg", object.mass.mass_kg},
                   {"mass_from_hull", !object.watertight_mass},
                   {"gripper", gripper.name},
                   {"force_n", options.GripForce(gripper)},
                   {"pad_friction", gripper.friction},
                   {"seed", seed},
                   {"options", opts}};
  return j;
}

}  // namespace gf
