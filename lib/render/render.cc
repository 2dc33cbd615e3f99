#include "render/render.h"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/transform.h"
#include "io/png_writer.h"

namespace fs = std::filesystem;

namespace gf {

void RenderOptions::Serialize(OptionsVisitor* v) {
  v->Visit("rig", &rig, "rig file: a name in configs/rigs/ or a path");
  v->Visit("steps", &steps, "turntable steps to render (0 = the rig's)", AtLeast(0));
  v->Visit("turntable_step_deg", &turntable_step_deg, "turntable step in degrees (0 = the rig's)", InRange(0, 360));
  v->Visit("noise", &noise, "D435 depth noise (false: exact depth, still quantised)");
  v->Visit("shadows", &shadows, "no reading where the right imager cannot see the point");
  v->VisitEnum("place", &place, "rest the mesh on the turntable, centred", kMeshPlacementNames);
  v->Visit("write_rgb", &write_rgb, "write rgb/ images");
  v->Visit("object", &object, "object name in capture.json (empty: the mesh file's stem)");
  v->Visit("mesh", &mesh, "how the mesh file is read");
}

std::string RenderOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (rig.empty()) return "rig must not be empty";
  return {};
}

Eigen::Isometry3d PlaceOnTable(const TriMesh& mesh_obj, MeshPlacement place) {
  Eigen::Isometry3d T_table_obj = Eigen::Isometry3d::Identity();
  if (place == MeshPlacement::kNever || mesh_obj.num_vertices() == 0) return T_table_obj;
  const Eigen::AlignedBox3d box = mesh_obj.Bounds();
  const Eigen::Vector3d shift(-box.center().x(), -box.center().y(), -box.min().z());
  if (place == MeshPlacement::kAuto && std::abs(shift.z()) <= 0.001 && shift.head<2>().norm() <= 0.05) return T_table_obj;
  T_table_obj.translation() = shift;
  return T_table_obj;
}

// ---------------------------------------------------------------- renderer

namespace {

constexpr int kTile = 4;  // 4x4 pixel tiles, one 16-ray packet each

struct ImageBox {  // projected bounds in pixels; `all` when the projection is unbounded
  bool all = true;
  double u0 = 0, u1 = 0, v0 = 0, v1 = 0;
};

ImageBox ProjectBox(const Eigen::AlignedBox3d& box_obj, const Eigen::Isometry3d& T_cam_obj, const PinholeCamera& K,
                    double x_shift) {
  ImageBox b;
  b.all = false;
  b.u0 = b.v0 = std::numeric_limits<double>::infinity();
  b.u1 = b.v1 = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c = box_obj.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i));
    Eigen::Vector3d p = T_cam_obj * c;
    p.x() -= x_shift;
    if (p.z() <= 1e-3) {
      b.all = true;
      return b;
    }
    const double u = K.fx * p.x() / p.z() + K.cx, v = K.fy * p.y() / p.z() + K.cy;
    b.u0 = std::min(b.u0, u);
    b.u1 = std::max(b.u1, u);
    b.v0 = std::min(b.v0, v);
    b.v1 = std::max(b.v1, v);
  }
  b.u0 -= 1;
  b.v0 -= 1;
  b.u1 += 1;
  b.v1 += 1;
  return b;
}

bool Overlaps(const ImageBox& b, double u0, double u1, double v0, double v1) {
  return b.all || !(u1 < b.u0 || u0 > b.u1 || v1 < b.v0 || v0 > b.v1);
}

// Standard normal quantiles at (i + 0.5) / 4096: a draw is one 12-bit index, much cheaper than
// Box-Muller per pixel, and indistinguishable once depth is quantised (tails cut at 3.7 sigma).
const float* NormalTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(4096);
    for (int i = 0; i < 4096; ++i) {
      const double p = (i + 0.5) / 4096;
      double lo = -10, hi = 10;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      t[i] = static_cast<float>(0.5 * (lo + hi));
    }
    return t;
  }();
  return table.data();
}

// floor() without a libm call (the build targets baseline x86-64, where std::floor is not inlined).
inline long FastFloor(double x) {
  const long i = static_cast<long>(x);
  return i - (x < static_cast<double>(i));
}

inline double Checker3(const Eigen::Vector3d& p, double cell) {
  const double inv = 1.0 / cell;
  const long i = FastFloor(p.x() * inv) + FastFloor(p.y() * inv) + FastFloor(p.z() * inv);
  return (i & 1) ? 1.0 : 0.0;
}

}  // namespace

