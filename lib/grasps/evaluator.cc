// GraspEvaluator: Bullet collision tests and pad closing, Embree ray casts, contact quality.
#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <btBulletCollisionCommon.h>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "core/error.h"
#include "grasps/grasps.h"
#include "grasps/box_tri.h"
#include "grasps/wrench.h"

namespace gf {
namespace {

btVector3 Bt(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
Eigen::Vector3d Eg(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btTransform Bt(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  btMatrix3x3 m(btScalar(R(0, 0)), btScalar(R(0, 1)), btScalar(R(0, 2)), btScalar(R(1, 0)), btScalar(R(1, 1)),
                btScalar(R(1, 2)), btScalar(R(2, 0)), btScalar(R(2, 1)), btScalar(R(2, 2)));
  return btTransform(m, Bt(Eigen::Vector3d(T.translation())));
}

// Penetrating contacts of one pair; `object` tells which side is the mesh, to pick its triangle.
struct PenetrationCallback : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* object = nullptr;
  bool hit = false;
  bool collect = false;
  Eigen::Vector3d point_sum = Eigen::Vector3d::Zero();
  int points = 0;
  std::vector<int> triangles;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int index0,
                           const btCollisionObjectWrapper* w1, int, int index1) override {
    if (cp.getDistance() >= 0) return 0;
    hit = true;
    if (collect) {
      const bool obj_is_0 = w0->getCollisionObject() == object;
      point_sum += Eg(obj_is_0 ? cp.getPositionWorldOnA() : cp.getPositionWorldOnB());
      ++points;
      const int tri = obj_is_0 ? index0 : index1;
      if (tri >= 0) triangles.push_back(tri);
    }
    return 0;
  }
};

// Contact patch of a pad: the surface inside the (barely penetrating) pad box.
struct ContactAccum {
  bool hit = false;
  double weight = 0;
  Eigen::Vector3d point_sum = Eigen::Vector3d::Zero();
  std::vector<std::pair<int, double>> triangles;  // index, weight
};

// Exact separating-axis test of one box against the triangles Bullet's BVH finds in its bounds; stops
// testing at the first overlap unless the contact patch is wanted.
struct SatCallback : btTriangleCallback {
  const Eigen::MatrixX3d* V = nullptr;
  const Eigen::MatrixX3i* F = nullptr;
  const Eigen::MatrixX4d* spheres = nullptr;  // per triangle: centre, radius
  Eigen::Isometry3d T_box_obj;
  Eigen::Vector3d h;
  ContactAccum* acc = nullptr;  // null: yes/no only
  bool hit = false;
  void processTriangle(btVector3*, int, int index) override {
    if (hit && !acc) return;
    // Bounding-sphere rejection first: one point transformed instead of three.
    const Eigen::Vector4d sp = spheres->row(index).transpose();
    const Eigen::Vector3d c_box = T_box_obj * sp.head<3>();
    if ((c_box.cwiseAbs() - h).maxCoeff() > sp[3]) return;
    const bool small = sp[3] < 0.25 * std::min(h.x(), h.z());
    if (acc && small) {
      // The contact patch of a fine mesh: triangles counted by their centroids (clipping thousands of
      // them per patch is the cost that matters there).
      if ((c_box.cwiseAbs() - h).maxCoeff() > 0) return;
      const Eigen::Vector3d pa = V->row((*F)(index, 0)).transpose(), pb = V->row((*F)(index, 1)).transpose(),
                            pc = V->row((*F)(index, 2)).transpose();
      const double area = 0.5 * (pb - pa).cross(pc - pa).norm();
      hit = true;
      acc->hit = true;
      acc->point_sum += area * sp.head<3>();
      acc->weight += area;
      acc->triangles.push_back({index, area});
      return;
    }
    const Eigen::Vector3d a = T_box_obj * V->row((*F)(index, 0)).transpose();
    const Eigen::Vector3d b = T_box_obj * V->row((*F)(index, 1)).transpose();
    const Eigen::Vector3d c = T_box_obj * V->row((*F)(index, 2)).transpose();
    if (!TriangleOverlapsBox(a, b, c, h)) return;
    hit = true;
    if (!acc) return;
    acc->hit = true;
    Eigen::Vector3d centroid;
    double area = ClipTriangleToBox(a, b, c, h, &centroid);
    if (!(area > 0)) {
      // Touching along an edge or a point: the triangle's vertices, clamped into the box, stand in.
      centroid = ((a.cwiseMax(-h).cwiseMin(h)) + (b.cwiseMax(-h).cwiseMin(h)) + (c.cwiseMax(-h).cwiseMin(h))) / 3.0;
      area = 1e-12;
    }
    acc->point_sum += area * (T_box_obj.inverse() * centroid);
    acc->weight += area;
    acc->triangles.push_back({index, area});
  }
};

// The hull test is an early out before the exact triangle test: any set of the object's supporting planes
// gives the same answers, only more or fewer triangle visits. A dense smooth mesh (the 2M-triangle
// benchmark) has a hull of ~10^5 faces and vertices, and visiting them all for every box made each
// candidate ~200 ms. Such a hull is replaced by the supporting planes along kHullFilterPlanes fixed
// directions (a k-DOP of the hull, exact support values over its vertices), and the box-axis
// projections, which need every vertex, are dropped; small hulls are kept as they are.
constexpr size_t kHullFilterLimit = 512;
constexpr int kHullFilterPlanes = 128;
void BoundHullFilter(std::vector<Eigen::Vector4d>* planes, std::vector<Eigen::Vector3d>* vertices) {
  if (planes->size() <= kHullFilterLimit && vertices->size() <= kHullFilterLimit) return;
  std::vector<Eigen::Vector4d> dop;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < kHullFilterPlanes; ++k) {  // a Fibonacci sphere: evenly spread, deterministic
    const double z = 1.0 - (2.0 * k + 1.0) / kHullFilterPlanes, r = std::sqrt(1.0 - z * z);
    const Eigen::Vector3d n(r * std::cos(golden * k), r * std::sin(golden * k), z);
    double support = -std::numeric_limits<double>::infinity();
    for (const auto& v : *vertices) support = std::max(support, n.dot(v));
    dop.emplace_back(n.x(), n.y(), n.z(), -support);
  }
  *planes = std::move(dop);
  vertices->clear();
}

}  // namespace

