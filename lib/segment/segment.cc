#include "segment/segment.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"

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
  pcl::SACSegmentation<pcl::PointXYZ> sac;  // fixed internal seed: deterministic
  sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setAxis(Eigen::Vector3f::UnitZ());
  sac.setEpsAngle(o.plane_max_tilt_deg * M_PI / 180.0);
  sac.setDistanceThreshold(o.plane_ransac_m);
  sac.setMaxIterations(100);
  sac.setOptimizeCoefficients(true);
  sac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeffs;
  sac.segment(inliers, coeffs);
  if (inliers.indices.size() < kMinPoints || coeffs.values.size() != 4) return plane;
  Eigen::Vector3d n(coeffs.values[0], coeffs.values[1], coeffs.values[2]);
  double d = coeffs.values[3];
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
  plane.inliers = inliers.indices.size();
  return plane;
}

}  // namespace

FrameSegmentation SegmentDepth(const cv::Mat& depth, double depth_scale, const CaptureCamera& camera,
                               const SegmentOptions& o) {
  const PinholeCamera& K = camera.intrinsics;
  const int W = depth.cols, H = depth.rows;
  const Eigen::Matrix3f R = camera.T_table_cam.linear().cast<float>();
  const Eigen::Vector3f t = camera.T_table_cam.translation().cast<float>();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const float scale = static_cast<float>(depth_scale);
  auto to_table = [&](int u, int v, float z) {
    return Eigen::Vector3f(R * Eigen::Vector3f((u - cx) / fx * z, (v - cy) / fy * z, z) + t);
  };

  // Pass 1, every 4th pixel each way: table candidates near the calibrated plane. A few thousand
  // points pin a plane down; more only slow RANSAC.
  std::vector<Eigen::Vector3f> seed;
  const float search = static_cast<float>(o.plane_search_m);
  const float seed_r2 = static_cast<float>(std::pow(3.0 * o.workspace_radius_m, 2));
  for (int v = 0; v < H; v += 4) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < W; u += 4) {
      if (row[u] == 0) continue;
      const Eigen::Vector3f p = to_table(u, v, row[u] * scale);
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

  FrameSegmentation out;
  out.plane = FitTablePlane(seed, o);
  if (!out.plane.fitted)
    out.warning = "table plane not confirmed (" + std::to_string(seed.size()) +
                  " points near it), used the calibrated plane";

  // Pass 2: height above the fitted plane, inside the working volume.
  const double noise_k = o.stereo_subpixel / (K.fx * o.stereo_baseline_m);
  const float r2_max = static_cast<float>(o.workspace_radius_m * o.workspace_radius_m);
  const Eigen::Vector3f n = out.plane.normal.cast<float>();
  const float d0 = static_cast<float>(out.plane.offset);
  const float hmax = static_cast<float>(o.workspace_height_m);
  cv::Mat core(H, W, CV_8U, cv::Scalar(0)), grow(H, W, CV_8U, cv::Scalar(0));
  int u0 = W, v0 = H, u1 = -1, v1 = -1;
  for (int v = 0; v < H; ++v) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    uint8_t* c = core.ptr<uint8_t>(v);
    uint8_t* g = grow.ptr<uint8_t>(v);
    for (int u = 0; u < W; ++u) {
      if (row[u] == 0) continue;
      const float z = row[u] * scale;
      const Eigen::Vector3f p = to_table(u, v, z);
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
  cv::Mat mask(H, W, CV_8U, cv::Scalar(0));
  if (u1 < 0) {
    out.mask = mask;
    out.warning = "no object above the table: empty mask";
    return out;
  }
  // Everything below happens in the candidates' bounding box (plus room to grow).
  const int pad = std::max(o.grow_px, o.grazing_fill_px) + 2;
  const cv::Rect roi = cv::Rect(u0 - pad, v0 - pad, u1 - u0 + 1 + 2 * pad, v1 - v0 + 1 + 2 * pad) & cv::Rect(0, 0, W, H);
  const cv::Mat core_r = core(roi), grow_r = grow(roi), depth_r = depth(roi);
  cv::Mat m = mask(roi);
  const int rw = roi.width, rh = roi.height;

  // Keep the object's component(s): the largest and any of comparable size (a handle seen apart).
  cv::Mat labels, stats, centroids;
  const int nc = cv::connectedComponentsWithStats(core_r, labels, stats, centroids, 8, CV_32S);
  int largest = 0;
  for (int k = 1; k < nc; ++k) largest = std::max(largest, stats.at<int>(k, cv::CC_STAT_AREA));
  const double keep_px = std::max<double>(o.min_component_px, o.min_component_fraction * largest);
  std::vector<uint8_t> keep(nc, 0);
  for (int k = 1; k < nc; ++k) keep[k] = stats.at<int>(k, cv::CC_STAT_AREA) >= keep_px ? 255 : 0;
  for (int v = 0; v < rh; ++v) {
    const int* l = labels.ptr<int>(v);
    uint8_t* mm = m.ptr<uint8_t>(v);
    for (int u = 0; u < rw; ++u) mm[u] = keep[l[u]];
  }

  // Geodesic growth: the object's lowest rows sit within the noise margin of the table, so they are
  // recovered only where they touch the object region.
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  for (int k = 0; k < o.grow_px; ++k) {
    cv::Mat dilated;
    cv::dilate(m, dilated, kernel);
    cv::bitwise_and(dilated, grow_r, dilated);
    cv::bitwise_or(m, dilated, m);
  }

  // Enclosed holes without depth (grazing angles, specular spots) belong to the object; enclosed
  // holes that show the table (through a handle) do not. The ROI border counts as the outside.
  cv::Mat background;
  cv::bitwise_not(m, background);
  cv::Mat hlabels, hstats, hcent;
  const int nh = cv::connectedComponentsWithStats(background, hlabels, hstats, hcent, 4, CV_32S);
  if (nh > 2) {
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
    if (any) {
      for (int v = 0; v < rh; ++v) {
        const int* l = hlabels.ptr<int>(v);
        uint8_t* mm = m.ptr<uint8_t>(v);
        for (int u = 0; u < rw; ++u)
          if (fill[l[u]]) mm[u] = 255;
      }
    }
  }

  if (o.grazing_fill_px > 0) {
    // Candidates: no reading, and neither the stereo shadow nor the table's own grazing explains it.
    const double fB = K.fx * o.stereo_baseline_m;
    const double cos_table = std::cos(o.table_grazing_deg * M_PI / 180.0);
    const Eigen::Vector3f t_n = n;  // plane normal (table frame)
    cv::Mat cand(rh, rw, CV_8U, cv::Scalar(0));
    for (int v = 0; v < rh; ++v) {
      const uint16_t* d = depth_r.ptr<uint16_t>(v);
      const uint16_t* full = depth.ptr<uint16_t>(v + roi.y);
      uint8_t* c = cand.ptr<uint8_t>(v);
      for (int u = 0; u < rw; ++u) {
        if (d[u] != 0) continue;
        const int uf = u + roi.x, vf = v + roi.y;
        const Eigen::Vector3f ray = R * Eigen::Vector3f((uf - cx) / fx, (vf - cy) / fy, 1.f);
        const float denom = t_n.dot(ray);
        const float zt = denom < 0 ? -(t_n.dot(t) + d0) / denom : -1.f;  // table depth along this pixel
        // Only where the table would be seen: a grazing face in front of nothing cannot be told
        // from nothing.
        if (!(zt > 0)) continue;
        {
          const Eigen::Vector3f p = t + zt * ray;
          if (p.x() * p.x() + p.y() * p.y() > r2_max) continue;
          if (std::abs(denom) / ray.norm() < cos_table) continue;  // table at grazing: its own dropout
          // Stereo shadow: a closer reading to the right lands at or left of this table point in the
          // right image.
          const double xr = uf - fB / zt;
          bool shadow = false;
          const int reach = static_cast<int>(std::ceil(fB / 0.1));
          for (int q = uf + 1; q < std::min(W, uf + reach) && !shadow; ++q) {
            if (full[q] == 0) continue;
            const double zq = full[q] * depth_scale;
            shadow = zq < zt && q - fB / zq <= xr + 0.5;
          }
          if (shadow) continue;
        }
        c[u] = 255;
      }
    }
    // Left of the object the stereo shadow and a grazing face both read nothing. Along a row, the
    // shadow cast by the object's edge pixel q on the table is fB (1/z_q - 1/z_table) pixels wide:
    // a run of missing readings longer than that is a grazing face first, then the face's shadow.
    for (int v = 0; v < rh; ++v) {
      const uint16_t* d = depth_r.ptr<uint16_t>(v);
      uint8_t* mm = m.ptr<uint8_t>(v);
      for (int u = 1; u < rw; ++u) {
        if (!mm[u] || mm[u - 1] || d[u] == 0 || d[u - 1] != 0) continue;
        int end = u - 1;
        while (end > 0 && d[end - 1] == 0 && !mm[end - 1]) --end;
        if (end == 0) continue;  // the run leaves the region: no table seen beyond it
        const int uf = end + roi.x, vf = v + roi.y;
        const Eigen::Vector3f ray = R * Eigen::Vector3f((uf - cx) / fx, (vf - cy) / fy, 1.f);
        const float denom = t_n.dot(ray);
        if (!(denom < 0)) continue;
        const double zt = -(t_n.dot(t) + d0) / denom;
        const double zq = d[u] * depth_scale;
        if (!(zt > zq)) continue;
        const double shadow_px = fB * (1.0 / zq - 1.0 / zt);
        const int face_px = static_cast<int>(std::floor((u - end) - shadow_px - 1.0));
        for (int k = 1; k <= std::min(face_px, o.grazing_fill_px); ++k) mm[u - k] = 255;
      }
    }
    for (int k = 0; k < o.grazing_fill_px; ++k) {
      cv::Mat dilated;
      cv::dilate(m, dilated, kernel);
      cv::bitwise_and(dilated, cand, dilated);
      cv::bitwise_or(m, dilated, m);
    }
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
    const CaptureCamera& cam = capture.camera(f.camera);
    const fs::path depth_file = capture.path_of(f.depth);
    const cv::Mat depth = ReadDepthImage(depth_file, cam.intrinsics);
    CheckRgbMatchesDepth(capture, f, depth);
    FrameSegmentation seg = SegmentDepth(depth, capture.depth_scale, cam, options);
    WritePng(staging.path() / names[i], seg.mask);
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
