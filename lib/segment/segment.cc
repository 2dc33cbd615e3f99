#include "segment/segment.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "io/png_writer.h"

namespace fs = std::filesystem;

namespace gf {

void SegmentOptions::Serialize(OptionsVisitor* v) {
  v->Visit("plane_search_m", &plane_search_m,
           "table points are searched within this distance of the calibrated plane (m)", Above(0));
  v->Visit("plane_ransac_m", &plane_ransac_m, "RANSAC inlier distance to the table plane (m)", Above(0));
  v->Visit("plane_max_tilt_deg", &plane_max_tilt_deg,
           "largest tilt of the fitted table plane against the calibrated one (deg)", InRangeAbove(0, 45));
  v->Visit("margin_m", &margin_m, "smallest height above the table plane that counts as object (m)", AtLeast(0));
  v->Visit("noise_sigmas", &noise_sigmas,
           "height threshold in depth-noise sigmas: max(margin_m, noise_sigmas * sigma(z))", AtLeast(0));
  v->Visit("stereo_subpixel", &stereo_subpixel, "depth noise model: subpixel disparity error", Above(0));
  v->Visit("stereo_baseline_m", &stereo_baseline_m, "depth noise model: stereo baseline (m)", Above(0));
  v->Visit("grow_px", &grow_px, "grow the object region by up to this many pixels near the table", AtLeast(0));
  v->Visit("grow_margin_m", &grow_margin_m, "smallest height above the plane a grown pixel needs (m)", AtLeast(0));
  v->Visit("grow_sigmas", &grow_sigmas, "height a grown pixel needs in noise sigmas", AtLeast(0));
  v->Visit("workspace_radius_m", &workspace_radius_m, "working volume: cylinder radius about the turntable axis (m)", Above(0));
  v->Visit("workspace_height_m", &workspace_height_m, "working volume: cylinder height above the table (m)", Above(0));
  v->Visit("min_component_fraction", &min_component_fraction,
           "drop image components smaller than this fraction of the largest", InRange(0, 1));
  v->Visit("min_component_px", &min_component_px, "drop image components with fewer pixels", AtLeast(1));
  v->Visit("fill_hole_invalid_fraction", &fill_hole_invalid_fraction,
           "fill enclosed holes when at least this fraction has no depth reading", InRange(0, 1));
  v->Visit("grazing_fill_px", &grazing_fill_px,
           "grow into pixels without depth (grazing faces) by up to this many pixels (0 = off)", AtLeast(0));
  v->Visit("table_grazing_deg", &table_grazing_deg,
           "no-depth pixels where the table would be seen beyond this incidence are table (deg)", InRangeAbove(0, 90));
  v->Visit("max_empty_fraction", &max_empty_fraction,
           "fail when more than this fraction of frames is empty", InRange(0, 1));
}

std::string SegmentOptions::Check() const { return CheckOptionRanges(*this); }

namespace {

// RANSAC on the points near the calibrated plane, constrained to planes within the allowed tilt of
// the calibrated normal: this is the "seeded" fit, so a large horizontal object face far from z = 0
// can never be taken for the table.
TablePlane FitTablePlane(const std::vector<Eigen::Vector3f>& seed_points, const SegmentOptions& o) {
  TablePlane plane;
  constexpr size_t kMinPoints = 200;
  if (seed_points.size() < kMinPoints) return plane;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(seed_points.size());
  for (const auto& p : seed_points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  // What pcl::SACSegmentation does for this model (RANSAC, then the inliers' least-squares plane and
  // its inliers), called directly: libpcl_segmentation costs every graspforge process 0.06 s to load.
  // random = false (the model; the RANSAC always): PCL's fixed seeds, so the fit is deterministic.
  using Model = pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>;
  const Model::Ptr model(new Model(cloud, /*random=*/false));
  model->setAxis(Eigen::Vector3f::UnitZ());
  model->setEpsAngle(o.plane_max_tilt_deg * M_PI / 180.0);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, o.plane_ransac_m);
  ransac.setMaxIterations(100);
  if (!ransac.computeModel()) return plane;
  pcl::Indices inliers;
  ransac.getInliers(inliers);
  Eigen::VectorXf coarse, refined;
  ransac.getModelCoefficients(coarse);
  model->optimizeModelCoefficients(inliers, coarse, refined);
  model->selectWithinDistance(refined, o.plane_ransac_m, inliers);
  if (inliers.size() < kMinPoints || refined.size() != 4) return plane;
  Eigen::Vector3d n(refined[0], refined[1], refined[2]);
  double d = refined[3];
  const double norm = n.norm();
  if (!(norm > 0) || !std::isfinite(d)) return plane;
  n /= norm;
  d /= norm;
  if (n.z() < 0) {
    n = -n;
    d = -d;
  }
  const double tilt_deg = std::acos(std::min(1.0, n.z())) * 180.0 / M_PI;
  if (tilt_deg > o.plane_max_tilt_deg || std::abs(d) > o.plane_search_m) return plane;
  plane.normal = n;
  plane.offset = d;
  plane.fitted = true;
  plane.inliers = inliers.size();
  return plane;
}

// The camera's pixels in the table frame, in float as the per-pixel loops run.
struct TableView {
  Eigen::Matrix3f R_table_cam;
  Eigen::Vector3f t_table_cam;
  float fx, fy, cx, cy;
  float scale;  ///< metres per depth unit