// One thread's Bullet state: contactPairTest needs a world for its dispatcher, whose algorithm pool is
// not thread-safe; the shapes themselves are shared read-only.
struct Workspace {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  btCollisionObject object, table;
  std::vector<btCollisionObject> boxes;
};

struct GraspEvaluator::Impl {
  GripperModel gripper;
  GraspPlanOptions options;
  GraspObjectInfo info;
  Eigen::MatrixX3d V;
  Eigen::MatrixX3i F;
  Eigen::MatrixX3d face_normals;  // unit, as the faces are wound (may be inconsistent in a soup)
  Eigen::MatrixX4d tri_spheres;   // bounding sphere of each face: centroid, radius
  std::vector<float> bt_vertices;
  std::vector<int> bt_indices;
  std::unique_ptr<btTriangleIndexVertexArray> mesh_array;
  std::unique_ptr<btBvhTriangleMeshShape> mesh_shape;
  std::unique_ptr<btStaticPlaneShape> table_shape;
  std::vector<GripperBox> box_layout;  // at the full opening; only the y offsets change with width
  std::vector<std::unique_ptr<btBoxShape>> box_shapes;
  // The object's convex hull: a box separated from it misses the mesh, found without visiting the
  // triangles in the box's (often large, for the palm) bounding box.
  bool have_hull = false;
  std::vector<Eigen::Vector4d> hull_planes;
  std::vector<Eigen::Vector3d> hull_vertices;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  std::mutex pool_mutex;
  std::vector<std::unique_ptr<Workspace>> pool;

  void BuildBulletShapes(const TriMesh& mesh);
  void BuildRayScene(const TriMesh& mesh);

