// Object segmentation of turntable captures (the paper's method): every depth pixel is back-projected
// into the table frame, the table plane is confirmed by RANSAC seeded with the calibrated plane
// (z = 0 in the table frame), and what lies above the plane by a noise-aware margin and inside the
// turntable's working volume (an upright cylinder) is kept, restricted to the object's connected
// component(s). The result is one 8-bit mask per frame (255 = object).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "io/capture.h"  // also ReadImageSize, CheckRgbMatchesDepth

namespace gf {

struct SegmentOptions {
  /// Table points are looked for within this distance of the calibrated plane (m), > 0. Calibration
  /// error up to about this much is tolerated.
  double plane_search_m = 0.012;
  /// RANSAC inlier distance to the plane (m), > 0.
  double plane_ransac_m = 0.003;
  /// Largest tilt of the fitted plane against the calibrated one (degrees), in (0, 45].
  double plane_max_tilt_deg = 5.0;
  /// A pixel is object when it is higher above the fitted plane than
  /// max(margin_m, noise_sigmas * sigma(z)), sigma(z) = z^2 * stereo_subpixel / (fx * stereo_baseline_m)
  /// (the D435 axial noise model).
  double margin_m = 0.003;
  double noise_sigmas = 3.0;
  double stereo_subpixel = 0.08;
  double stereo_baseline_m = 0.05;
  /// The object region is then grown by up to grow_px pixels into pixels higher than
  /// max(grow_margin_m, grow_sigmas * sigma(z)), recovering its lowest rows near the table. >= 0.
  int grow_px = 4;
  double grow_margin_m = 0.0015;
  double grow_sigmas = 1.5;
  /// Working volume: an upright cylinder on the turntable axis (m), > 0.
  double workspace_radius_m = 0.2;
  double workspace_height_m = 0.45;
  /// Connected components (8-connected, in the image) smaller than this fraction of the largest or
  /// than min_component_px pixels are dropped.
  double min_component_fraction = 0.1;
  int min_component_px = 30;
  /// Holes inside the object region with no depth reading (grazing angles) are filled when at least
  /// this fraction of their pixels have no reading; holes showing the table (a handle) stay open.
  double fill_hole_invalid_fraction = 0.8;
  /// Faces seen at grazing incidence give no depth yet are object: the region is grown by up to
  /// grazing_fill_px pixels into pixels without a reading, except where the table seen there would be
  /// hidden from the right imager by the object (the stereo shadow, right imager at +x) or seen at more
  /// than table_grazing_deg incidence (the table's own dropouts). 0 turns it off.
  int grazing_fill_px = 20;
  double table_grazing_deg = 76.0;
  /// The capture fails when more than this fraction of frames come out empty, in [0, 1].
  double max_empty_fraction = 0.5;

  void Serialize(OptionsVisitor* v);
  /// Empty when valid, else the reason.
  std::string Check() const;
};

/// The table plane of one frame in the table frame: n . p + d = 0 with n pointing up.
struct TablePlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  bool fitted = false;  ///< false: too few table points, the calibrated plane was used
  size_t inliers = 0;
  double Height(const Eigen::Vector3d& p_table) const { return normal.dot(p_table) + offset; }
};

struct FrameSegmentation {
  cv::Mat mask;  ///< CV_8U, 255 = object
  TablePlane plane;
  size_t object_px = 0;
  std::string warning;  ///< non-empty for a frame that came out empty or used the calibrated plane
};

/// Segments one depth image (CV_16U, `depth_scale` metres per unit) of camera `camera`.
FrameSegmentation SegmentDepth(const cv::Mat& depth, double depth_scale, const CaptureCamera& camera,
                               const SegmentOptions& options);

struct SegmentResult {
  size_t frames = 0;
  size_t empty_frames = 0;
  size_t fitted_planes = 0;  ///< frames whose table plane RANSAC confirmed
  double mean_object_px = 0;
  double max_plane_correction_m = 0;  ///< largest |height of the table origin| of the fitted planes
  double max_plane_tilt_deg = 0;
  std::vector<std::string> warnings;  ///< one line per frame that needs attention, "<file>: <why>"
};

/// Segments every frame of the capture in `dir_or_file`, writes `<capture>/mask/<name>.png` (the
/// depth image's file name) and points frames[].mask at them in capture.json. Nothing is written
/// unless every frame was read and segmented: the mask folder is staged and moved into place, then
/// capture.json is rewritten atomically.
/// @throws InputError for a missing/unreadable image, images of the wrong size, a bad capture.json, or
/// when more than max_empty_fraction of the frames are empty.
SegmentResult SegmentCapture(const std::filesystem::path& dir_or_file, const SegmentOptions& options,
                             int threads = 0, const ProgressFn& progress = {});

}  // namespace gf
