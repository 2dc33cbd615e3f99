#include "io/crop.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "io/capture.h"

namespace fs = std::filesystem;

namespace gf {

CropSource ReadCropSource(const fs::path& rgb, const fs::path& depth, const fs::path& mask, const PinholeCamera& K) {
  CropSource s;
  const cv::Mat colour = ReadColorImage(rgb, K);
  s.depth = ReadDepthImage(depth, K);
  s.mask = ReadMaskImage(mask, K);
  cv::threshold(s.mask, s.mask, 127, 255, cv::THRESH_BINARY);
  std::vector<cv::Point> nz;
  cv::findNonZero(s.mask, nz);
  if (nz.empty()) throw InputError(mask, "empty mask: the object is not in this view");
  cv::convexHull(nz, s.hull);
  cv::cvtColor(colour, s.gray, cv::COLOR_BGR2GRAY);
  return s;
}

bool FrameCrop(const std::vector<cv::Point>& hull_source, const PinholeCamera& source,
               const Eigen::Matrix3d& R_sample_source, const CropOptions& o, double scale,
               const Eigen::Vector2d& shift, SampleView* out) {
  SampleView view;
  view.R_sample_source = R_sample_source;
  // The object's extent in the rotated camera's normalised image plane; a homography maps the
  // convex hull of the mask onto the convex hull of the re-rendered mask, so its corners suffice.
  std::vector<Eigen::Vector2d> n;
  n.reserve(hull_source.size());
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& p : hull_source) {
    const Eigen::Vector3d q = R_sample_source * source.Backproject(p.x, p.y, 1.0);
    if (q.z() < 1e-3) return false;
    const Eigen::Vector2d x(q.x() / q.z(), q.y() / q.z());
    xmin = std::min(xmin, x.x()), xmax = std::max(xmax, x.x());
    ymin = std::min(ymin, x.y()), ymax = std::max(ymax, x.y());
    n.push_back(x);
  }
  const double S = o.size;
  // Half a source pixel on each side: the hull runs through pixel centres.
  const double pad = 0.5 / std::min(source.fx, source.fy);
  const double extent = std::max(xmax - xmin, ymax - ymin) + 2 * pad;
  const double side = extent * (1.0 + o.margin) / scale;
  PinholeCamera& cam = view.camera;
  cam.width = cam.height = o.size;
  cam.fx = cam.fy = S / side;
  cam.cx = 0.5 * (S - 1) + shift.x() * S - cam.fx * 0.5 * (xmin + xmax);
  cam.cy = 0.5 * (S - 1) + shift.y() * S - cam.fy * 0.5 * (ymin + ymax);
  for (const auto& x : n) {
    const double u = cam.fx * x.x() + cam.cx, v = cam.fy * x.y() + cam.cy;
    if (u < 0 || v < 0 || u > S - 1 || v > S - 1) return false;
  }
  *out = view;
  return true;
}