  std::unique_ptr<Workspace> Acquire() {
    {
      std::lock_guard<std::mutex> lock(pool_mutex);
      if (!pool.empty()) {
        auto ws = std::move(pool.back());
        pool.pop_back();
        return ws;
      }
    }
    auto ws = std::make_unique<Workspace>();
    ws->object.setCollisionShape(mesh_shape.get());
    ws->table.setCollisionShape(table_shape.get());
    ws->boxes.resize(box_shapes.size());
    for (size_t i = 0; i < box_shapes.size(); ++i) ws->boxes[i].setCollisionShape(box_shapes[i].get());
    return ws;
  }
  void Release(std::unique_ptr<Workspace> ws) {
    std::lock_guard<std::mutex> lock(pool_mutex);
    pool.push_back(std::move(ws));
  }

  // T_obj_box of box i when the pads' inner faces are at y_lo (side -1) and y_hi (side +1) in the tool
  // frame; palm unchanged. Pads and fingers keep their layout offsets relative to the inner face.
  Eigen::Isometry3d BoxPose(const Eigen::Isometry3d& T_obj_grasp, size_t i, double y_lo, double y_hi) const {
    const GripperBox& b = box_layout[i];
    Eigen::Isometry3d T_grasp_box = b.T_grasp_box;
    if (b.side != 0) {
      const double open_inner = b.side * 0.5 * gripper.stroke_max_m;
      const double inner = b.side < 0 ? y_lo : y_hi;
      T_grasp_box.translation().y() += inner - open_inner;
    }
    return T_obj_grasp * T_grasp_box;
  }

  // Whether box i at T_obj_box penetrates the object; with `acc`, also its contact patch.
  bool BoxHitsObject(Workspace* ws, size_t i, const Eigen::Isometry3d& T_obj_box, ContactAccum* acc) const {
    const Eigen::Vector3d h = box_layout[i].half_extents_m;
    if (options.collision == GraspCollision::kGjk) {
      ws->boxes[i].setWorldTransform(Bt(T_obj_box));
      PenetrationCallback cb;
      cb.object = &ws->object;
      cb.collect = acc != nullptr;
      ws->world.contactPairTest(&ws->boxes[i], &ws->object, cb);
      if (acc && cb.hit) {
        acc->hit = true;
        acc->point_sum += cb.point_sum;
        acc->weight += cb.points;
        for (int t : cb.triangles) acc->triangles.push_back({t, 1.0});
      }
      return cb.hit;
    }
    const Eigen::Vector3d ext = T_obj_box.linear().cwiseAbs() * h;
    const Eigen::Vector3d lo = T_obj_box.translation() - ext, hi = T_obj_box.translation() + ext;
    if ((lo.array() > info.bounds.max().array()).any() || (hi.array() < info.bounds.min().array()).any())
      return false;
    if (have_hull && SeparatedFromHull(T_obj_box, h)) return false;
    SatCallback cb;
    cb.V = &V;
    cb.F = &F;
    cb.spheres = &tri_spheres;
    cb.T_box_obj = T_obj_box.inverse();
    cb.h = h;
    cb.acc = acc;
    mesh_shape->processAllTriangles(&cb, Bt(lo), Bt(hi));
    return cb.hit;
  }

