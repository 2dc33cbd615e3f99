// The turntable capture format (DESIGN.md, docs/formats.md): capture/capture.json plus rgb/, depth/
// and mask/ PNGs. Readers validate everything a later stage relies on, so a bad capture fails at load
// with the file and the reason.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"

namespace gf {

struct CaptureCamera {
  std::string id;
  PinholeCamera intrinsics;
  Eigen::Isometry3d T_table_cam = Eigen::Isometry3d::Identity();
};

struct CaptureFrame {
  std::string camera;  ///< CaptureCamera::id
  double turntable_deg = 0;
  std::string rgb, depth, mask;  ///< paths relative to capture.json; mask may be empty
  /// The frame's own object pose (capture.json `T_cam_obj`), overriding the turntable formula: a
  /// capture that is not a turntable (a BOP scene) gives every frame one.
  std::optional<Eigen::Isometry3d> T_cam_obj;
};

struct Capture {
  std::filesystem::path dir;  ///< folder holding capture.json (not serialised)
  double depth_scale = 0.001;  ///< metres per depth unit
  Eigen::Isometry3d T_table_obj = Eigen::Isometry3d::Identity();
  std::vector<CaptureCamera> cameras;
  std::vector<CaptureFrame> frames;
  /// Keys this version does not interpret (rig description, truth...), kept on rewrite.
  nlohmann::json extra = nlohmann::json::object();

  const CaptureCamera& camera(const std::string& id) const;
  /// The frame's own T_cam_obj when it has one, else the turntable's
  /// inverse(T_table_cam) * Rz(theta) * T_table_obj (DESIGN.md). Every stage takes a frame's pose here.
  Eigen::Isometry3d T_cam_obj(const CaptureFrame& frame) const;
  /// Where the frame's camera sees the table from: its camera's T_table_cam, or for a frame with its
  /// own T_cam_obj the table that pose implies, Rz(theta) * T_table_obj * inverse(T_cam_obj) (the
  /// object resting on the table as T_table_obj places it). Segment's table plane and working volume.
  Eigen::Isometry3d T_table_cam(const CaptureFrame& frame) const;
  /// True when some frame carries its own T_cam_obj (not a turntable capture).
  bool has_frame_poses() const;
  std::filesystem::path path_of(const std::string& relative) const { return dir / relative; }
};

/// Reads `<dir>/capture.json` (or the file itself when given one). @throws InputError when missing,
/// malformed, with non-rigid or NaN camera or frame poses, bad intrinsics, unknown cameras in frames, or an
/// invalid depth_scale.
Capture ReadCapture(const std::filesystem::path& dir_or_file);

/// The JSON of `capture` (DESIGN.md layout).
nlohmann::json CaptureToJson(const Capture& capture);

/// Writes `<capture.dir>/capture.json` atomically.
void WriteCapture(const Capture& capture);

/// Reads a 16-bit depth PNG as CV_16U, checking its size against the camera. @throws InputError.
cv::Mat ReadDepthImage(const std::filesystem::path& file, const PinholeCamera& camera);
/// Reads an 8-bit mask (CV_8U, 255 = object) of the camera's size. @throws InputError.
cv::Mat ReadMaskImage(const std::filesystem::path& file, const PinholeCamera& camera);
/// Reads an 8-bit colour image (CV_8UC3, BGR) of the camera's size. @throws InputError.
cv::Mat ReadColorImage(const std::filesystem::path& file, const PinholeCamera& camera);

/// Reads an image file with OpenCV's `imread_flags`. A PNG is first checked whole (every chunk inside
/// the file, every CRC right, IEND present), so that a truncated or corrupt one is an InputError naming
/// the file ("unreadable <what> image: truncated PNG ...") instead of libpng's own "libpng error"
/// line on stderr. Bytes that are neither PNG nor JPEG, and an empty result, are InputErrors too.
/// @throws InputError.
cv::Mat ReadImageFile(const std::filesystem::path& file, int imread_flags, const std::string& what);

/// Writes a PNG atomically with EncodePngFast (io/png_writer.h): CV_8UC1, CV_8UC3 or CV_16UC1.
/// @throws Error for other pixel types or when the file cannot be written.
void WritePng(const std::filesystem::path& file, const cv::Mat& image);

/// Reads only the header of a PNG and returns its size; for other formats decodes the image.
/// @throws InputError when missing or unreadable.
cv::Size ReadImageSize(const std::filesystem::path& file);

/// Checks that a frame's RGB image (if it has one) is the size of its depth image, reading only the
/// RGB header. @throws InputError naming the RGB file.
void CheckRgbMatchesDepth(const Capture& capture, const CaptureFrame& frame, const cv::Mat& depth);

}  // namespace gf
