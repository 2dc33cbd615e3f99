#include "testing/synthetic_view.h"

#include <cmath>
#include <opencv2/core.hpp>

#include "core/random.h"
#include "core/transform.h"

namespace gf::testing {

// Point-splat z-buffer rendering of a densely sampled surface, depth in mm with Gaussian noise.
SyntheticView RenderSyntheticView(const TriMesh& mesh, const Eigen::MatrixX3d& dense_obj, double elevation_deg, double turntable_deg,
                double noise_m, uint64_t seed) {
  SyntheticView v;
  PinholeCamera cam;  // 640 x 480, f 384
  const double e = elevation_deg * M_PI / 180, dist = 0.5;
  const Eigen::Isometry3d T_table_cam =
      LookAt(Eigen::Vector3d(dist * std::cos(e), 0, dist * std::sin(e)), Eigen::Vector3d(0, 0, 0.05), Eigen::Vector3d::UnitZ());
  v.T_cam_table = T_table_cam.inverse();
  v.T_cam_obj = v.T_cam_table * RotZ(turntable_deg * M_PI / 180);
  cv::Mat z(cam.height, cam.width, CV_64F, cv::Scalar(1e9));
  std::vector<Eigen::Vector2i> px(dense_obj.rows());
  std::vector<double> pz(dense_obj.rows());
  for (Eigen::Index i = 0; i < dense_obj.rows(); ++i) {
    const Eigen::Vector3d p = v.T_cam_obj * Eigen::Vector3d(dense_obj.row(i).transpose());
    const Eigen::Vector2d uv = cam.Project(p);
    px[i] = {int(std::lround(uv.x())), int(std::lround(uv.y()))};
    pz[i] = p.z();
    if (!cam.Contains(uv)) continue;
    double& d = z.at<double>(px[i].y(), px[i].x());
    d = std::min(d, p.z());
  }
  // The table (a 0.4 m disc at z = 0) behind the object: depth readings outside the mask.
  const Eigen::Isometry3d T_table_cam_ = v.T_cam_table.inverse();
  for (int r = 0; r < cam.height; ++r)
    for (int c = 0; c < cam.width; ++c) {
      const Eigen::Vector3d d_table = T_table_cam_.linear() * Eigen::Vector3d((c - cam.cx) / cam.fx, (r - cam.cy) / cam.fy, 1);
      const Eigen::Vector3d o = T_table_cam_.translation();
      if (d_table.z() >= 0) continue;
      const double s = -o.z() / d_table.z();
      const Eigen::Vector3d hit = o + s * d_table;
      if (hit.head<2>().norm() > 0.2) continue;
      double& zz = z.at<double>(r, c);
      if (s < zz - 1e-4) zz = -s;  // negative marks the table
    }
  Rng rng(seed);
  v.image.camera = cam;
  v.image.depth_scale = 0.001;
  v.image.source = "synthetic";
  v.image.depth = cv::Mat(cam.height, cam.width, CV_16U, cv::Scalar(0));
  v.image.mask = cv::Mat(cam.height, cam.width, CV_8U, cv::Scalar(0));
  v.image.gray = cv::Mat(cam.height, cam.width, CV_8U, cv::Scalar(128));
  for (int r = 0; r < cam.height; ++r)
    for (int c = 0; c < cam.width; ++c) {
      const double d = z.at<double>(r, c);
      if (d > 1e8) continue;
      v.image.depth.at<uint16_t>(r, c) = uint16_t(std::lround((std::abs(d) + rng.Normal(0, noise_m)) * 1000));
      if (d > 0) v.image.mask.at<uint8_t>(r, c) = 255;
    }
  int seen = 0;
  for (Eigen::Index i = 0; i < dense_obj.rows(); ++i) {
    if (px[i].x() < 0 || px[i].y() < 0 || px[i].x() >= cam.width || px[i].y() >= cam.height) continue;
    const double zz = z.at<double>(px[i].y(), px[i].x());
    if (zz > 0 && pz[i] <= zz + 0.002) ++seen;
  }
  v.visible_fraction = double(seen) / double(dense_obj.rows());
  return v;
}

}  // namespace gf::testing