  // Separating axes among the hull's face normals and the box's axes (edge-edge axes skipped: the
  // test may miss a separation, never invent one).
  bool SeparatedFromHull(const Eigen::Isometry3d& T_obj_box, const Eigen::Vector3d& h) const {
    const Eigen::Vector3d c = T_obj_box.translation();
    const Eigen::Matrix3d R_obj_box = T_obj_box.linear();
    for (const auto& pl : hull_planes) {
      const Eigen::Vector3d n = pl.head<3>();
      const double r = h.dot((R_obj_box.transpose() * n).cwiseAbs());
      if (n.dot(c) + pl[3] - r > 1e-9) return true;
    }
    if (hull_vertices.empty()) return false;  // a bounded filter (BoundHullFilter): planes only
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d a = R_obj_box.col(i);
      const double cc = a.dot(c);
      double mn = std::numeric_limits<double>::infinity(), mx = -mn;
      for (const auto& v : hull_vertices) {
        const double d = a.dot(v);
        mn = std::min(mn, d);
        mx = std::max(mx, d);
      }
      if (mn > cc + h[i] + 1e-9 || mx < cc - h[i] - 1e-9) return true;
    }
    return false;
  }

  bool BoxHitsTable(Workspace* ws, size_t i, const Eigen::Isometry3d& T_obj_box) const {
    if (!options.table) return false;
    ws->boxes[i].setWorldTransform(Bt(T_obj_box));
    PenetrationCallback tcb;
    ws->world.contactPairTest(&ws->boxes[i], &ws->table, tcb);
    return tcb.hit;
  }

  // Whether any box collides, pads' inner faces at y_lo / y_hi (pads left out with skip_pads).
  bool AnyCollision(Workspace* ws, const Eigen::Isometry3d& T_obj_grasp, double y_lo, double y_hi,
                    bool* table_hit = nullptr, bool skip_pads = false) const {
    // Table first: it is the cheapest test and rejects many approaches from below.
    for (size_t i = 0; i < box_layout.size(); ++i) {
      if (BoxHitsTable(ws, i, BoxPose(T_obj_grasp, i, y_lo, y_hi))) {
        if (table_hit) *table_hit = true;
        return true;
      }
    }
    // Palm first among the object tests: it is the box most often in collision.
    for (size_t k = box_layout.size(); k-- > 0;) {
      if (skip_pads && box_layout[k].part == GripperBox::Part::kPad) continue;
      if (BoxHitsObject(ws, k, BoxPose(T_obj_grasp, k, y_lo, y_hi), nullptr)) return true;
    }
    return false;
  }

  // Pad (and its finger) of `side` with its inner face at y: collision, and the pad's contact patch.
  bool SideCollides(Workspace* ws, const Eigen::Isometry3d& T_obj_grasp, int side, double y, ContactAccum* pad_acc,
                    bool* finger_hit) const {
    bool any = false;
    for (size_t i = 0; i < box_layout.size(); ++i) {
      if (box_layout[i].side != side) continue;
      const Eigen::Isometry3d T_obj_box = BoxPose(T_obj_grasp, i, y, y);
      const bool is_pad = box_layout[i].part == GripperBox::Part::kPad;
      if (BoxHitsTable(ws, i, T_obj_box)) {
        // The table stops the pad or finger as the object would; it is no contact with the object.
        if (finger_hit) *finger_hit = true;
        any = true;
        continue;
      }
      ContactAccum acc;
      if (BoxHitsObject(ws, i, T_obj_box, is_pad && pad_acc ? &acc : nullptr)) {
        any = true;
        if (is_pad && pad_acc) *pad_acc = acc;
        if (!is_pad && finger_hit) *finger_hit = true;
      }
    }
    return any;
  }

  // Where a closing pad first touches: the pad of `side` steps by less than its thickness (so no
  // surface is jumped over), then the first free-to-colliding interval is bisected down to the
  // tolerance. lo: the free end (pad travel from open, m); hi < 0 when the pad closes on nothing.
  struct PadStop {
    double lo = 0, hi = -1;
    bool finger = false;  // what stopped it was the finger link or the table, not the pad
  };
  PadStop FindPadStop(Workspace* ws, const Eigen::Isometry3d& T_obj_tool, int side) const {
    const double travel = gripper.stroke_max_m - gripper.stroke_min_m;
    const double h = std::min(options.close_step_m, 0.9 * gripper.pad_thickness_m);
    PadStop stop;
    for (double d = std::min(h, travel);; d = std::min(d + h, travel)) {
      bool f = false;
      if (SideCollides(ws, T_obj_tool, side, InnerFaceY(side, d), nullptr, &f)) {
        stop.hi = d;
        stop.finger = f;
        break;
      }
      stop.lo = d;
      if (d >= travel) break;
    }
    if (stop.hi < 0) return stop;
    while (stop.hi - stop.lo > options.contact_tolerance_m) {
      const double mid = 0.5 * (stop.lo + stop.hi);
      bool f = false;
      if (SideCollides(ws, T_obj_tool, side, InnerFaceY(side, mid), nullptr, &f)) {
        stop.hi = mid;
        stop.finger = f;
      } else {
        stop.lo = mid;
      }
    }
    return stop;
  }

  // The tool-frame y of the inner face of the pad of `side` after travelling d from open.
  double InnerFaceY(int side, double d) const {
    const double y_open = side * 0.5 * gripper.stroke_max_m;
    return y_open - side * d;
  }

  // Closes pad k (0: side -1, 1: side +1) alone: its resting inner face y (tool frame) and contact.
  // Returns the failure, or null.
  const char* ClosePad(Workspace* ws, const Eigen::Isometry3d& T_obj_tool, int k, double* inner,
                       PadContact* contact) const {
    const int side = k == 0 ? -1 : +1;
    const double travel = gripper.stroke_max_m - gripper.stroke_min_m;
    const PadStop stop = FindPadStop(ws, T_obj_tool, side);
    if (stop.hi < 0) return "pad_missed";
    // The finger link or the table stops the closing before the pad touches.
    if (stop.finger) return "closed_collision";
    // The contact patch: the surface within pad_compliance_m of the pad's face at first touch, as a
    // rubber pad pressed on it (a rigid pad tilted by a degree would touch at one corner only).
    ContactAccum patch;
    bool f_unused = false;
    SideCollides(ws, T_obj_tool, side, InnerFaceY(side, std::min(stop.lo + options.pad_compliance_m, travel)), &patch,
                 &f_unused);
    if (!patch.hit || !(patch.weight > 0)) return "closed_collision";
    // Back off a hair, so the pads rest clear of the surface rather than exactly on it (round-number
    // meshes make the bisection land on the touching position itself).
    *inner = InnerFaceY(side, std::max(0.0, stop.lo - options.pad_clearance_m));
    contact->side = side;
    contact->point = patch.point_sum / patch.weight;
    // The pad moves along -side*y; the surface facing it has its normal against that motion.
    const Eigen::Vector3d y_obj = T_obj_tool.linear().col(1);
    const Eigen::Vector3d motion = -side * y_obj;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const auto& [tri, wgt] : patch.triangles) {
      if (tri < 0 || tri >= face_normals.rows()) continue;
      Eigen::Vector3d fn = face_normals.row(tri).transpose();
      if (fn.dot(motion) > 0) fn = -fn;
      n += wgt * fn;
    }
    contact->normal = n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d(-motion);
    return nullptr;
  }

  // Whether the open gripper collides on its way to T_obj_grasp straight along its approach axis (as
  // it is executed), from approach_check_m back; steps of 2 cm are shorter than every box's extent
  // along z.
  bool ApproachBlocked(Workspace* ws, const Eigen::Isometry3d& T_obj_grasp) const {
    if (!(options.approach_check_m > 0)) return false;
    const double W = gripper.stroke_max_m;
    const Eigen::Vector3d z_obj = T_obj_grasp.linear().col(2);
    const int n = int(std::ceil(options.approach_check_m / 0.02));
    for (int s = 0; s <= n; ++s) {
      Eigen::Isometry3d T_obj_back = T_obj_grasp;
      T_obj_back.translation() -= z_obj * (options.approach_check_m * s / n);
      if (AnyCollision(ws, T_obj_back, -0.5 * W, 0.5 * W)) return true;
    }
    return false;
  }
};