struct Renderer::Impl {
  Rig rig;
  RenderOptions options;
  PinholeCamera K;
  std::vector<CaptureCamera> cameras;
  Eigen::Isometry3d T_table_obj;
  Eigen::AlignedBox3d box_obj;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Renderer::Renderer(const TriMesh& mesh_obj, const Rig& rig, const RenderOptions& options,
                   const Eigen::Isometry3d& T_table_obj)
    : impl_(std::make_unique<Impl>()) {
  if (auto why = rig.Check(); !why.empty()) throw UsageError("rig " + rig.name + ": " + why);
  if (mesh_obj.num_faces() == 0) throw WorkError("render: the mesh has no triangles");
  auto& m = *impl_;
  m.rig = rig;
  m.options = options;
  m.K = rig.Intrinsics();
  m.cameras = rig.Cameras();
  m.T_table_obj = T_table_obj;
  m.box_obj = mesh_obj.Bounds();
  // No "threads=N" here: with Embree's TBB tasking that caps TBB for the whole process (a
  // tbb::global_control), which silently serialised every ParallelFor while the device lived.
  m.device = rtcNewDevice("set_affinity=0");
  if (!m.device) throw WorkError("render: cannot create an Embree device");
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh_obj.num_vertices()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh_obj.num_faces()));
  for (Eigen::Index i = 0; i < mesh_obj.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(mesh_obj.V(i, k));
  for (Eigen::Index i = 0; i < mesh_obj.num_faces(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(mesh_obj.F(i, k));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(m.scene, geom);
  rtcReleaseGeometry(geom);
  // One builder thread, inside an arena of its own: the BVH (and so every hit on exact ties) does
  // not depend on the machine or on --threads.
  tbb::task_arena single(1);
  single.execute([&] { rtcCommitScene(m.scene); });
}

Renderer::~Renderer() = default;

const std::vector<CaptureCamera>& Renderer::cameras() const { return impl_->cameras; }

Eigen::Isometry3d Renderer::T_cam_obj(int camera, double turntable_deg) const {
  return impl_->cameras.at(camera).T_table_cam.inverse() * RotZ(turntable_deg * M_PI / 180) * impl_->T_table_obj;
}

FrameImages Renderer::RenderFrame(int camera, double turntable_deg, uint64_t seed, uint64_t step_index) const {
  FrameImages out;
  RenderFrame(camera, turntable_deg, seed, step_index, &out);
  return out;
}

namespace {

// What every tile of one frame shares: the scene, the poses, the object's image boxes and the sensor,
// noise and shading constants.
struct FrameSetup {
  RTCScene scene;
  const PinholeCamera* K;
  const Rig* rig;
  bool shadows = false, write_rgb = false;
  Eigen::Isometry3d T_obj_table;  ///< the object frame at this turntable angle
  Eigen::Matrix3d R_obj_cam, R_table_cam, R_table_obj;
  Eigen::Vector3d o_obj;        ///< camera centre, object frame
  Eigen::Vector3d o_right_obj;  ///< right imager's centre, object frame
  Eigen::Vector3d o_table;      ///< camera centre, table frame
  ImageBox box_left, box_right;
  double fB = 0, inv_fx = 0, inv_fy = 0, inv_unit = 0, noise_gain = 0, cos2_grazing = 0;
  Eigen::Vector3d light_table;
  double table_shade = 0, turntable_r2 = 0;
  const float* normal_table = nullptr;
  uint64_t frame_key = 0;  ///< noise: one key per (seed, camera, step)
  int tiles_x = 0;
};

// One 4x4 tile's ray packet and what it hit.
struct Tile {
  int u0 = 0, v0 = 0;
  bool obj_tile = false;  ///< the object's image box overlaps the tile: rays are traced
  alignas(64) int valid[16];
  RTCRayHit16 rh;
  double t_table[16], dcx[16], dcy[16];  ///< table hit depth, camera-frame direction at z = 1
  Eigen::Vector3d d_obj[16];             ///< direction, object frame (object tiles and shadow rays only)
  bool is_obj[16], is_hit[16], shadowed[16];
  double depth[16];
};

// Primary rays: the table by its plane, the object (only where its box projects) by Embree.
void TracePrimary(const FrameSetup& s, RTCIntersectContext* context, Tile* t) {
  const PinholeCamera& K = *s.K;
  const float inf = std::numeric_limits<float>::infinity();
  t->obj_tile = Overlaps(s.box_left, t->u0, t->u0 + kTile - 1, t->v0, t->v0 + kTile - 1);
  RTCRayHit16& rh = t->rh;
  for (int k = 0; k < 16; ++k) {
    const int u = t->u0 + (k & 3), v = t->v0 + (k >> 2);
    t->valid[k] = (u < K.width && v < K.height) ? -1 : 0;
    // Unnormalised direction with z = 1 in the camera: the ray parameter is the depth.
    t->dcx[k] = (u - K.cx) * s.inv_fx;
    t->dcy[k] = (v - K.cy) * s.inv_fy;
    const double dz_table = s.R_table_cam(2, 0) * t->dcx[k] + s.R_table_cam(2, 1) * t->dcy[k] + s.R_table_cam(2, 2);
    t->t_table[k] = dz_table < 0 ? -s.o_table.z() / dz_table : std::numeric_limits<double>::infinity();
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    if (!t->obj_tile) continue;  // table-only tiles never need the object-frame direction
    t->d_obj[k] = s.R_obj_cam * Eigen::Vector3d(t->dcx[k], t->dcy[k], 1.0);
    rh.ray.org_x[k] = static_cast<float>(s.o_obj.x());
    rh.ray.org_y[k] = static_cast<float>(s.o_obj.y());
    rh.ray.org_z[k] = static_cast<float>(s.o_obj.z());
    rh.ray.dir_x[k] = static_cast<float>(t->d_obj[k].x());
    rh.ray.dir_y[k] = static_cast<float>(t->d_obj[k].y());
    rh.ray.dir_z[k] = static_cast<float>(t->d_obj[k].z());
    rh.ray.tnear[k] = 0.0f;
    rh.ray.tfar[k] = std::isfinite(t->t_table[k]) ? static_cast<float>(t->t_table[k]) : inf;
    rh.ray.time[k] = 0;
    rh.ray.mask[k] = ~0u;
    rh.ray.id[k] = k;
    rh.ray.flags[k] = 0;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  if (t->obj_tile) rtcIntersect16(t->valid, s.scene, context, &rh);
}

// Stereo shadow: is the point visible from the right imager? Only the object can block it, and only
// if the point's image in the right camera falls inside the object's projection there.
void TraceShadows(const FrameSetup& s, RTCIntersectContext* context, Tile* t) {
  double u_right_min = 1e30, u_right_max = -1e30;
  bool any_hit = false;
  for (int k = 0; k < 16; ++k) {
    t->is_obj[k] = t->valid[k] && t->rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    t->is_hit[k] = t->valid[k] && (t->is_obj[k] || std::isfinite(t->t_table[k]));
    t->depth[k] = 0;
    t->shadowed[k] = false;
    if (!t->is_hit[k]) continue;
    any_hit = true;
    t->depth[k] = t->is_obj[k] ? static_cast<double>(t->rh.ray.tfar[k]) : t->t_table[k];
    const double u = t->u0 + (k & 3) - s.fB / t->depth[k];
    u_right_min = std::min(u_right_min, u);
    u_right_max = std::max(u_right_max, u);
  }
  if (!s.shadows || !any_hit || !Overlaps(s.box_right, u_right_min, u_right_max, t->v0, t->v0 + kTile - 1)) return;
  RTCRay16 sr;
  alignas(64) int svalid[16];
  for (int k = 0; k < 16; ++k) {
    svalid[k] = t->is_hit[k] ? -1 : 0;
    if (!t->is_hit[k]) {
      sr.tnear[k] = 0;
      sr.tfar[k] = -1;
      continue;
    }
    if (!t->obj_tile) t->d_obj[k] = s.R_obj_cam * Eigen::Vector3d(t->dcx[k], t->dcy[k], 1.0);
    const Eigen::Vector3d p = s.o_obj + t->depth[k] * t->d_obj[k];
    const Eigen::Vector3d dir = s.o_right_obj - p;
    sr.org_x[k] = static_cast<float>(p.x());
    sr.org_y[k] = static_cast<float>(p.y());
    sr.org_z[k] = static_cast<float>(p.z());
    sr.dir_x[k] = static_cast<float>(dir.x());
    sr.dir_y[k] = static_cast<float>(dir.y());
    sr.dir_z[k] = static_cast<float>(dir.z());
    sr.tnear[k] = static_cast<float>(2e-4 / dir.norm());  // 0.2 mm off the surface
    sr.tfar[k] = 1.0f;
    sr.time[k] = 0;
    sr.mask[k] = ~0u;
    sr.id[k] = k;
    sr.flags[k] = 0;
  }
  rtcOccluded16(svalid, s.scene, context, &sr);
  const float inf = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 16; ++k) t->shadowed[k] = t->is_hit[k] && sr.tfar[k] == -inf;
}

// The colour of hit pixel k of the tile at depth z.
void ShadePixel(const FrameSetup& s, const Tile& t, int k, double z, const Eigen::Vector3d& n_facing_obj,
                uint8_t* rgb_px) {
  double b, g, r;
  if (t.is_obj[k]) {
    const Eigen::Vector3d p_obj = s.o_obj + z * t.d_obj[k];
    const Eigen::Vector3d n_table = s.R_table_obj * n_facing_obj;
    const double shade = 255.0 * (0.25 + 0.75 * std::max(0.0, n_table.dot(s.light_table)));
    const double tex = shade * (0.85 + 0.15 * Checker3(p_obj, 0.02));
    b = 0.15 * tex, g = 0.35 * tex, r = 0.85 * tex;
  } else {
    const Eigen::Vector3d p_table = s.o_table + z * (s.R_table_cam * Eigen::Vector3d(t.dcx[k], t.dcy[k], 1.0));
    if (p_table.x() * p_table.x() + p_table.y() * p_table.y() < s.turntable_r2) {
      // The turntable turns with the object: a checker in the object frame.
      const Eigen::Vector3d p_obj = s.T_obj_table * p_table;
      const double c = s.table_shade * (0.35 + 0.4 * Checker3(Eigen::Vector3d(p_obj.x(), p_obj.y(), 0), 0.025));
      b = g = r = c;
    } else {
      // Table top: 4 cm tiles with 1 cm stripes, fixed in the table frame.
      const long tile = FastFloor(p_table.x() * 25.0) + FastFloor(p_table.y() * 25.0);
      const long stripe = FastFloor((p_table.x() + 0.5 * p_table.y()) * 100.0);
      const double c = s.table_shade * (0.75 + 0.15 * (tile & 1) + 0.1 * (stripe & 1));
      b = 0.30 * c, g = 0.45 * c, r = 0.60 * c;
    }
  }
  rgb_px[0] = static_cast<uint8_t>(std::min(b, 255.0));
  rgb_px[1] = static_cast<uint8_t>(std::min(g, 255.0));
  rgb_px[2] = static_cast<uint8_t>(std::min(r, 255.0));
}

// The tile's pixels: measured depth (range, incidence, shadow and disparity noise), true depth, mask
// and colour.
void WriteTile(const FrameSetup& s, const Tile& t, int tile_index, FrameImages* out) {
  const Rig& rig = *s.rig;
  const uint64_t tile_key = static_cast<uint64_t>(tile_index) * 4;
  uint64_t bits = 0;
  for (int k = 0; k < 16; ++k) {
    // Five 12-bit draws per 64-bit word, one per lane whatever is hit, so the sequence never
    // depends on the geometry: a SplitMix64 stream at (frame key, tile, word).
    if (k % 5 == 0) bits = Mix64(s.frame_key + (tile_key + k / 5) * 0x9e3779b97f4a7c15ULL);
    const double gauss = s.normal_table[bits & 4095];
    bits >>= 12;
    if (!t.valid[k]) continue;
    const int u = t.u0 + (k & 3), v = t.v0 + (k >> 2);
    uint16_t& depth_px = out->depth.ptr<uint16_t>(v)[u];
    float& true_px = out->depth_true.ptr<float>(v)[u];
    uint8_t& mask_px = out->mask_true.ptr<uint8_t>(v)[u];
    uint8_t* rgb_px = out->rgb.ptr<uint8_t>(v) + 3 * u;
    depth_px = 0;
    true_px = 0;
    mask_px = t.is_obj[k] ? 255 : 0;
    if (!t.is_hit[k]) {
      if (s.write_rgb) rgb_px[0] = rgb_px[1] = rgb_px[2] = 0;
      continue;
    }
    const double z = t.depth[k];
    true_px = static_cast<float>(z);
    double cos2_inc;
    Eigen::Vector3d n_facing_obj = Eigen::Vector3d::UnitZ();
    if (t.is_obj[k]) {
      const Eigen::Vector3d n(t.rh.hit.Ng_x[k], t.rh.hit.Ng_y[k], t.rh.hit.Ng_z[k]);
      const double nd = n.dot(t.d_obj[k]);
      cos2_inc = nd * nd / (n.squaredNorm() * t.d_obj[k].squaredNorm());
      n_facing_obj = (nd > 0 ? -n : n).normalized();
    } else {
      const double dz_table = -s.o_table.z() / z;  // table-frame z of the direction (p_table.z = 0)
      cos2_inc = dz_table * dz_table / (t.dcx[k] * t.dcx[k] + t.dcy[k] * t.dcy[k] + 1.0);
    }
    if (z >= rig.min_range_m && z <= rig.max_range_m && cos2_inc >= s.cos2_grazing && !t.shadowed[k]) {
      // Disparity noise: z' = fB / (fB / z + s g) = z / (1 + z s g / (f B)).
      const double denom = 1.0 + z * s.noise_gain * gauss;
      const double z_meas = denom > 0 ? z / denom : 0.0;
      const double units = z_meas * s.inv_unit + 0.5;  // positive: truncation rounds
      if (units >= 1 && units < 65536) depth_px = static_cast<uint16_t>(units);
    }
    if (s.write_rgb) ShadePixel(s, t, k, z, n_facing_obj, rgb_px);
  }
}

}  // namespace

void Renderer::RenderFrame(int camera, double turntable_deg, uint64_t seed, uint64_t step_index,
                           FrameImages* out_images) const {
  // Embree's recommended denormal handling, per thread.
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  const auto& m = *impl_;
  const PinholeCamera& K = m.K;
  const Rig& rig = m.rig;
  const Eigen::Isometry3d T_table_obj_theta = RotZ(turntable_deg * M_PI / 180) * m.T_table_obj;
  const Eigen::Isometry3d T_table_cam = m.cameras.at(camera).T_table_cam;
  const Eigen::Isometry3d T_cam_obj = T_table_cam.inverse() * T_table_obj_theta;
  const Eigen::Isometry3d T_obj_cam = T_cam_obj.inverse();
  FrameSetup s;
  s.scene = m.scene;
  s.K = &K;
  s.rig = &rig;
  s.shadows = m.options.shadows;
  s.write_rgb = m.options.write_rgb;
  s.T_obj_table = T_table_obj_theta.inverse();
  s.R_obj_cam = T_obj_cam.linear();
  s.o_obj = T_obj_cam.translation();
  s.o_right_obj = T_obj_cam * Eigen::Vector3d(rig.baseline_m, 0, 0);
  s.R_table_cam = T_table_cam.linear();
  s.o_table = T_table_cam.translation();
  s.R_table_obj = T_table_obj_theta.linear();
  s.box_left = ProjectBox(m.box_obj, T_cam_obj, K, 0.0);
  s.box_right = ProjectBox(m.box_obj, T_cam_obj, K, rig.baseline_m);
  s.fB = K.fx * rig.baseline_m;
  s.inv_fx = 1.0 / K.fx, s.inv_fy = 1.0 / K.fy, s.inv_unit = 1.0 / rig.depth_unit_m;
  s.noise_gain = (m.options.noise ? rig.subpixel : 0.0) / s.fB;
  const double cos_grazing = std::cos(rig.grazing_deg * M_PI / 180);
  s.cos2_grazing = cos_grazing * cos_grazing;
  s.light_table = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  s.table_shade = 255.0 * (0.25 + 0.75 * std::max(0.0, s.light_table.z()));
  s.turntable_r2 = rig.turntable_radius_m * rig.turntable_radius_m;
  s.normal_table = NormalTable();
  // Noise: one key per (seed, camera, step); each tile draws from its own position in the stream.
  s.frame_key = Rng(seed, {static_cast<uint64_t>(camera), step_index}).Next();

  FrameImages& out = *out_images;  // buffers are reused when the caller passes the same images again
  out.depth.create(K.height, K.width, CV_16U);
  out.depth_true.create(K.height, K.width, CV_32F);
  out.rgb.create(K.height, K.width, CV_8UC3);
  out.mask_true.create(K.height, K.width, CV_8U);
  if (!s.write_rgb) out.rgb.setTo(cv::Scalar(0, 0, 0));

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // 4x4 tiles of neighbouring pixels
  s.tiles_x = (K.width + kTile - 1) / kTile;
  const int tiles_y = (K.height + kTile - 1) / kTile;
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < s.tiles_x; ++tx) {
      Tile t;
      t.u0 = tx * kTile, t.v0 = ty * kTile;
      TracePrimary(s, &context, &t);
      TraceShadows(s, &context, &t);
      WriteTile(s, t, ty * s.tiles_x + tx, &out);
    }
  }
}