void RenderSampleImages(const cv::Mat& gray, const cv::Mat& depth, const cv::Mat& mask,
                        const PinholeCamera& source, double depth_scale_in, const SampleView& view,
                        double depth_scale_out, double depth_discontinuity_m, cv::Mat* gray_out,
                        cv::Mat* depth_out, cv::Mat* mask_out) {
  const PinholeCamera& cam = view.camera;
  const Eigen::Matrix3d& R_sample_source = view.R_sample_source;
  // Sample pixel -> source pixel: a pure rotation about the optical centre maps rays to rays.
  const Eigen::Matrix3d H_source_sample = source.K() * R_sample_source.transpose() * cam.K().inverse();
  cv::Mat Hcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H_source_sample(r, c);
  cv::warpPerspective(gray, *gray_out, Hcv, cv::Size(cam.width, cam.height),
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
  *depth_out = cv::Mat::zeros(cam.height, cam.width, CV_16U);
  *mask_out = cv::Mat::zeros(cam.height, cam.width, CV_8U);
  const int W = source.width, Hs = source.height;
  const double disc_units = depth_discontinuity_m / depth_scale_in;
  const double r20 = R_sample_source(2, 0), r21 = R_sample_source(2, 1), r22 = R_sample_source(2, 2);
  const double ifx = 1.0 / source.fx, ify = 1.0 / source.fy;
  const double to_out = depth_scale_in / depth_scale_out;
  auto tap = [&](int x, int y) -> double {
    if (x < 0 || y < 0 || x >= W || y >= Hs) return 0;
    if (!mask.ptr<uint8_t>(y)[x]) return 0;
    return depth.ptr<uint16_t>(y)[x];
  };
  for (int v = 0; v < cam.height; ++v) {
    uint16_t* drow = depth_out->ptr<uint16_t>(v);
    uint8_t* mrow = mask_out->ptr<uint8_t>(v);
    uint8_t* grow = gray_out->ptr<uint8_t>(v);
    const Eigen::Vector3d row0 = H_source_sample * Eigen::Vector3d(0, v, 1.0);
    const Eigen::Vector3d du = H_source_sample.col(0);
    for (int u = 0; u < cam.width; ++u) {
      const double sx = row0.x() + u * du.x(), sy = row0.y() + u * du.y(), sz = row0.z() + u * du.z();
      if (sz <= 0) {
        grow[u] = 0;
        continue;
      }
      const double inv = 1.0 / sz;
      const double us = sx * inv, vs = sy * inv;
      if (!(us > -1 && vs > -1 && us < W && vs < Hs)) {  // also rejects NaN
        grow[u] = 0;
        continue;
      }
      const int x0 = static_cast<int>(us + 1) - 1, y0 = static_cast<int>(vs + 1) - 1;  // floor, us > -1
      const double ax = us - x0, ay = vs - y0;
      const int iu = ax < 0.5 ? x0 : x0 + 1, iv = ay < 0.5 ? y0 : y0 + 1;
      if (iu < 0 || iv < 0 || iu >= W || iv >= Hs || !mask.ptr<uint8_t>(iv)[iu]) {
        grow[u] = 0;
        continue;
      }
      mrow[u] = 255;
      const double d00 = tap(x0, y0), d10 = tap(x0 + 1, y0), d01 = tap(x0, y0 + 1), d11 = tap(x0 + 1, y0 + 1);
      double z;
      const double lo = std::min(std::min(d00, d10), std::min(d01, d11));
      const double hi = std::max(std::max(d00, d10), std::max(d01, d11));
      if (lo > 0 && hi - lo <= disc_units) {
        z = (1 - ay) * ((1 - ax) * d00 + ax * d10) + ay * ((1 - ax) * d01 + ax * d11);
      } else {
        // At a depth step keep the nearest tap: never invent a point between two surfaces.
        z = depth.ptr<uint16_t>(iv)[iu];
        if (z <= 0) continue;
      }
      // The source point on this pixel's ray, rotated into the sample camera: its new depth.
      const double zs = z * (r20 * (us - source.cx) * ifx + r21 * (vs - source.cy) * ify + r22) * to_out;
      if (zs <= 0) continue;
      drow[u] = static_cast<uint16_t>(std::clamp(zs + 0.5, 1.0, 65535.0));  // zs > 0: truncation rounds
    }
  }
}

TrainingCrop MakeTrainingCrop(const CropSource& source, const PinholeCamera& camera, double depth_scale_in,
                              const CropOptions& o, const fs::path& source_file) {
  TrainingCrop crop;
  if (!FrameCrop(source.hull, camera, Eigen::Matrix3d::Identity(), o, 1.0, Eigen::Vector2d::Zero(), &crop.view))
    throw InputError(source_file, "the object does not fit the crop");
  RenderSampleImages(source.gray, source.depth, source.mask, camera, depth_scale_in, crop.view, o.depth_scale,
                     o.depth_discontinuity_m, &crop.gray, &crop.depth, &crop.mask);
  return crop;
}

}  // namespace gf