  TableView(const CaptureCamera& camera, double depth_scale)
      : R_table_cam(camera.T_table_cam.linear().cast<float>()),
        t_table_cam(camera.T_table_cam.translation().cast<float>()),
        fx(static_cast<float>(camera.intrinsics.fx)),
        fy(static_cast<float>(camera.intrinsics.fy)),
        cx(static_cast<float>(camera.intrinsics.cx)),
        cy(static_cast<float>(camera.intrinsics.cy)),
        scale(static_cast<float>(depth_scale)) {}
  /// The point at depth z (m) on pixel (u, v).
  Eigen::Vector3f Point(int u, int v, float z) const {
    return Eigen::Vector3f(R_table_cam * Eigen::Vector3f((u - cx) / fx * z, (v - cy) / fy * z, z) + t_table_cam);
  }
  /// The direction of pixel (u, v), scaled to unit camera depth.
  Eigen::Vector3f Ray(int u, int v) const { return R_table_cam * Eigen::Vector3f((u - cx) / fx, (v - cy) / fy, 1.f); }
};

// Every 4th pixel each way: table candidates near the calibrated plane. A few thousand points pin a
// plane down; more only slow RANSAC.
std::vector<Eigen::Vector3f> TableSeedPoints(const cv::Mat& depth, const TableView& view, const SegmentOptions& o) {
  std::vector<Eigen::Vector3f> seed;
  const float search = static_cast<float>(o.plane_search_m);
  const float seed_r2 = static_cast<float>(std::pow(3.0 * o.workspace_radius_m, 2));
  for (int v = 0; v < depth.rows; v += 4) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; u += 4) {
      if (row[u] == 0) continue;
      const Eigen::Vector3f p = view.Point(u, v, row[u] * view.scale);
      if (std::abs(p.z()) < search && p.x() * p.x() + p.y() * p.y() < seed_r2) seed.push_back(p);
    }
  }
  constexpr size_t kMaxSeed = 6000;
  if (seed.size() > kMaxSeed) {
    const size_t stride = (seed.size() + kMaxSeed - 1) / kMaxSeed;
    size_t k = 0;
    for (size_t i = 0; i < seed.size(); i += stride) seed[k++] = seed[i];
    seed.resize(k);
  }
  return seed;
}

// The pixels above the fitted plane inside the working volume: `core` clears the object margin,
// `grow` the lower margin of pixels that may join by growth; `box` bounds `core` (empty: none).
struct HeightMasks {
  cv::Mat core, grow;
  cv::Rect box;
};

HeightMasks ClassifyHeights(const cv::Mat& depth, const TableView& view, const TablePlane& plane, double fx,
                            const SegmentOptions& o) {
  const int W = depth.cols, H = depth.rows;
  const double noise_k = o.stereo_subpixel / (fx * o.stereo_baseline_m);
  const float r2_max = static_cast<float>(o.workspace_radius_m * o.workspace_radius_m);
  const Eigen::Vector3f n = plane.normal.cast<float>();
  const float d0 = static_cast<float>(plane.offset);
  const float hmax = static_cast<float>(o.workspace_height_m);
  HeightMasks out{cv::Mat(H, W, CV_8U, cv::Scalar(0)), cv::Mat(H, W, CV_8U, cv::Scalar(0)), {}};
  int u0 = W, v0 = H, u1 = -1, v1 = -1;
  for (int v = 0; v < H; ++v) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    uint8_t* c = out.core.ptr<uint8_t>(v);
    uint8_t* g = out.grow.ptr<uint8_t>(v);
    for (int u = 0; u < W; ++u) {
      if (row[u] == 0) continue;
      const float z = row[u] * view.scale;
      const Eigen::Vector3f p = view.Point(u, v, z);
      if (p.x() * p.x() + p.y() * p.y() > r2_max) continue;
      const float h = n.dot(p) + d0;
      if (h > hmax) continue;
      const double sigma = noise_k * z * z;
      if (h > std::max(o.grow_margin_m, o.grow_sigmas * sigma)) g[u] = 255;
      if (h > std::max(o.margin_m, o.noise_sigmas * sigma)) {
        c[u] = 255;
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
      }
    }
  }
  if (u1 >= 0) out.box = cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  return out;
}

