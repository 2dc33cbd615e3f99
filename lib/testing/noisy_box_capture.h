// Test fixture shared by the segment, fuse and reconstruction tests: a tiny analytic turntable capture of
// axis-aligned boxes on a table, ray cast by hand, with D435-like axial noise and 1 mm quantisation.
// Independent of lib/render on purpose, so these stages are tested on captures they did not make.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/random.h"
#include "core/transform.h"
#include "io/capture.h"

namespace gf::testing {

struct SynthBox {
  Eigen::Vector3d lo, hi;  ///< object frame
};

struct SynthOptions {
  int width = 320, height = 240;
  double fx = 192, fy = 192;
  std::vector<double> elevations_deg{15, 40, 65};
  double distance_m = 0.5;
  int steps = 12;  ///< turntable steps over 360 deg
  double noise_fx = 384;  ///< noise as a D435 at 640x480 (fx 384), whatever the image size
  bool noise = true;
  uint64_t seed = 1;
  /// Error added to the calibration written to capture.json (the images use the true poses).
  double calib_offset_z_m = 0.0;
  double calib_tilt_deg = 0.0;
  double calib_offset_x_m = 0.0;
  int calib_camera = -1;  ///< the camera whose calibration is perturbed, -1 = all
};

inline double RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const SynthBox& b) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (b.lo[k] - o[k]) / d[k], c = (b.hi[k] - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

/// Unsigned distance from p to the surface of a box.
inline double BoxSurfaceDistance(const Eigen::Vector3d& p, const SynthBox& b) {
  const Eigen::Vector3d c = 0.5 * (b.lo + b.hi), h = 0.5 * (b.hi - b.lo);
  const Eigen::Vector3d q = (p - c).cwiseAbs() - h;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(0.0, q.maxCoeff());
  return std::abs(outside + inside);
}

/// Writes capture.json, depth/ and rgb/ PNGs and truth/mask/ into `dir`. Returns the capture as
/// written (with the perturbed calibration).
inline Capture WriteSyntheticCapture(const std::filesystem::path& dir, const std::vector<SynthBox>& boxes,
                                     const SynthOptions& o) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "depth");
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "truth" / "mask");
  Capture c;
  c.dir = dir;
  std::vector<Eigen::Isometry3d> true_poses;
  for (size_t k = 0; k < o.elevations_deg.size(); ++k) {
    const double e = o.elevations_deg[k] * M_PI / 180.0, az = 0.3 + 2.1 * k;
    const Eigen::Vector3d eye(o.distance_m * std::cos(e) * std::cos(az), o.distance_m * std::cos(e) * std::sin(az),
                              o.distance_m * std::sin(e));
    const Eigen::Isometry3d T_table_cam = LookAt(eye, {0, 0, 0.04}, Eigen::Vector3d::UnitZ());
    true_poses.push_back(T_table_cam);
    CaptureCamera cam;
    cam.id = "cam" + std::to_string(k);
    cam.intrinsics.width = o.width;
    cam.intrinsics.height = o.height;
    cam.intrinsics.fx = o.fx;
    cam.intrinsics.fy = o.fy;
    cam.intrinsics.cx = (o.width - 1) / 2.0;
    cam.intrinsics.cy = (o.height - 1) / 2.0;
    Eigen::Isometry3d err = Eigen::Isometry3d::Identity();
    err.linear() = Eigen::AngleAxisd(o.calib_tilt_deg * M_PI / 180.0, Eigen::Vector3d(1, 1, 0).normalized())
                       .toRotationMatrix();
    err.translation() = Eigen::Vector3d(o.calib_offset_x_m, 0, o.calib_offset_z_m);
    cam.T_table_cam = (o.calib_camera < 0 || o.calib_camera == static_cast<int>(k)) ? err * T_table_cam : T_table_cam;
    c.cameras.push_back(cam);
  }
  for (size_t k = 0; k < c.cameras.size(); ++k) {
    const auto& cam = c.cameras[k];
    for (int s = 0; s < o.steps; ++s) {
      const double deg = 360.0 * s / o.steps;
      char name[64];
      std::snprintf(name, sizeof(name), "%s_%03d.png", cam.id.c_str(), s);
      const Eigen::Isometry3d T_obj_cam = RotZ(-deg * M_PI / 180.0) * true_poses[k];
      cv::Mat depth(o.height, o.width, CV_16U, cv::Scalar(0)), truth(o.height, o.width, CV_8U, cv::Scalar(0));
      cv::Mat rgb(o.height, o.width, CV_8UC3, cv::Scalar(90, 120, 150));
      Rng rng(o.seed, {k, static_cast<uint64_t>(s)});
      for (int v = 0; v < o.height; ++v) {
        for (int u = 0; u < o.width; ++u) {
          const Eigen::Vector3d d_cam((u - cam.intrinsics.cx) / o.fx, (v - cam.intrinsics.cy) / o.fy, 1.0);
          const Eigen::Vector3d orig = T_obj_cam.translation(), dir = T_obj_cam.linear() * d_cam;
          double t_obj = std::numeric_limits<double>::infinity();
          for (const auto& b : boxes) t_obj = std::min(t_obj, RayBox(orig, dir, b));
          double t_table = dir.z() < 0 ? -orig.z() / dir.z() : std::numeric_limits<double>::infinity();
          const Eigen::Vector3d hit = orig + t_table * dir;
          if (hit.head<2>().norm() > 0.45) t_table = std::numeric_limits<double>::infinity();
          const double t = std::min(t_obj, t_table);  // d_cam has z = 1: t is the z depth
          if (!std::isfinite(t)) continue;
          if (t_obj <= t_table) truth.at<uint8_t>(v, u) = 255;
          double z = t;
          if (o.noise) z += rng.Normal() * z * z * 0.08 / (o.noise_fx * 0.05);
          depth.at<uint16_t>(v, u) = static_cast<uint16_t>(std::lround(z * 1000.0));
        }
      }
      WritePng(dir / "depth" / name, depth);
      WritePng(dir / "rgb" / name, rgb);
      WritePng(dir / "truth" / "mask" / name, truth);
      CaptureFrame f;
      f.camera = cam.id;
      f.turntable_deg = deg;
      f.depth = std::string("depth/") + name;
      f.rgb = std::string("rgb/") + name;
      c.frames.push_back(f);
    }
  }
  WriteCapture(c);
  return c;
}

/// Rewrites the capture in `dir` to `count` frames that cycle through its own (the same images named
/// again and again: real frames to read, at no cost in disk), for tests and benchmarks of long captures.
/// With `truth_masks`, every frame's mask is its truth mask, so fuse can run without segment.
inline void RepeatFrames(const std::filesystem::path& dir, size_t count, bool truth_masks = false) {
  Capture c = ReadCapture(dir);
  const std::vector<CaptureFrame> distinct = c.frames;
  c.frames.clear();
  for (size_t i = 0; i < count; ++i) {
    CaptureFrame f = distinct[i % distinct.size()];
    if (truth_masks) f.mask = "truth/mask/" + std::filesystem::path(f.depth).filename().string();
    c.frames.push_back(f);
  }
  WriteCapture(c);
}

inline double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat i, u;
  cv::bitwise_and(a, b, i);
  cv::bitwise_or(a, b, u);
  const int nu = cv::countNonZero(u);
  return nu == 0 ? 1.0 : static_cast<double>(cv::countNonZero(i)) / nu;
}

}  // namespace gf::testing
