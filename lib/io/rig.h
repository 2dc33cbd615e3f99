// The camera rig format (configs/rigs/<name>.yaml): render builds captures with it, and every stage that
// needs a rig's cameras without rendering (the BigBIRD writer and importer tests, report, the fuzz
// harness) reads it here, away from Embree.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/options.h"
#include "io/capture.h"

namespace gf {

/// A turntable rig file (configs/rigs/<name>.yaml), read strictly. All cameras share the
/// intrinsics and the depth model; camera i sits `distance_m` from the look-at point (0, 0,
/// target_z_m) at elevations_deg[i] above the table and azimuths_deg[i] about the axis.
struct Rig {
  std::string name = "turntable_3x_d435";
  int width = 640;
  int height = 480;
  double fx = 384.0;
  double fy = 384.0;
  double cx = 319.5;
  double cy = 239.5;
  double distance_m = 0.5;
  double target_z_m = 0.08;
  std::vector<double> elevations_deg{15.0, 40.0, 65.0};
  std::vector<double> azimuths_deg{0.0, 0.0, 0.0};
  double turntable_step_deg = 5.0;
  int steps = 72;
  // D435 depth model.
  double baseline_m = 0.05;
  double subpixel = 0.08;
  double min_range_m = 0.17;
  double max_range_m = 3.0;
  double grazing_deg = 80.0;  ///< no reading where the incidence angle exceeds this
  double depth_unit_m = 0.001;
  // Scene.
  double turntable_radius_m = 0.2;  ///< textured disk that turns with the object

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
  PinholeCamera Intrinsics() const;
  /// One CaptureCamera per elevation ("cam0", "cam1"...), with T_table_cam.
  std::vector<CaptureCamera> Cameras() const;
};

/// The default rig's file (configs/rigs/turntable_3x_d435.yaml), or a name in configs/rigs/, or a path.
std::filesystem::path FindRigFile(const std::string& name_or_path);
/// @throws InputError naming the file (missing, unknown key, invalid values).
Rig LoadRig(const std::filesystem::path& file);
/// The built-in defaults (identical to configs/rigs/turntable_3x_d435.yaml).
Rig DefaultRig();

}  // namespace gf
