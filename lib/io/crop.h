// The networks' input crop of one camera frame, shared by the labels stage (which writes it as each
// frame's unaugmented sample, and its augmented views) and `infer --raw` (which builds the same crop
// from a robot's raw masked frame): one implementation, so that a raw frame reaches the networks
// exactly as its label did.
//
// A sample is the view of a virtual pinhole camera that shares the source camera's optical centre: a
// rotation R_sample_source and a square crop's intrinsics. Re-rendering it is exact (no parallax): each
// sample pixel's ray is one source ray through H = K_source · R⁻¹ · K_sample⁻¹; gray goes through that
// homography, depth is re-projected point by point (the source point's z in the rotated camera).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera.h"

namespace gf {

/// The crop's size and framing: the labels options `size`, `crop_margin`, `depth_scale` and
/// `depth_discontinuity_m` (LabelsOptions takes its defaults from here).
struct CropOptions {
  int size = 224;              ///< width and height (px)
  double margin = 0.30;        ///< side = the object's angular extent * (1 + margin)
  double depth_scale = 0.001;  ///< metres per unit of the crop's 16-bit depth
  double depth_discontinuity_m = 0.01;  ///< depth steps larger than this are not interpolated across
};

/// The view of one sample: rotation from the source camera and the sample camera's intrinsics.
struct SampleView {
  Eigen::Matrix3d R_sample_source = Eigen::Matrix3d::Identity();
  PinholeCamera camera;
};

/// One source frame as the crop reads it: gray CV_8U (colour converted), depth CV_16U, the mask
/// binarised (> 127 -> 255) and the convex hull of its pixels.
struct CropSource {
  cv::Mat gray, depth, mask;
  std::vector<cv::Point> hull;
};

/// Reads a frame's colour (or gray) PNG, 16-bit depth and mask, checking each against `camera`.
/// @throws InputError naming the file for a missing or mis-sized image, or an empty mask.
CropSource ReadCropSource(const std::filesystem::path& rgb, const std::filesystem::path& depth,
                          const std::filesystem::path& mask, const PinholeCamera& camera);

/// The square crop of `options.size` px framing the hull after the rotation `R_sample_source`: the
/// hull's larger extent * (1 + margin) / scale across, its centre at the image centre moved by
/// `shift` * size. False when the object passes behind the rotated camera or leaves the crop.
bool FrameCrop(const std::vector<cv::Point>& hull_source, const PinholeCamera& source,
               const Eigen::Matrix3d& R_sample_source, const CropOptions& options, double scale,
               const Eigen::Vector2d& shift, SampleView* out);

/// Re-renders masked gray (CV_8U), depth (CV_16U, units of `depth_scale_out`) and mask for `view`
/// from a source frame (gray CV_8U, depth CV_16U in `depth_scale_in`, mask CV_8U). Pixels outside the
/// mask are 0 in all three.
void RenderSampleImages(const cv::Mat& gray, const cv::Mat& depth, const cv::Mat& mask,
                        const PinholeCamera& source, double depth_scale_in, const SampleView& view,
                        double depth_scale_out, double depth_discontinuity_m, cv::Mat* gray_out,
                        cv::Mat* depth_out, cv::Mat* mask_out);

/// The unaugmented crop of a frame: what labels writes as the frame's sample `_a00`.
struct TrainingCrop {
  SampleView view;  ///< R_sample_source is the identity: the crop's camera frame is the source's
  cv::Mat gray, depth, mask;  ///< depth in units of options.depth_scale
};

/// @throws InputError(source_file) when the object does not fit the crop.
TrainingCrop MakeTrainingCrop(const CropSource& source, const PinholeCamera& camera, double depth_scale_in,
                              const CropOptions& options, const std::filesystem::path& source_file);

}  // namespace gf