namespace {

// Each face's unit normal and bounding sphere; the area-weighted surface centroid (the bounds'
// centre for a mesh without area).
Eigen::Vector3d FaceData(const TriMesh& mesh, Eigen::MatrixX3d* face_normals, Eigen::MatrixX4d* tri_spheres) {
  face_normals->resize(mesh.num_faces(), 3);
  tri_spheres->resize(mesh.num_faces(), 4);
  Eigen::Vector3d area_centroid = Eigen::Vector3d::Zero();
  double area = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertex(mesh.F(f, 0)), b = mesh.vertex(mesh.F(f, 1)), c = mesh.vertex(mesh.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    face_normals->row(f) = len > 0 ? (n / len).transpose() : Eigen::RowVector3d(0, 0, 1);
    const Eigen::Vector3d cen = (a + b + c) / 3.0;
    tri_spheres->row(f) << cen.transpose(), std::max({(a - cen).norm(), (b - cen).norm(), (c - cen).norm()}) * (1 + 1e-9);
    area += 0.5 * len;
    area_centroid += 0.5 * len * (a + b + c) / 3.0;
  }
  return area > 0 ? Eigen::Vector3d(area_centroid / area) : mesh.Bounds().center();
}

// Bounds, table, centre (of mass when the mesh encloses it, else the surface centroid) and radius.
GraspObjectInfo ObjectInfo(const TriMesh& mesh, const Eigen::Vector3d& surface_centroid,
                           const GraspPlanOptions& options) {
  GraspObjectInfo info;
  info.bounds = mesh.Bounds();
  info.table_z = info.bounds.min().z() - options.table_clearance_m;
  info.center = surface_centroid;
  try {
    const MassProperties mp = ComputeMassProperties(mesh, 1000.0);
    if (info.bounds.exteriorDistance(mp.center_of_mass) == 0) {
      info.center = mp.center_of_mass;
      info.closed_mass = true;
    }
  } catch (const ValueError&) {
    // Open or inconsistently wound: the surface centroid stands in for the centre of mass.
  }
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i)
    info.radius_m = std::max(info.radius_m, (mesh.vertex(i) - info.center).norm());
  info.radius_m = std::max(info.radius_m, 1e-4);
  return info;
}

}  // namespace

