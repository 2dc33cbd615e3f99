// `graspforge sim`: executes every grasp of a grasps.json on a mesh in the Bullet simulator
// (lib/sim) and writes sim.json, one result per grasp in input order plus the settings used.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "core/stored_path.h"
#include "core/json_io.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "sim/sim.h"
#include "with_mesh_load.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct SimFlags {
  std::string mesh, grasps, out, gripper;
  bool shake = false;
};

/// A grasps.json, or an exemplar.json (one grasp).
GraspFile ReadGraspsOrExemplar(const std::string& path) {
  GraspFile grasps;
  const nlohmann::json head = ReadJsonFile(path);
  if (head.is_object() && head.contains("grasp") && !head.contains("grasps")) {
    const ExemplarFile ex = ReadExemplarFile(path);
    grasps.gripper = ex.gripper;
    grasps.object = ex.object;
    grasps.grasps.push_back(ex.grasp);
  } else {
    grasps = ReadGraspFile(path);
  }
  return grasps;
}

int Run(const SimFlags& f, const CommonFlags& common) {
  WithMeshLoad<SimOptions> resolved;
  ResolveOptions(common, &resolved);
  if (f.shake) resolved.stage.shake = true;
  if (auto why = resolved.Check(); !why.empty()) throw UsageError(why);
  const SimOptions& opts = resolved.stage;

  const GraspFile grasps = ReadGraspsOrExemplar(f.grasps);
  const std::string gripper_name = !f.gripper.empty() ? f.gripper
                                   : !grasps.gripper.empty() ? grasps.gripper
                                                             : std::string("robotiq_2f85");
  const GripperModel gripper = LoadGripper(FindGripperFile(gripper_name));
  const double force = opts.GripForce(gripper);
  if (force < gripper.force_min_n || force > gripper.force_max_n)
    throw UsageError("--force " + std::to_string(force) + " N is outside " + gripper.name + "'s range [" +
                     std::to_string(gripper.force_min_n) + ", " + std::to_string(gripper.force_max_n) + "] N");

  const TriMesh mesh = LoadMesh(f.mesh, resolved.mesh);
  SimObject object;
  try {
    object = MakeSimObject(mesh, opts.object);
  } catch (const ValueError& e) {
    throw InputError(f.mesh, e.what());
  }
  const auto results = SimulateGrasps(object, grasps.grasps, gripper, opts, common.seed, common.threads,
                                      MakeProgressBar(common.quiet));
  nlohmann::json j = SimResultsToJson(results, object, gripper, opts, common.seed);
  const fs::path out(f.out);
  j["settings"]["mesh"] = PathRelativeToHolder(f.mesh, out);
  j["settings"]["grasps"] = PathRelativeToHolder(f.grasps, out);
  j["object"] = grasps.object;
  // The options first: the output is the recipe's file target, so it appears last.
  WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "sim", OptionsToYaml(resolved),
                       common);
  WriteJsonFile(out, j);
  size_t ok = 0;
  for (const auto& r : results) ok += r.success;
  std::printf("sim: %zu/%zu grasps lift %s (%s, %zu parts, %.3f kg) -> %s\n", ok, results.size(),
              grasps.object.empty() ? "the object" : grasps.object.c_str(), NameOf(kObjectCollisionNames, object.collision),
              object.convex_parts.size(), object.mass.mass_kg, f.out.c_str());
  return 0;
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<SimFlags>();
  app->add_option("--mesh", f->mesh, "object mesh (any format assimp reads; object frame, gravity along -z)")
      ->required();
  app->add_option("--grasps", f->grasps, "grasps.json (or exemplar.json) with T_obj_grasp poses")->required();
  app->add_option("--out", f->out, "output sim.json")->required();
  app->add_option("--gripper", f->gripper,
                  "gripper name (configs/grippers/<name>.yaml) or YAML file [default: the grasp file's gripper]");
  app->add_flag("--shake", f->shake, "shake after lifting (ACRONYM-style); same as --set shake=true");
  const auto infos = DescribeOptions(WithMeshLoad<SimOptions>{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--scale", "mesh.scale", infos);
  AddOptionFlag(app, common, "--up", "mesh.up", infos);
  AddOptionFlag(app, common, "--mass", "object.mass_kg", infos);
  AddOptionFlag(app, common, "--density", "object.density_kg_m3", infos);
  AddOptionFlag(app, common, "--force", "force_n", infos);
  AddOptionFlag(app, common, "--collision", "object.collision", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int { return Run(*f, *common); };
}

}  // namespace
GF_REGISTER_COMMAND("sim", "execute grasps in the Bullet physics simulator (approach, close, lift, shake, hold)",
                    Setup);
}  // namespace gf::cli
