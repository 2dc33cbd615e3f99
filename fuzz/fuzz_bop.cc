// BOP's scene JSON (scene_camera.json, scene_gt.json) and models_info.json, as `graspforge import bop`
// reads them (ImportBop). The first byte picks the file the rest of the input replaces in a one-image
// dataset of the harness's 32 x 24 camera (the other files valid), so that every reader is reached
// with the others past their checks.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzz/fuzz_input.h"
#include "interop/bop.h"

namespace {

namespace fs = std::filesystem;

const char* const kFiles[] = {"test/000000/scene_camera.json", "test/000000/scene_gt.json", "models/models_info.json"};

// The valid dataset: object 1 half a metre in front of the camera, filling the middle of the image.
void WriteValidDataset(const fs::path& d) {
  fs::create_directories(d / "test/000000/depth");
  fs::create_directories(d / "test/000000/rgb");
  fs::create_directories(d / "test/000000/mask_visib");
  fs::create_directories(d / "models");
  const gf::PinholeCamera K = gf::fuzz::SeedCamera();
  std::ofstream(d / kFiles[0]) << "{\"0\": {\"cam_K\": [" << K.fx << ", 0, " << K.cx << ", 0, " << K.fy << ", " << K.cy
                               << ", 0, 0, 1], \"depth_scale\": 0.1}}";
  std::ofstream(d / kFiles[1])
      << "{\"0\": [{\"obj_id\": 1, \"cam_R_m2c\": [1, 0, 0, 0, 1, 0, 0, 0, 1], \"cam_t_m2c\": [0, 0, 500]}]}";
  std::ofstream(d / kFiles[2]) << "{\"1\": {\"diameter\": 60, \"min_x\": -30, \"min_y\": -30, \"min_z\": -30, "
                                  "\"size_x\": 60, \"size_y\": 60, \"size_z\": 60, "
                                  "\"symmetries_continuous\": [{\"axis\": [0, 0, 1], \"offset\": [0, 0, 0]}]}}";
  cv::Mat depth(K.height, K.width, CV_16U, cv::Scalar(5200)), mask(K.height, K.width, CV_8U, cv::Scalar(0));
  mask(cv::Rect(10, 6, 12, 12)).setTo(cv::Scalar(255));
  depth.setTo(cv::Scalar(4800), mask);
  cv::imwrite((d / "test/000000/depth/000000.png").string(), depth);
  cv::imwrite((d / "test/000000/mask_visib/000000_000000.png").string(), mask);
  cv::imwrite((d / "test/000000/rgb/000000.png").string(), cv::Mat(K.height, K.width, CV_8UC3, cv::Scalar(90, 120, 60)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const fs::path dataset = gf::fuzz::WorkDir() / "bop", out = gf::fuzz::WorkDir() / "bop_out";
  fs::remove_all(dataset);
  fs::remove_all(out);
  WriteValidDataset(dataset);
  gf::fuzz::WriteInput(data + 1, size - 1, (fs::path("bop") / kFiles[data[0] % 3]).string());
  gf::BopImportOptions options;
  options.object = 1;
  try {
    gf::ImportBop(dataset, out, options, 1);
  } catch (const gf::Error&) {
  }
  return 0;
}
