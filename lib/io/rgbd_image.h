// One segmented RGB-D image as the runtime reads it (a labels sample, or --gray/--depth/--mask given to
// infer): the 8-bit gray (or colour) image, the 16-bit depth image and the 8-bit mask of one view, with
// its intrinsics (docs/formats.md).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "core/camera.h"

namespace gf {

/// One segmented RGB-D image: gray CV_8U, depth CV_16U (raw units, 0 = no reading), mask CV_8U.
struct RgbdImage {
  cv::Mat gray, depth, mask;
  double depth_scale = 0.001;  ///< metres per depth unit
  PinholeCamera camera;
  std::string source;  ///< file or sample id, for error messages
};

/// Loads gray (any 8-bit PNG; colour is converted), 16-bit depth and mask PNGs. @throws InputError
/// naming the file when one is missing or of the wrong type.
RgbdImage LoadRgbdImage(const std::filesystem::path& gray, const std::filesystem::path& depth,
                        const std::filesystem::path& mask, double depth_scale, const PinholeCamera& camera);

/// Object pixels with a depth reading an image must have: the fewest points the alignment works with.
constexpr int kMinObjectPixels = 10;

/// @throws InputError(source, ...) when the three images differ in size, disagree with the intrinsics,
/// or the mask has fewer than kMinObjectPixels object pixels with a depth reading.
void CheckRgbdImage(const RgbdImage& image);

}  // namespace gf
