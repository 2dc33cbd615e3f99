#include "gripper/gripper.h"

#include <algorithm>
#include <cmath>

#include "core/config_files.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {

void GripperModel::Serialize(OptionsVisitor* v) {
  v->Visit("name", &name, "gripper name");
  v->Visit("stroke_min_m", &stroke_min_m, "smallest distance between the pads' inner faces (m)", AtLeast(0));
  v->Visit("stroke_max_m", &stroke_max_m, "largest distance between the pads' inner faces (m)", Above(0));
  v->Visit("force_min_n", &force_min_n, "smallest grip force (N)", Above(0));
  v->Visit("force_max_n", &force_max_n, "largest grip force (N)", Above(0));
  v->Visit("force_default_n", &force_default_n, "grip force used unless told otherwise (N)", Above(0));
  v->Visit("friction", &friction, "Coulomb friction coefficient of the pads", Above(0));
  v->Visit("pad_width_m", &pad_width_m, "pad extent along the tool x axis (m)", Above(0));
  v->Visit("pad_length_m", &pad_length_m, "pad extent along the approach axis z (m)", Above(0));
  v->Visit("pad_thickness_m", &pad_thickness_m, "pad extent along the closing axis y (m)", Above(0));
  v->Visit("finger_length_m", &finger_length_m, "finger link from pad to palm along z (m)", Above(0));
  v->Visit("finger_thickness_m", &finger_thickness_m, "finger link extent along y (m)", Above(0));
  v->Visit("palm_size_m", &palm_size_m, "palm box extents [x, y, z] (m), behind the fingers", Above(0));
  v->Visit("collision_margin_m", &collision_margin_m, "Bullet convex margin for gripper shapes (m)", InRangeBelow(0, 0.01));
  v->Visit("grasp_point_m", &grasp_point_m, "the point between the pads that should lie on the object's surface, tool frame (m): x within the pad width, y = 0, z within the pad length",
           Finite());
  v->Visit("visual_mesh", &visual_mesh, "optional CAD mesh for visualisation (relative to the file)");
}

std::string GripperModel::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (!(stroke_max_m > stroke_min_m)) return "stroke must satisfy 0 <= min < max";
  if (!(force_max_n >= force_min_n)) return "force range must satisfy 0 < min <= max";
  if (force_default_n < force_min_n || force_default_n > force_max_n)
    return "force_default_n must lie within the force range";
  if (std::abs(grasp_point_m.x()) > 0.5 * pad_width_m || grasp_point_m.y() != 0 ||
      std::abs(grasp_point_m.z()) > 0.5 * pad_length_m)
    return "grasp_point_m must be between the pads: |x| <= pad_width_m / 2, y = 0, |z| <= pad_length_m / 2";
  return {};
}

std::vector<GripperBox> GripperBoxes(const GripperModel& g, double opening_m) {
  const double w = std::clamp(opening_m, g.stroke_min_m, g.stroke_max_m);
  std::vector<GripperBox> boxes;
  const double pad_back_z = -0.5 * g.pad_length_m;
  const double palm_front_z = pad_back_z - g.finger_length_m;
  for (int side : {-1, +1}) {
    GripperBox pad{GripperBox::Part::kPad, side};
    pad.half_extents_m = 0.5 * Eigen::Vector3d(g.pad_width_m, g.pad_thickness_m, g.pad_length_m);
    pad.T_grasp_box.translation() = Eigen::Vector3d(0, side * (0.5 * w + 0.5 * g.pad_thickness_m), 0);
    boxes.push_back(pad);
    // The finger link runs from the pad's back end to the palm, behind the pad's outer face.
    GripperBox finger{GripperBox::Part::kFinger, side};
    finger.half_extents_m = 0.5 * Eigen::Vector3d(g.pad_width_m, g.finger_thickness_m, g.finger_length_m);
    finger.T_grasp_box.translation() =
        Eigen::Vector3d(0, side * (0.5 * w + g.pad_thickness_m + 0.5 * g.finger_thickness_m),
                        pad_back_z - 0.5 * g.finger_length_m);
    boxes.push_back(finger);
  }
  GripperBox palm{GripperBox::Part::kPalm, 0};
  palm.half_extents_m = 0.5 * g.palm_size_m;
  palm.T_grasp_box.translation() = Eigen::Vector3d(0, 0, palm_front_z - 0.5 * g.palm_size_m.z());
  boxes.push_back(palm);
  return boxes;
}

GripperModel LoadGripper(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "no such gripper file");
  GripperModel g;
  ReadOptionsYaml(file, &g);
  if (auto why = g.Check(); !why.empty()) throw InputError(file, why);
  return g;
}

fs::path FindGripperFile(const std::string& name_or_path) { return FindConfigFile("grippers", name_or_path, "gripper"); }

std::string AgreeingGripperName(const std::string& flag, const std::string& file_gripper, const fs::path& file) {
  if (flag.empty()) return file_gripper;
  const std::string name = LoadGripper(FindGripperFile(flag)).name;
  if (!file_gripper.empty() && file_gripper != name)
    throw InputError(file, "gripper: its grasps are for '" + file_gripper + "', not --gripper '" + name + "'");
  return name;
}

}  // namespace gf