// ---------------------------------------------------------------- capture

namespace {

// The rig as capture.json records it (what a reader needs to know of the sensor model).
nlohmann::json RigJson(const Rig& rig) {
  nlohmann::json j = nlohmann::json::object();
  j["name"] = rig.name;
  j["steps"] = rig.steps;
  j["turntable_step_deg"] = rig.turntable_step_deg;
  j["baseline_m"] = rig.baseline_m;
  j["subpixel"] = rig.subpixel;
  j["min_range_m"] = rig.min_range_m;
  j["max_range_m"] = rig.max_range_m;
  j["grazing_deg"] = rig.grazing_deg;
  return j;
}

}  // namespace

RenderResult RenderCapture(const TriMesh& mesh_obj, const Rig& rig_in, const RenderOptions& options,
                           const fs::path& out_dir, uint64_t seed, int threads, const ProgressFn& progress,
                           const StagedFilesFn& add_files) {
  const auto t0 = std::chrono::steady_clock::now();
  if (auto why = options.Check(); !why.empty()) throw UsageError(why);
  Rig rig = rig_in;
  if (options.steps > 0) rig.steps = options.steps;
  if (options.turntable_step_deg > 0) rig.turntable_step_deg = options.turntable_step_deg;
  RenderResult result;
  result.T_table_obj = PlaceOnTable(mesh_obj, options.place);
  const Renderer renderer(mesh_obj, rig, options, result.T_table_obj);
  const auto& cams = renderer.cameras();

  StagingDir staging(out_dir);
  const fs::path dir = staging.path();
  for (const char* sub : {"rgb", "depth", "truth/mask"}) fs::create_directories(dir / sub);

  Capture capture;
  capture.dir = dir;
  capture.depth_scale = rig.depth_unit_m;
  capture.T_table_obj = result.T_table_obj;
  capture.cameras = cams;
  nlohmann::json truth_masks = nlohmann::json::array();
  struct Job {
    int camera;
    int step;
  };
  std::vector<Job> jobs;
  for (int s = 0; s < rig.steps; ++s) {
    for (int c = 0; c < static_cast<int>(cams.size()); ++c) {
      jobs.push_back({c, s});
      char stem[64];
      std::snprintf(stem, sizeof stem, "%s_%03d.png", cams[c].id.c_str(), s);
      CaptureFrame f;
      f.camera = cams[c].id;
      f.turntable_deg = s * rig.turntable_step_deg;
      f.rgb = options.write_rgb ? std::string("rgb/") + stem : "";
      f.depth = std::string("depth/") + stem;
      capture.frames.push_back(f);
      truth_masks.push_back(std::string("truth/mask/") + stem);
    }
  }
  std::vector<double> valid(jobs.size()), object(jobs.size());
  std::atomic<size_t> done{0};
  ParallelFor(jobs.size(), threads, [&](size_t i) {
    const auto& f = capture.frames[i];
    thread_local FrameImages img;  // reused: fresh 3 MB images per frame cost page faults
    renderer.RenderFrame(jobs[i].camera, f.turntable_deg, seed, jobs[i].step, &img);
    const double n = static_cast<double>(img.depth.total());
    valid[i] = cv::countNonZero(img.depth) / n;
    object[i] = cv::countNonZero(img.mask_true) / n;
    WritePngStaged(dir / f.depth, img.depth);  // dir is the staging folder
    if (options.write_rgb) WritePngStaged(dir / f.rgb, img.rgb);
    WritePngStaged(dir / truth_masks[i].get<std::string>(), img.mask_true);
    Report(progress, ++done, jobs.size(), "render");
  });
  SaveMesh(dir / "truth" / "mesh.ply", mesh_obj);
  capture.extra["rig"] = RigJson(rig);
  if (!options.object.empty()) capture.extra["object"] = options.object;
  capture.extra["synthetic"] = {{"seed", seed}, {"noise", options.noise}, {"shadows", options.shadows}};
  capture.extra["truth"] = {{"mesh", "truth/mesh.ply"}, {"masks", truth_masks}};
  WriteCapture(capture);
  if (add_files) add_files(dir);
  staging.Commit();

  result.capture_dir = out_dir;
  result.frames = jobs.size();
  result.triangles = static_cast<size_t>(mesh_obj.num_faces());
  for (size_t i = 0; i < jobs.size(); ++i) {
    result.valid_depth_fraction += valid[i] / jobs.size();
    result.object_pixel_fraction += object[i] / jobs.size();
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace gf