// Keeps the object's component(s) of `core`: the largest and any of comparable size (a handle seen
// apart).
void KeepObjectComponents(const cv::Mat& core, const SegmentOptions& o, cv::Mat* m) {
  cv::Mat labels, stats, centroids;
  const int nc = cv::connectedComponentsWithStats(core, labels, stats, centroids, 8, CV_32S);
  int largest = 0;
  for (int k = 1; k < nc; ++k) largest = std::max(largest, stats.at<int>(k, cv::CC_STAT_AREA));
  const double keep_px = std::max<double>(o.min_component_px, o.min_component_fraction * largest);
  std::vector<uint8_t> keep(nc, 0);
  for (int k = 1; k < nc; ++k) keep[k] = stats.at<int>(k, cv::CC_STAT_AREA) >= keep_px ? 255 : 0;
  for (int v = 0; v < m->rows; ++v) {
    const int* l = labels.ptr<int>(v);
    uint8_t* mm = m->ptr<uint8_t>(v);
    for (int u = 0; u < m->cols; ++u) mm[u] = keep[l[u]];
  }
}

// Geodesic growth of `m` into `allowed`, one pixel (8-neighbourhood) per step.
void GrowInto(const cv::Mat& allowed, int steps, cv::Mat* m) {
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  for (int k = 0; k < steps; ++k) {
    cv::Mat dilated;
    cv::dilate(*m, dilated, kernel);
    cv::bitwise_and(dilated, allowed, dilated);
    cv::bitwise_or(*m, dilated, *m);
  }
}

// Enclosed holes without depth (grazing angles, specular spots) belong to the object; enclosed
// holes that show the table (through a handle) do not. The ROI border counts as the outside.
void FillEnclosedHoles(const cv::Mat& depth_r, const SegmentOptions& o, cv::Mat* m) {
  const int rw = m->cols, rh = m->rows;
  cv::Mat background;
  cv::bitwise_not(*m, background);
  cv::Mat hlabels, hstats, hcent;
  const int nh = cv::connectedComponentsWithStats(background, hlabels, hstats, hcent, 4, CV_32S);
  if (nh <= 2) return;
  std::vector<int> invalid(nh, 0);
  std::vector<uint8_t> border(nh, 0);
  for (int v = 0; v < rh; ++v) {
    const int* l = hlabels.ptr<int>(v);
    const uint16_t* d = depth_r.ptr<uint16_t>(v);
    for (int u = 0; u < rw; ++u) {
      if (l[u] == 0) continue;
      if (d[u] == 0) ++invalid[l[u]];
      if (u == 0 || v == 0 || u == rw - 1 || v == rh - 1) border[l[u]] = 1;
    }
  }
  std::vector<uint8_t> fill(nh, 0);
  bool any = false;
  for (int k = 1; k < nh; ++k) {
    const int area = hstats.at<int>(k, cv::CC_STAT_AREA);
    fill[k] = !border[k] && invalid[k] >= o.fill_hole_invalid_fraction * area;
    any = any || fill[k];
  }
  if (!any) return;
  for (int v = 0; v < rh; ++v) {
    const int* l = hlabels.ptr<int>(v);
    uint8_t* mm = m->ptr<uint8_t>(v);
    for (int u = 0; u < rw; ++u)
      if (fill[l[u]]) mm[u] = 255;
  }
}

// What the grazing fill needs of the frame: the full depth, the region, the table plane.
struct GrazingContext {
  const cv::Mat& depth;  ///< the whole frame
  double depth_scale;
  cv::Rect roi;
  const TableView& view;
  Eigen::Vector3f n;  ///< table plane normal (table frame)
  float d0;           ///< table plane offset
  double fB;          ///< focal length times stereo baseline (px m)
};