// The mesh as a BVH triangle shape, the table plane and the gripper's boxes at full opening.
void GraspEvaluator::Impl::BuildBulletShapes(const TriMesh& mesh) {
  bt_vertices.resize(3 * mesh.num_vertices());
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) bt_vertices[3 * i + k] = float(mesh.V(i, k));
  bt_indices.resize(3 * mesh.num_faces());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) bt_indices[3 * f + k] = mesh.F(f, k);
  mesh_array = std::make_unique<btTriangleIndexVertexArray>(int(mesh.num_faces()), bt_indices.data(),
                                                            int(3 * sizeof(int)), int(mesh.num_vertices()),
                                                            bt_vertices.data(), int(3 * sizeof(float)));
  mesh_shape = std::make_unique<btBvhTriangleMeshShape>(mesh_array.get(), true, true);
  mesh_shape->setMargin(0);
  table_shape = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), btScalar(info.table_z));
  table_shape->setMargin(0);
  box_layout = GripperBoxes(gripper, gripper.stroke_max_m);
  for (const auto& b : box_layout) {
    // btBoxShape keeps its outer extents with the margin inside them (rounded edges of that radius).
    auto s = std::make_unique<btBoxShape>(Bt(b.half_extents_m));
    s->setMargin(btScalar(std::min(gripper.collision_margin_m, 0.5 * b.half_extents_m.minCoeff())));
    box_shapes.push_back(std::move(s));
  }
}

// The Embree scene of the ray casts, from the same float vertices as the BVH.
void GraspEvaluator::Impl::BuildRayScene(const TriMesh& mesh) {
  // No "threads=N": with Embree's TBB tasking it caps TBB for the whole process (see render.cc).
  device = rtcNewDevice(nullptr);
  if (!device) throw std::runtime_error("Embree device creation failed");
  scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.num_vertices()));
  std::copy(bt_vertices.begin(), bt_vertices.end(), vb);
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh.num_faces()));
  for (size_t i = 0; i < bt_indices.size(); ++i) ib[i] = unsigned(bt_indices[i]);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  tbb::task_arena single(1);  // a deterministic single-threaded BVH build, without a global cap
  single.execute([&] { rtcCommitScene(scene); });
}

GraspEvaluator::GraspEvaluator(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.gripper = gripper;
  m.options = options;
  if (mesh.num_faces() == 0) throw ValueError("the mesh has no faces");
  m.V = mesh.V;
  m.F = mesh.F;
  m.info = ObjectInfo(mesh, FaceData(mesh, &m.face_normals, &m.tri_spheres), options);
  m.BuildBulletShapes(mesh);
  m.have_hull = ConvexHull3(mesh.V, &m.hull_planes, &m.hull_vertices);
  if (m.have_hull) BoundHullFilter(&m.hull_planes, &m.hull_vertices);
  m.BuildRayScene(mesh);
}

