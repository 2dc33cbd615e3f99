#include "io/rig.h"

#include <cmath>

#include "core/config_files.h"
#include "core/error.h"
#include "core/transform.h"

namespace fs = std::filesystem;

namespace gf {

void Rig::Serialize(OptionsVisitor* v) {
  v->Visit("name", &name, "rig name");
  v->Visit("width", &width, "image width (px)", AtLeast(1));
  v->Visit("height", &height, "image height (px)", AtLeast(1));
  v->Visit("fx", &fx, "focal length x (px)", Above(0));
  v->Visit("fy", &fy, "focal length y (px)", Above(0));
  v->Visit("cx", &cx, "principal point x (px)", Finite());
  v->Visit("cy", &cy, "principal point y (px)", Finite());
  v->Visit("distance_m", &distance_m, "distance from each camera to the look-at point on the axis (m)", InRangeOpen(0.05, 10));
  v->Visit("target_z_m", &target_z_m, "height of the look-at point on the turntable axis (m)", Finite());
  // 0 is a camera looking along the table (the shoe experiments' hidden-grasp view); 90, straight down,
  // has no up direction for the image.
  v->Visit("elevations_deg", &elevations_deg, "one camera per elevation above the table (deg)", InRangeBelow(0, 90));
  v->Visit("azimuths_deg", &azimuths_deg, "azimuth of each camera about the axis (deg), as many as elevations", Finite());
  v->Visit("turntable_step_deg", &turntable_step_deg, "turntable step between frames (deg)", InRangeAbove(0, 360));
  v->Visit("steps", &steps, "turntable steps (frames per camera)", InRange(1, 100000));
  v->Visit("baseline_m", &baseline_m, "stereo baseline B (m); the right imager sits at +x of the depth camera", Above(0));
  v->Visit("subpixel", &subpixel, "disparity noise s (px): RMS(z) = z^2 s / (f B)", AtLeast(0));
  v->Visit("min_range_m", &min_range_m, "no reading nearer than this (m)", AtLeast(0));
  v->Visit("max_range_m", &max_range_m, "no reading beyond this (m)", Finite());
  v->Visit("grazing_deg", &grazing_deg, "no reading where the incidence angle exceeds this (deg)", InRangeAbove(0, 90));
  v->Visit("depth_unit_m", &depth_unit_m, "metres per depth unit in the 16-bit PNG", Above(0));
  v->Visit("turntable_radius_m", &turntable_radius_m, "radius of the textured turntable disk (m)", Above(0));
}

std::string Rig::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (auto why = Intrinsics().Check(); !why.empty()) return why;
  if (elevations_deg.empty()) return "elevations_deg must list at least one camera";
  if (azimuths_deg.size() != elevations_deg.size()) return "azimuths_deg must have one entry per elevation";
  if (!(max_range_m > min_range_m)) return "ranges must satisfy 0 <= min < max";
  if (!(max_range_m / depth_unit_m < 65535)) return "depth_unit_m too small for max_range_m in 16 bits";
  return {};
}

PinholeCamera Rig::Intrinsics() const {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  return c;
}

std::vector<CaptureCamera> Rig::Cameras() const {
  std::vector<CaptureCamera> cams;
  const Eigen::Vector3d target(0, 0, target_z_m);
  for (size_t i = 0; i < elevations_deg.size(); ++i) {
    const double el = elevations_deg[i] * M_PI / 180, az = azimuths_deg[i] * M_PI / 180;
    const Eigen::Vector3d eye =
        target + distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    CaptureCamera c;
    c.id = "cam" + std::to_string(i);
    c.intrinsics = Intrinsics();
    c.T_table_cam = LookAt(eye, target, Eigen::Vector3d::UnitZ());
    cams.push_back(c);
  }
  return cams;
}

fs::path FindRigFile(const std::string& name_or_path) { return FindConfigFile("rigs", name_or_path, "rig"); }

Rig LoadRig(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "no such rig file");
  Rig rig;
  ReadOptionsYaml(file, &rig);
  if (auto why = rig.Check(); !why.empty()) throw InputError(file, why);
  return rig;
}

Rig DefaultRig() { return Rig{}; }

}  // namespace gf