// Pixels (of the ROI) that may be a grazing face: no reading, and neither the stereo shadow nor the
// table's own grazing explains it.
cv::Mat GrazingCandidates(const GrazingContext& g, const SegmentOptions& o) {
  const float r2_max = static_cast<float>(o.workspace_radius_m * o.workspace_radius_m);
  const double cos_table = std::cos(o.table_grazing_deg * M_PI / 180.0);
  const Eigen::Vector3f& t = g.view.t_table_cam;
  const int W = g.depth.cols, rw = g.roi.width, rh = g.roi.height;
  cv::Mat cand(rh, rw, CV_8U, cv::Scalar(0));
  for (int v = 0; v < rh; ++v) {
    const uint16_t* full = g.depth.ptr<uint16_t>(v + g.roi.y);
    const uint16_t* d = full + g.roi.x;
    uint8_t* c = cand.ptr<uint8_t>(v);
    for (int u = 0; u < rw; ++u) {
      if (d[u] != 0) continue;
      const int uf = u + g.roi.x, vf = v + g.roi.y;
      const Eigen::Vector3f ray = g.view.Ray(uf, vf);
      const float denom = g.n.dot(ray);
      const float zt = denom < 0 ? -(g.n.dot(t) + g.d0) / denom : -1.f;  // table depth along this pixel
      // Only where the table would be seen: a grazing face in front of nothing cannot be told
      // from nothing.
      if (!(zt > 0)) continue;
      const Eigen::Vector3f p = t + zt * ray;
      if (p.x() * p.x() + p.y() * p.y() > r2_max) continue;
      if (std::abs(denom) / ray.norm() < cos_table) continue;  // table at grazing: its own dropout
      // Stereo shadow: a closer reading to the right lands at or left of this table point in the
      // right image.
      const double xr = uf - g.fB / zt;
      bool shadow = false;
      const int reach = static_cast<int>(std::ceil(g.fB / 0.1));
      for (int q = uf + 1; q < std::min(W, uf + reach) && !shadow; ++q) {
        if (full[q] == 0) continue;
        const double zq = full[q] * g.depth_scale;
        shadow = zq < zt && q - g.fB / zq <= xr + 0.5;
      }
      if (shadow) continue;
      c[u] = 255;
    }
  }
  return cand;
}

// Left of the object the stereo shadow and a grazing face both read nothing. Along a row, the
// shadow cast by the object's edge pixel q on the table is fB (1/z_q - 1/z_table) pixels wide:
// a run of missing readings longer than that is a grazing face first, then the face's shadow.
void FillGrazingRuns(const GrazingContext& g, const SegmentOptions& o, cv::Mat* m) {
  const Eigen::Vector3f& t = g.view.t_table_cam;
  for (int v = 0; v < m->rows; ++v) {
    const uint16_t* d = g.depth.ptr<uint16_t>(v + g.roi.y) + g.roi.x;
    uint8_t* mm = m->ptr<uint8_t>(v);
    for (int u = 1; u < m->cols; ++u) {
      if (!mm[u] || mm[u - 1] || d[u] == 0 || d[u - 1] != 0) continue;
      int end = u - 1;
      while (end > 0 && d[end - 1] == 0 && !mm[end - 1]) --end;
      if (end == 0) continue;  // the run leaves the region: no table seen beyond it
      const Eigen::Vector3f ray = g.view.Ray(end + g.roi.x, v + g.roi.y);
      const float denom = g.n.dot(ray);
      if (!(denom < 0)) continue;
      const double zt = -(g.n.dot(t) + g.d0) / denom;
      const double zq = d[u] * g.depth_scale;
      if (!(zt > zq)) continue;
      const double shadow_px = g.fB * (1.0 / zq - 1.0 / zt);
      const int face_px = static_cast<int>(std::floor((u - end) - shadow_px - 1.0));
      for (int k = 1; k <= std::min(face_px, o.grazing_fill_px); ++k) mm[u - k] = 255;
    }
  }
}

}  // namespace

