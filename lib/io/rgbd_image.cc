#include "io/rgbd_image.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/capture.h"

namespace fs = std::filesystem;

namespace gf {

RgbdImage LoadRgbdImage(const fs::path& gray, const fs::path& depth, const fs::path& mask, double depth_scale,
                        const PinholeCamera& camera) {
  RgbdImage im;
  im.camera = camera;
  im.depth_scale = depth_scale;
  im.source = gray.string();
  if (!fs::is_regular_file(gray)) throw InputError(gray, "no such image");
  im.gray = ReadImageFile(gray, cv::IMREAD_GRAYSCALE, "gray");
  if (im.gray.cols != camera.width || im.gray.rows != camera.height)
    throw InputError(gray, "image is " + std::to_string(im.gray.cols) + "x" + std::to_string(im.gray.rows) +
                               ", the intrinsics say " + std::to_string(camera.width) + "x" +
                               std::to_string(camera.height));
  im.depth = ReadDepthImage(depth, camera);
  im.mask = ReadMaskImage(mask, camera);
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) throw InputError(depth, "depth_scale must be > 0");
  try {
    CheckRgbdImage(im);
  } catch (const InputError& e) {
    if (e.reason().rfind("empty mask", 0) == 0 || e.reason().rfind("mask too small", 0) == 0)
      throw InputError(mask, e.reason());
    if (e.reason().rfind("no depth reading", 0) == 0) throw InputError(depth, e.reason());
    throw;
  }
  return im;
}

void CheckRgbdImage(const RgbdImage& im) {
  const auto& c = im.camera;
  if (auto why = c.Check(); !why.empty()) throw InputError(im.source, "intrinsics: " + why);
  auto check = [&](const cv::Mat& m, int type, const char* what) {
    if (m.empty() || m.type() != type) throw InputError(im.source, std::string(what) + " image missing or of the wrong type");
    if (m.cols != c.width || m.rows != c.height)
      throw InputError(im.source, std::string(what) + " image is " + std::to_string(m.cols) + "x" +
                                      std::to_string(m.rows) + ", the intrinsics say " + std::to_string(c.width) +
                                      "x" + std::to_string(c.height));
  };
  check(im.gray, CV_8U, "gray");
  check(im.depth, CV_16U, "depth");
  check(im.mask, CV_8U, "mask");
  int mask_pixels = 0, object_pixels = 0;
  for (int v = 0; v < im.mask.rows; ++v)
    for (int u = 0; u < im.mask.cols; ++u)
      if (im.mask.at<uint8_t>(v, u) >= 128) {
        ++mask_pixels;
        if (im.depth.at<uint16_t>(v, u) > 0) ++object_pixels;
      }
  if (mask_pixels > 0 && object_pixels == 0)
    throw InputError(im.source, "no depth reading: none of the mask's " + std::to_string(mask_pixels) +
                                    " object pixels has one");
  if (object_pixels == 0) throw InputError(im.source, "empty mask: no object pixel with a depth reading");
  // Fewer points than the alignment needs is a property of this input, not a failure of the work.
  if (object_pixels < kMinObjectPixels)
    throw InputError(im.source, "mask too small: " + std::to_string(object_pixels) +
                                    " object pixels with a depth reading, at least " +
                                    std::to_string(kMinObjectPixels) + " needed");
}

}  // namespace gf
