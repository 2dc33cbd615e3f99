#include "interop/acronym.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/mesh.h"
#include "gripper/gripper.h"
#include "interop/hdf5.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "io/sim_file.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

// What ACRONYM's files hold, in their units and frames (the mesh file's frame after scaling).
struct AcronymFile {
  std::vector<Eigen::Matrix4d> T_mesh_acronym;
  std::vector<int64_t> object_in_gripper;
  std::string object_file;
  double scale = 1, mass_kg = 0, density_kg_m3 = 0, friction = 0, volume_m3 = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  std::string gripper_type;
  double gripper_configuration = 0;  ///< the open finger position (m), as ACRONYM's [0.04] for the Panda
};

// As ACRONYM's files store it (h5py defaults, interop/hdf5.h).
void WriteAcronymHdf5(const fs::path& file, const AcronymFile& a) {
  Hdf5Writer f(file);
  for (const char* g : {"grasps", "grasps/qualities", "grasps/qualities/flex", "object", "gripper"}) f.Group(g);
  const uint64_t n = a.T_mesh_acronym.size();
  std::vector<double> T(16 * n);
  for (uint64_t i = 0; i < n; ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T[16 * i + 4 * r + c] = a.T_mesh_acronym[i](r, c);
  f.Doubles("grasps/transforms", {n, 4, 4}, T.data());
  f.Int64s("grasps/qualities/flex/object_in_gripper", {n}, a.object_in_gripper.data());
  f.String("object/file", a.object_file);
  f.Doubles("object/scale", {}, &a.scale);
  f.Doubles("object/mass", {}, &a.mass_kg);
  f.Doubles("object/density", {}, &a.density_kg_m3);
  f.Doubles("object/friction", {}, &a.friction);
  f.Doubles("object/volume", {}, &a.volume_m3);
  f.Doubles("object/com", {3}, a.com.data());
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> inertia = a.inertia;
  f.Doubles("object/inertia", {3, 3}, inertia.data());
  f.String("gripper/type", a.gripper_type);
  f.Doubles("gripper/configuration", {1}, &a.gripper_configuration);
  f.Close();
}

}  // namespace

Eigen::Isometry3d AcronymGripperInToolFrame(double base_offset_m) {
  Eigen::Isometry3d T_grasp_acronym = Eigen::Isometry3d::Identity();
  T_grasp_acronym.linear().col(0) = Eigen::Vector3d::UnitY();
  T_grasp_acronym.linear().col(1) = -Eigen::Vector3d::UnitX();
  T_grasp_acronym.linear().col(2) = Eigen::Vector3d::UnitZ();
  T_grasp_acronym.translation() = Eigen::Vector3d(0, 0, -base_offset_m);
  return T_grasp_acronym;
}

double AcronymBaseOffset(const std::string& gripper_name) { return gripper_name == "franka_panda" ? 0.1034 : 0.0; }

void AcronymExportOptions::Serialize(OptionsVisitor* v) {
  v->Visit("base_offset_m", &base_offset_m, "hand base to pads' centre (m); 0 = the gripper's published value",
           InRangeBelow(0, 1));
  v->Visit("mesh", &mesh, "how sim loaded the mesh (mesh.scale is object/scale)");
  v->Visit("object_file", &object_file, "object/file as written; empty = the --mesh path as given");
}

std::string AcronymExportOptions::Check() const {
  if (std::string why = CheckOptionRanges(*this); !why.empty()) return why;
  if (mesh.recenter) return "mesh.recenter is not supported by export acronym (give the mesh as sim loaded it)";
  return {};
}

AcronymExportSummary ExportAcronym(const fs::path& grasps_file, const fs::path& sim_file, const fs::path& mesh_file,
                                   const fs::path& out, const AcronymExportOptions& options) {
  if (auto why = options.Check(); !why.empty()) throw UsageError(why);

  // Inputs: the grasps, their physics outcome, the mesh as the simulator loaded it.
  const GraspFile grasps = ReadGraspFile(grasps_file);
  if (grasps.grasps.empty()) throw InputError(grasps_file, "grasps: holds no grasps");
  const SimFile outcomes = ReadSimFile(sim_file, grasps.grasps.size());
  if (!outcomes.settings)
    throw InputError(sim_file, "settings: missing (the export records the mass and friction the trials used)");
  const SimSettings& sim = *outcomes.settings;
  if (!grasps.gripper.empty() && sim.gripper != grasps.gripper)
    throw InputError(sim_file, "settings.gripper: '" + sim.gripper + "', but " + grasps_file.string() +
                                   " was planned for '" + grasps.gripper + "'");
  const std::string gripper_name = grasps.gripper.empty() ? sim.gripper : grasps.gripper;
  const double base_offset_m = options.base_offset_m > 0 ? options.base_offset_m : AcronymBaseOffset(gripper_name);
  if (base_offset_m <= 0)
    throw UsageError("ACRONYM's gripper frame is defined for franka_panda; for '" + gripper_name +
                     "' give the hand base to pads' centre distance (--base-offset-m)");
  const GripperModel gripper = LoadGripper(FindGripperFile(gripper_name));
  const TriMesh mesh = LoadMesh(mesh_file, options.mesh);

  // The object's mass properties at the simulated mass, in the mesh file's (scaled) frame.
  MassProperties unit;
  try {
    unit = ComputeMassProperties(mesh, 1.0);
  } catch (const ValueError& e) {
    throw InputError(mesh_file, std::string("no volume for object/volume, com and inertia: ") + e.what());
  }
  const Eigen::Isometry3d T_mesh_obj = UpAxisToZ(options.mesh.up).inverse();
  AcronymFile a;
  a.object_file = options.object_file.empty() ? mesh_file.string() : options.object_file;
  a.scale = options.mesh.scale;
  a.mass_kg = sim.mass_kg;
  a.volume_m3 = unit.volume_m3;
  a.density_kg_m3 = sim.mass_kg / unit.volume_m3;
  a.friction = sim.object_friction;
  a.com = T_mesh_obj * unit.center_of_mass;
  a.inertia = a.density_kg_m3 * T_mesh_obj.linear() * unit.inertia * T_mesh_obj.linear().transpose();
  a.gripper_type = gripper_name == "franka_panda" ? "panda" : gripper_name;
  a.gripper_configuration = 0.5 * gripper.stroke_max_m;

  // The poses in ACRONYM's gripper frame, the outcomes as 0/1.
  const Eigen::Isometry3d T_grasp_acronym = AcronymGripperInToolFrame(base_offset_m);
  for (const auto& g : grasps.grasps)
    a.T_mesh_acronym.push_back((T_mesh_obj * g.T_obj_grasp * T_grasp_acronym).matrix());
  for (const auto& r : outcomes.results) a.object_in_gripper.push_back(r.success ? 1 : 0);

  WriteAtomic(out, [&](const fs::path& tmp) { WriteAcronymHdf5(tmp, a); });

  AcronymExportSummary s;
  s.grasps = a.T_mesh_acronym.size();
  for (auto ok : a.object_in_gripper) s.successes += ok;
  s.base_offset_m = base_offset_m;
  s.gripper_type = a.gripper_type;
  return s;
}

}  // namespace gf