FrameSegmentation SegmentDepth(const cv::Mat& depth, double depth_scale, const CaptureCamera& camera,
                               const SegmentOptions& o) {
  const int W = depth.cols, H = depth.rows;
  const TableView view(camera, depth_scale);
  const std::vector<Eigen::Vector3f> seed = TableSeedPoints(depth, view, o);
  FrameSegmentation out;
  out.plane = FitTablePlane(seed, o);
  if (!out.plane.fitted)
    out.warning = "table plane not confirmed (" + std::to_string(seed.size()) +
                  " points near it), used the calibrated plane";
  const HeightMasks heights = ClassifyHeights(depth, view, out.plane, camera.intrinsics.fx, o);
  cv::Mat mask(H, W, CV_8U, cv::Scalar(0));
  if (heights.box.empty()) {
    out.mask = mask;
    out.warning = "no object above the table: empty mask";
    return out;
  }
  // Everything below happens in the candidates' bounding box (plus room to grow).
  const int pad = std::max(o.grow_px, o.grazing_fill_px) + 2;
  const cv::Rect& b = heights.box;
  const cv::Rect roi = cv::Rect(b.x - pad, b.y - pad, b.width + 2 * pad, b.height + 2 * pad) & cv::Rect(0, 0, W, H);
  cv::Mat m = mask(roi);
  KeepObjectComponents(heights.core(roi), o, &m);
  // The object's lowest rows sit within the noise margin of the table, so they are recovered only
  // where they touch the object region.
  GrowInto(heights.grow(roi), o.grow_px, &m);
  FillEnclosedHoles(depth(roi), o, &m);
  if (o.grazing_fill_px > 0) {
    const GrazingContext g{depth,
                           depth_scale,
                           roi,
                           view,
                           out.plane.normal.cast<float>(),
                           static_cast<float>(out.plane.offset),
                           camera.intrinsics.fx * o.stereo_baseline_m};
    const cv::Mat cand = GrazingCandidates(g, o);
    FillGrazingRuns(g, o, &m);
    GrowInto(cand, o.grazing_fill_px, &m);
  }
  out.object_px = static_cast<size_t>(cv::countNonZero(mask));
  out.mask = mask;
  if (out.object_px == 0) out.warning = "no object above the table: empty mask";
  return out;
}

SegmentResult SegmentCapture(const fs::path& dir_or_file, const SegmentOptions& options, int threads,
                             const ProgressFn& progress) {
  if (auto why = options.Check(); !why.empty()) throw UsageError("segment options: " + why);
  Capture capture = ReadCapture(dir_or_file);
  const fs::path json_file = capture.dir / "capture.json";
  const size_t n = capture.frames.size();

  // Mask names follow the depth images'; fall back to frame numbers if those collide.
  std::vector<std::string> names(n);
  std::map<std::string, size_t> seen;
  bool collide = false;
  for (size_t i = 0; i < n; ++i) {
    names[i] = fs::path(capture.frames[i].depth).filename().replace_extension(".png").string();
    collide = collide || !seen.emplace(names[i], i).second;
  }
  if (collide) {
    for (size_t i = 0; i < n; ++i) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "frame_%04zu.png", i);
      names[i] = buf;
    }
  }

  StagingDir staging(capture.dir / "mask");
  std::vector<FrameSegmentation> results(n);
  std::atomic<size_t> done{0};
  ParallelFor(n, threads, [&](size_t i) {
    const CaptureFrame& f = capture.frames[i];
    // A frame with its own pose sees the table that pose implies (Capture::T_table_cam).
    CaptureCamera cam = capture.camera(f.camera);
    cam.T_table_cam = capture.T_table_cam(f);
    const fs::path depth_file = capture.path_of(f.depth);
    const cv::Mat depth = ReadDepthImage(depth_file, cam.intrinsics);
    CheckRgbMatchesDepth(capture, f, depth);
    FrameSegmentation seg = SegmentDepth(depth, capture.depth_scale, cam, options);
    WritePngStaged(staging.path() / names[i], seg.mask);
    seg.mask.release();
    if (!seg.warning.empty()) seg.warning = depth_file.string() + ": " + seg.warning;
    results[i] = std::move(seg);
    Report(progress, ++done, n, "segment");
  });

  SegmentResult r;
  r.frames = n;
  double px = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto& s = results[i];
    if (s.object_px == 0) ++r.empty_frames;
    if (s.plane.fitted) {
      ++r.fitted_planes;
      r.max_plane_correction_m = std::max(r.max_plane_correction_m, std::abs(s.plane.offset));
      r.max_plane_tilt_deg =
          std::max(r.max_plane_tilt_deg, std::acos(std::min(1.0, s.plane.normal.z())) * 180.0 / M_PI);
    }
    px += static_cast<double>(s.object_px);
    if (!s.warning.empty()) r.warnings.push_back(s.warning);
  }
  r.mean_object_px = n ? px / n : 0;
  if (static_cast<double>(r.empty_frames) > options.max_empty_fraction * static_cast<double>(n))
    throw InputError(json_file, std::to_string(r.empty_frames) + " of " + std::to_string(n) +
                                    " frames show no object above the table (empty masks)");

  staging.Commit();
  for (size_t i = 0; i < n; ++i) capture.frames[i].mask = "mask/" + names[i];
  WriteCapture(capture);
  return r;
}

}  // namespace gf
