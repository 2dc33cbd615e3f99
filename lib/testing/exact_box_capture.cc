#include "testing/exact_box_capture.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/mesh_io.h"
#include "testing/meshes.h"

namespace fs = std::filesystem;

namespace gf::testing {

ExemplarFile SyntheticBoxExemplar(const SyntheticCaptureSpec& spec, const Eigen::Vector2d& offset_xy_m) {
  ExemplarFile e;
  e.rule = "box";
  e.object = spec.object;
  e.gripper = "robotiq_2f85";
  e.grasp.width_m = spec.size_m.x();
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(1) = Eigen::Vector3d::UnitX();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  e.grasp.T_obj_grasp =
      NearestRigid(R, Eigen::Vector3d(offset_xy_m.x(), offset_xy_m.y(), spec.size_m.z() - 0.015));
  return e;
}

void WriteSyntheticCapture(const fs::path& dir, const SyntheticCaptureSpec& spec) {
  Capture c;
  c.dir = dir;
  c.extra["object"] = spec.object;
  PinholeCamera K;
  K.width = spec.width;
  K.height = spec.height;
  K.fx = K.fy = spec.fx;
  K.cx = 0.5 * (spec.width - 1);
  K.cy = 0.5 * (spec.height - 1);
  const Eigen::Vector3d target(0, 0, 0.5 * spec.size_m.z());
  for (size_t i = 0; i < spec.elevations_deg.size(); ++i) {
    const double el = spec.elevations_deg[i] * M_PI / 180.0;
    CaptureCamera cam;
    cam.id = "cam" + std::to_string(i);
    cam.intrinsics = K;
    cam.T_table_cam = LookAt(target + spec.distance_m * Eigen::Vector3d(std::cos(el), 0, std::sin(el)),
                             target + spec.look_at_offset_m, Eigen::Vector3d::UnitZ());
    c.cameras.push_back(cam);
  }
  for (const char* d : {"rgb", "depth", "mask", "truth/mask"}) fs::create_directories(dir / d);
  const Eigen::Vector3d lo(-0.5 * spec.size_m.x(), -0.5 * spec.size_m.y(), 0);
  const Eigen::Vector3d hi(0.5 * spec.size_m.x(), 0.5 * spec.size_m.y(), spec.size_m.z());
  for (const auto& cam : c.cameras) {
    for (int s = 0; s < spec.steps; ++s) {
      CaptureFrame f;
      f.camera = cam.id;
      f.turntable_deg = 360.0 * s / spec.steps;
      char name[64];
      std::snprintf(name, sizeof name, "%s_%03d.png", cam.id.c_str(), s);
      f.rgb = std::string("rgb/") + name;
      f.depth = std::string("depth/") + name;
      f.mask = std::string("mask/") + name;
      c.frames.push_back(f);
      const Eigen::Isometry3d T_obj_cam = c.T_cam_obj(f).inverse();
      cv::Mat rgb(K.height, K.width, CV_8UC3), depth(K.height, K.width, CV_16U), mask(K.height, K.width, CV_8U);
      const Eigen::Vector3d o = T_obj_cam.translation();
      for (int v = 0; v < K.height; ++v)
        for (int u = 0; u < K.width; ++u) {
          const Eigen::Vector3d d_cam((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);  // z = 1: t is the depth
          const Eigen::Vector3d d = T_obj_cam.linear() * d_cam;
          double tn = 0, tf = 1e300;
          int axis = -1;
          for (int a = 0; a < 3; ++a) {
            if (std::abs(d[a]) < 1e-12) {
              if (o[a] < lo[a] || o[a] > hi[a]) tf = -1;
              continue;
            }
            double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
            if (t0 > t1) std::swap(t0, t1);
            if (t0 > tn) tn = t0, axis = a;
            tf = std::min(tf, t1);
          }
          cv::Vec3b colour(60, 70, 80);
          uint16_t z = 0;
          uint8_t m = 0;
          if (tn <= tf && axis >= 0) {
            const Eigen::Vector3d p = o + tn * d;
            const int checker = (static_cast<int>(std::floor(p.x() / 0.01)) + static_cast<int>(std::floor(p.y() / 0.01)) +
                                 static_cast<int>(std::floor(p.z() / 0.01))) & 1;
            const int shade = 40 * axis;
            colour = checker ? cv::Vec3b(200 - shade, 180, 160) : cv::Vec3b(100, 120 - shade / 2, 140 + shade / 2);
            z = static_cast<uint16_t>(std::lround(tn * 1000.0));
            m = 255;
          } else if (d.z() < -1e-9) {
            const double t = -o.z() / d.z();  // the table, seen around the box
            const Eigen::Vector3d p = o + t * d;
            if (p.head<2>().norm() < 0.3) z = static_cast<uint16_t>(std::min(65535L, std::lround(t * 1000.0)));
          }
          rgb.at<cv::Vec3b>(v, u) = colour;
          depth.at<uint16_t>(v, u) = z;
          mask.at<uint8_t>(v, u) = m;
        }
      if (!cv::imwrite((dir / f.rgb).string(), rgb) || !cv::imwrite((dir / f.depth).string(), depth) ||
          !cv::imwrite((dir / f.mask).string(), mask) || !cv::imwrite((dir / "truth/mask" / name).string(), mask))
        throw Error((dir / f.rgb).string() + ": cannot write");
    }
  }
  WriteCapture(c);
  SaveMesh(dir / "truth/mesh.ply", MakeBox(spec.size_m));
}

}  // namespace gf::testing