GraspEvaluator::~GraspEvaluator() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

const GraspObjectInfo& GraspEvaluator::object() const { return impl_->info; }

double GraspEvaluator::RayCast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                               Eigen::Vector3d* normal) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = float(o.x());
  rh.ray.org_y = float(o.y());
  rh.ray.org_z = float(o.z());
  rh.ray.dir_x = float(d.x());
  rh.ray.dir_y = float(d.y());
  rh.ray.dir_z = float(d.z());
  rh.ray.tnear = float(t_min);
  rh.ray.tfar = float(t_max);
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return -1;
  if (normal) *normal = impl_->face_normals.row(rh.hit.primID).transpose();
  return rh.ray.tfar;
}

bool GraspEvaluator::Collides(const Eigen::Isometry3d& T_obj_grasp, double opening_m) const {
  auto ws = impl_->Acquire();
  const double w = std::clamp(opening_m, impl_->gripper.stroke_min_m, impl_->gripper.stroke_max_m);
  const bool c = impl_->AnyCollision(ws.get(), T_obj_grasp, -0.5 * w, 0.5 * w);
  impl_->Release(std::move(ws));
  return c;
}

GraspQuality GraspEvaluator::Quality(const std::array<PadContact, 2>& contacts, bool with_volume) const {
  const Impl& m = *impl_;
  std::vector<Wrench> all;
  for (const auto& c : contacts) {
    auto w = SoftFingerWrenches(c.point, -c.normal, m.info.center, m.info.radius_m, m.gripper.friction,
                                m.options.cone_edges, m.options.torsion_m);
    all.insert(all.end(), w.begin(), w.end());
  }
  const WrenchQuality wq = EvaluateWrenches(all, with_volume);
  GraspQuality q;
  q.force_closure = wq.force_closure;
  q.epsilon = wq.epsilon;
  q.volume = wq.volume;
  q.wrench_rank = wq.rank;
  return q;
}

GraspCandidate GraspEvaluator::Evaluate(const Eigen::Isometry3d& T_obj_tool) const {
  Impl& m = *impl_;
  GraspCandidate c;
  c.T_obj_grasp = T_obj_tool;
  auto ws = m.Acquire();
  struct ReleaseOnExit {
    Impl& m;
    std::unique_ptr<Workspace>& ws;
    ~ReleaseOnExit() { m.Release(std::move(ws)); }
  } release{m, ws};

  const double W = m.gripper.stroke_max_m;
  bool table_hit = false;
  if (m.AnyCollision(ws.get(), T_obj_tool, -0.5 * W, 0.5 * W, &table_hit)) {
    c.failure = table_hit ? "table_collision" : "open_collision";
    return c;
  }
  double inner[2];
  for (int k = 0; k < 2; ++k) {
    if (const char* why = m.ClosePad(ws.get(), T_obj_tool, k, &inner[k], &c.contacts[k])) {
      c.failure = why;
      return c;
    }
  }
  c.width_m = inner[1] - inner[0];
  if (c.width_m < std::max(m.options.min_width_m, m.gripper.stroke_min_m)) {
    c.failure = "too_narrow";
    return c;
  }
  if (c.width_m > W) {
    c.failure = "too_wide";
    return c;
  }
  // Re-centre the tool frame midway between the pads at contact (DESIGN.md).
  const Eigen::Vector3d y_obj = T_obj_tool.linear().col(1);
  c.T_obj_grasp.translation() += y_obj * (0.5 * (inner[0] + inner[1]));
  // The pads are free there by the bisection; the palm moved with the re-centring, the fingers closed.
  if (m.AnyCollision(ws.get(), c.T_obj_grasp, -0.5 * c.width_m, 0.5 * c.width_m, nullptr, true)) {
    c.failure = "closed_collision";
    return c;
  }
  if (m.ApproachBlocked(ws.get(), c.T_obj_grasp)) {
    c.failure = "approach_collision";
    return c;
  }
  c.quality = Quality(c.contacts, /*with_volume=*/false);
  return c;
}

}  // namespace gf
