// Parallel-jaw gripper models, one YAML file each (configs/grippers/<name>.yaml), shared by grasp
// planning and physics. Geometry is a set of boxes in the tool frame (DESIGN.md): origin midway
// between the fingertip pads, +z the approach direction (palm toward object), +y the closing
// direction, +x = y × z. Pad `side` -1 sits at -y and moves toward +y when closing.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "core/options.h"

namespace gf {

struct GripperModel {
  std::string name = "robotiq_2f85";
  double stroke_min_m = 0.0;    ///< smallest distance between the pads' inner faces (m)
  double stroke_max_m = 0.085;  ///< largest distance between the pads' inner faces (m)
  double force_min_n = 20.0;    ///< grip force range (N)
  double force_max_n = 235.0;
  double force_default_n = 60.0;
  double friction = 1.0;  ///< Coulomb friction coefficient of the pads
  double pad_width_m = 0.022;      ///< pad extent along x
  double pad_length_m = 0.0375;    ///< pad extent along z (approach)
  double pad_thickness_m = 0.008;  ///< pad extent along y (closing)
  double finger_length_m = 0.045;  ///< link from the pad's back end to the palm, along z
  double finger_thickness_m = 0.012;  ///< link extent along y, outside the pad
  Eigen::Vector3d palm_size_m{0.07, 0.149, 0.09};  ///< palm box (x, y, z), behind the fingers
  double collision_margin_m = 0.001;  ///< Bullet convex margin for gripper shapes
  /// The grasp point (tool frame, m): the point between the pads that should lie on the object's
  /// surface when the gripper holds it. Refinement by snapping moves it onto the cloud (the paper's
  /// "grasp point"). On the tool's y = 0 plane, with z within the pads' extent.
  Eigen::Vector3d grasp_point_m{0, 0, -0.018};
  std::string visual_mesh;  ///< optional CAD mesh for visualisation only (path relative to the YAML)

  void Serialize(OptionsVisitor* v);
  /// Empty when valid, else the reason.
  std::string Check() const;
};

/// A box of the gripper in the tool frame.
struct GripperBox {
  enum class Part { kPalm, kFinger, kPad };
  Part part;
  int side = 0;  ///< -1 or +1 for fingers and pads, 0 for the palm
  Eigen::Isometry3d T_grasp_box = Eigen::Isometry3d::Identity();  ///< box centre and axes
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
};

/// The gripper's boxes with the pads' inner faces `opening_m` apart (clamped to the stroke).
std::vector<GripperBox> GripperBoxes(const GripperModel& gripper, double opening_m);

/// Loads a gripper file, strictly (unknown keys are errors). @throws InputError naming the file.
GripperModel LoadGripper(const std::filesystem::path& file);

/// Resolves a gripper given by name ("robotiq_2f85", looked up in <source>/configs/grippers/) or by
/// path to a YAML file.
std::filesystem::path FindGripperFile(const std::string& name_or_path);

/// The gripper a stage works with when it was told `--gripper flag` (a name or YAML file; empty: not
/// told) and its input `file` names `file_gripper` (empty: names none): the file's when the flag is
/// empty, else the flag's gripper name, which must be the file's, since the file's grasps were planned
/// for that gripper's geometry. @throws InputError naming `file` when the two disagree.
std::string AgreeingGripperName(const std::string& flag, const std::string& file_gripper,
                                const std::filesystem::path& file);

}  // namespace gf
