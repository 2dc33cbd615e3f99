// ACRONYM grasp files (NVlabs/acronym; docs/formats.md, "ACRONYM export"): one HDF5 file per object
// with the gripper poses in the mesh file's frame and their physics outcome, readable by ACRONYM's
// own tools (acronym_tools.load_grasps / load_mesh) and Contact-GraspNet's data loaders. HDF5 stays
// inside acronym.cc.
//
// Frames: graspforge's tool frame `grasp` (origin midway between the pads, +z approach, +y closing)
// and ACRONYM's gripper frame `acronym` (origin at the hand's base, +z approach, +x closing: the
// Franka hand's fingers at x = +-0.041 fully open) share the approach axis:
//   T_grasp_acronym = [ 0 -1  0  0 ]      x_acronym = +y_grasp, y_acronym = -x_grasp,
//                     [ 1  0  0  0 ]      z_acronym = +z_grasp, origin base_offset_m behind
//                     [ 0  0  1 -d ]      the pads' centre (d = 0.1034 m for the Panda: its TCP).
//                     [ 0  0  0  1 ]
// and an exported transform is T_mesh_acronym = T_mesh_obj * T_obj_grasp * T_grasp_acronym, `mesh`
// being the mesh file's frame after scaling by object/scale (T_mesh_obj undoes --up y).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "io/mesh_io.h"

namespace gf {

/// ACRONYM's gripper frame in our tool frame, for a hand whose base lies `base_offset_m` behind the
/// pads' centre along the approach axis.
Eigen::Isometry3d AcronymGripperInToolFrame(double base_offset_m);

/// The published distance from the hand's base to the pads' centre (m) for the grippers ACRONYM's
/// frame is defined for: 0.1034 for "franka_panda" (franka_description's TCP, Contact-GraspNet's
/// grasp depth); 0 for any other gripper (the caller must be told the offset).
double AcronymBaseOffset(const std::string& gripper_name);

/// How `ExportAcronym` reads its inputs.
struct AcronymExportOptions {
  /// Hand base to pads' centre (m), > 0; 0 = AcronymBaseOffset(the grasp file's gripper), which must
  /// then be known. Default 0.
  double base_offset_m = 0;
  /// How `sim` loaded the mesh (`--scale`, `--up`): mesh.scale is written as object/scale, and the
  /// up axis's turn is undone in the exported transforms. recenter is not supported (the export would
  /// need the shift too).
  MeshLoadOptions mesh;
  /// object/file, the mesh path ACRONYM's loader joins to its mesh root; empty = the --mesh path as
  /// given. Default empty.
  std::string object_file;

  void Serialize(OptionsVisitor* v);
  /// Empty when valid, else the reason.
  std::string Check() const;
};

struct AcronymExportSummary {
  size_t grasps = 0;
  size_t successes = 0;
  double base_offset_m = 0;
  std::string gripper_type;  ///< gripper/type as written ("panda" for franka_panda)
};

/// Writes `out` (HDF5) from grasps.json (`grasps_file`), the sim.json of those grasps (`sim_file`:
/// one result per grasp, in order, and the mass and friction it simulated with) and the object's mesh
/// (volume, centre of mass, inertia). Written atomically: on any error nothing appears at `out`.
/// @throws InputError naming the file and key for missing or inconsistent inputs (a result count that
/// is not the grasp count, another gripper, a non-rigid pose, NaN), UsageError for bad options or an
/// unknown base offset.
AcronymExportSummary ExportAcronym(const std::filesystem::path& grasps_file, const std::filesystem::path& sim_file,
                                   const std::filesystem::path& mesh_file, const std::filesystem::path& out,
                                   const AcronymExportOptions& options);

}  // namespace gf
