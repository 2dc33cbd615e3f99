// Pinhole camera in OpenCV convention: +x right, +y down, +z forward; pixel centres at integer
// coordinates (u = fx * x / z + cx).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace gf {

struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 384.0;  ///< focal lengths in pixels
  double fy = 384.0;
  double cx = 319.5;  ///< principal point in pixels
  double cy = 239.5;

  /// Pixel coordinates of a camera-frame point (z > 0 assumed).
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const {
    return {fx * p_cam.x() / p_cam.z() + cx, fy * p_cam.y() / p_cam.z() + cy};
  }
  /// The camera-frame point at depth `z` (metres along +z) seen at pixel (u, v).
  Eigen::Vector3d Backproject(double u, double v, double z) const {
    return {(u - cx) / fx * z, (v - cy) / fy * z, z};
  }
  /// Unit ray direction through pixel (u, v).
  Eigen::Vector3d Ray(double u, double v) const {
    return Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
  }
  bool Contains(const Eigen::Vector2d& uv) const {
    return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < width - 0.5 && uv.y() < height - 0.5;
  }
  /// The pixel (column, row) whose centre is nearest the image of `p_cam`; none when the point is
  /// behind the camera or images outside the frame.
  std::optional<Eigen::Vector2i> Pixel(const Eigen::Vector3d& p_cam) const {
    if (!(p_cam.z() > 0)) return std::nullopt;
    const Eigen::Vector2d uv = Project(p_cam);
    if (!Contains(uv)) return std::nullopt;
    // lround(-0.5) is -1: clamp the half-pixel border onto the image.
    return Eigen::Vector2i(std::clamp(int(std::lround(uv.x())), 0, width - 1),
                           std::clamp(int(std::lround(uv.y())), 0, height - 1));
  }
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  /// Empty when valid, else the reason (non-positive size or focal length, non-finite values).
  std::string Check() const;
};

/// {"fx","fy","cx","cy","width","height"} (the DESIGN.md intrinsics layout).
nlohmann::json CameraToJson(const PinholeCamera& camera);
/// @throws ValueError on missing keys or an invalid camera.
PinholeCamera CameraFromJson(const nlohmann::json& j);

}  // namespace gf
