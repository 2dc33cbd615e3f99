// BigBIRD / YCB `berkeley_rgbd` turntable captures in (docs/formats.md, "BigBIRD import";
// ../shared/EXTERNAL_FORMATS.md): one object folder (calibration.h5, NP<i>_<a>.h5 depth, NP<i>_<a>.jpg,
// masks/NP<i>_<a>_mask.pbm, poses/NP5_<a>_pose.h5) into graspforge's capture layout, ready for
// segment/fuse. HDF5 stays inside bigbird.cc.
//
// Choices (measured in interop_test's BigBIRD tests): depth stays in the depth (IR) camera, the
// capture's cameras are the NP<i> depth cameras; masks and colour are brought into it by projecting
// each depth pixel's point into the RGB camera (H_NPi_from_NP5 * inv(H_NPi_ir_from_NP5), NPi_rgb_K,
// nearest pixel), so pixels without a depth reading get no mask and no colour. The object frame is the
// pose files' board frame ("table" in their key names); the turntable's axis, its angles and the table
// plane are recovered from the per-angle poses (their relative motions are turns about one axis),
// not from poses/turntable.h5.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace gf {

struct BigbirdImportOptions {
  /// Sensors to import ("NP1".."NP5"); empty = every NP<i> of calibration.h5 with depth files. Default empty.
  std::vector<std::string> cameras;
  /// Turntable angles (degrees, as in the file names) to import; empty = all. The pose files of every
  /// angle present are used to recover the axis either way. Default empty.
  std::vector<int> angles;
  /// Metres per raw depth unit: raw * NPi_ir_depth_scale * depth_scale_factor (YCB's own script:
  /// 1e-4, the default). Third-party loaders use raw / 1000 or raw / 10000: set
  /// `ignore_depth_scale_key` and 1e-3 or 1e-4 for those readings.
  double depth_scale_factor = 1e-4;
  /// Ignore NPi_ir_depth_scale (treat it as 1). Default false (the official reading).
  bool ignore_depth_scale_key = false;
  /// Depth bias key to subtract (raw units) when present, e.g. "NP{i}_ir_depth_bias" or
  /// "NP{i}_depth_bias" ({i} = sensor number); empty = no bias (the official scripts ignore it). Default empty.
  std::string depth_bias_key;
  /// YCB's depth-discontinuity filter: a reading is dropped when some reading in its window (zeros
  /// included, as the official script does) differs from it by more than this many raw units; 0 = off.
  /// Default 1000.
  int discontinuity_raw = 1000;
  int discontinuity_window = 7;  ///< odd window size of that filter, >= 3. Default 7.
  /// A pixel without a depth reading gets the mask when the nearest and the farthest readings in this
  /// odd square around it both project onto the object in the RGB mask; 0 = such pixels get none.
  /// Default 15 (at 0.7 m, 15 px of a Carmine are 1.8 cm).
  int fill_window = 15;
  /// Largest misfit of a pose to the recovered turn about one axis (m and degrees) before the poses
  /// are called inconsistent. Defaults 0.002 m and 0.5 deg.
  double max_pose_misfit_m = 0.002;
  double max_pose_misfit_deg = 0.5;
  /// Depth unit of the written capture (metres per unit). Default 1e-4 (0.1 mm: the Carmine's raw
  /// resolution is about that; millimetres would round it).
  double out_depth_scale = 1e-4;
  /// The RGB JPEGs are decoded at 1/rgb_decode_scale of their size (1, 2, 4 or 8: the JPEG decoder's
  /// own DCT scaling, cv::IMREAD_REDUCED_COLOR_n) for the colour each depth pixel takes; the masks are
  /// read at full size either way. Default 2: a Carmine's 1280x1024 RGB image then has about one pixel
  /// per depth pixel (its focal length is ~1.8x the depth camera's), and the full decode was about half
  /// of the import's time (docs/formats.md, BigBIRD import: measured speed and colour difference). 1 =
  /// the full image, as before.
  int rgb_decode_scale = 2;

  /// Empty when valid, else the reason.
  std::string Check() const;
};

struct BigbirdImportSummary {
  size_t frames = 0;
  std::vector<std::string> cameras;
  size_t angles = 0;
  double axis_misfit_m = 0;    ///< largest pose misfit to the fitted turn (m)
  double axis_misfit_deg = 0;  ///< largest pose misfit (deg)
  double seconds = 0;
};

/// Imports `object_dir` into the capture folder `out_dir` (capture.json, rgb/, depth/, mask/), built
/// in a staging folder and moved into place when complete. @throws InputError naming the file and key
/// (missing files or keys, wrong shapes or dtypes, gaps in the angle sequence, NaN or non-rigid
/// matrices, poses that are not turns about one axis, masks or images of another size), UsageError
/// for bad options.
BigbirdImportSummary ImportBigbird(const std::filesystem::path& object_dir, const std::filesystem::path& out_dir,
                                   const BigbirdImportOptions& options, int threads = 0);

}  // namespace gf
