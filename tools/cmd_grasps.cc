// `graspforge grasps`: plans distinct parallel-jaw grasps on a mesh (lib/grasps), writes grasps.json.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/stored_path.h"
#include "grasps/grasps.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "with_mesh_load.h"
#ifdef GF_HAVE_EXEMPLAR
#include "exemplar/exemplar.h"
#endif
#ifdef GF_HAVE_SIM
#include "sim/sim.h"
#endif

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

// The mesh stage records the capture's object in mesh.json beside mesh.ply; other meshes are named
// after their file.
std::string ObjectOfMesh(const fs::path& mesh) {
  const fs::path props = fs::path(mesh).replace_extension(".json");
  std::error_code ec;
  if (fs::is_regular_file(props, ec)) {
    const nlohmann::json j = ReadJsonFile(props);
    if (j.is_object() && j.contains("object") && j["object"].is_string() && !j["object"].get<std::string>().empty())
      return j["object"].get<std::string>();
  }
  return mesh.stem().string();
}

struct GraspsFlags {
  std::string mesh, out, gripper = "robotiq_2f85", object, category;
  bool verify = false;
};

#ifdef GF_HAVE_EXEMPLAR
// Where none of the planned grasps lies in one of the category rule's target regions (RuleRegions),
// grasps planned in the region itself are appended after the planned ones (whose indices stay), so
// that the exemplar stage can choose one and the sim stage checks them as it checks the others.
// *record (grasps.json's "target_seeding") says what was found and added.
void SeedCategoryTargets(const std::string& category, const TriMesh& mesh, const GripperModel& gripper,
                         const GraspPlanOptions& opts, const CommonFlags& common, GraspPlanResult* plan,
                         nlohmann::json* record) {
  const CategoryRule rule = LoadCategoryRule(category);
  ExemplarObject object;
  object.bounds = mesh.Bounds();
  object.known = true;
  object.vertices = mesh.V;
  std::vector<Eigen::Isometry3d> planned;
  for (const GraspCandidate& g : plan->grasps) planned.push_back(g.T_obj_grasp);
  const std::vector<RuleRegion> regions = RuleRegions(rule, object, planned);
  if (regions.empty()) return;
  std::vector<GraspTarget> missed;
  nlohmann::json targets = nlohmann::json::array();
  for (const RuleRegion& r : regions) {
    if (r.grasps_in_region == 0) missed.push_back(r.region);
    const Eigen::Vector3d& p = r.target.point_obj;
    targets.push_back({{"region", r.target.region}, {"target_m", {p.x(), p.y(), p.z()}}, {"planned_in_region", r.grasps_in_region}});
  }
  const size_t first_seeded = plan->grasps.size();
  *record = {{"category", category}, {"region_m", rule.region_m}, {"region_deg", rule.region_deg}, {"targets", targets}};
  if (!missed.empty()) {
    GraspPlanResult seeded = PlanGraspsNearTargets(mesh, gripper, opts, missed, common.seed, common.threads);
    plan->candidates += seeded.candidates;
    for (GraspCandidate& g : seeded.grasps) plan->grasps.push_back(std::move(g));
    nlohmann::json failures = nlohmann::json::object();
    for (const auto& [why, n] : seeded.failures) failures[why] = n;
    (*record)["samples"] = {{"sampled", seeded.sampled}, {"valid", seeded.valid_samples},
                            {"force_closure", seeded.force_closure_samples}, {"failures", failures}};
  }
  (*record)["seeded"] = plan->grasps.size() - first_seeded;
  (*record)["first_seeded_index"] = first_seeded;
}
#endif

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<GraspsFlags>();
  app->add_option("--mesh", f->mesh, "object mesh (any format assimp reads; object frame, z up)")->required();
  app->add_option("--out", f->out, "output grasps.json")->required();
  app->add_option("--object", f->object,
                  "object name recorded in grasps.json (default: the `object` of the mesh stage's mesh.json "
                  "beside the mesh, else the mesh file's stem)");
  app->add_option("--gripper", f->gripper, "gripper name (configs/grippers/<name>.yaml) or YAML file")
      ->capture_default_str();
  app->add_option("--category", f->category,
                  "the category whose rule will choose the exemplar (as `exemplar --category`): where none of "
                  "the planned grasps lies in the rule's target region, grasps planned in that region are "
                  "appended (options target.*)");
  app->add_flag("--verify", f->verify,
                "execute every planned grasp in the physics simulator (lib/sim) and record the outcome");
  const auto infos = DescribeOptions(WithMeshLoad<GraspPlanOptions>{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--count", "count", infos);
  AddOptionFlag(app, common, "--scale", "mesh.scale", infos);
  AddOptionFlag(app, common, "--up", "mesh.up", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    WithMeshLoad<GraspPlanOptions> opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
#ifndef GF_HAVE_SIM
    if (f->verify) throw UsageError("--verify needs the sim stage, which this build leaves out");
#endif
    const GripperModel gripper = LoadGripper(FindGripperFile(f->gripper));
    const TriMesh mesh = LoadMesh(f->mesh, opts.mesh);
    GraspPlanResult plan;
    try {
      plan = PlanGrasps(mesh, gripper, opts.stage, common->seed, common->threads, MakeProgressBar(common->quiet));
    } catch (const ValueError& e) {
      throw InputError(f->mesh, e.what());
    }
    nlohmann::json target_seeding;
    if (!f->category.empty()) {
#ifdef GF_HAVE_EXEMPLAR
      SeedCategoryTargets(f->category, mesh, gripper, opts.stage, *common, &plan, &target_seeding);
#else
      throw UsageError("--category needs the exemplar stage, which this build leaves out");
#endif
    }
    GraspFile file = ToGraspFile(plan, gripper.name, !f->object.empty() ? f->object : ObjectOfMesh(f->mesh));
    if (!target_seeding.is_null()) file.extra["target_seeding"] = target_seeding;
    const fs::path out(f->out);
    file.extra["mesh"] = PathRelativeToHolder(f->mesh, out);
    file.extra["seed"] = common->seed;
    std::string verified;
#ifdef GF_HAVE_SIM
    if (f->verify) {
      SimObject object;
      try {
        object = MakeSimObject(mesh);
      } catch (const ValueError& e) {
        throw InputError(f->mesh, e.what());
      }
      const auto trials = SimulateGrasps(object, file.grasps, gripper, SimOptions{}, common->seed,
                                         common->threads, MakeProgressBar(common->quiet));
      size_t ok = 0;
      for (size_t i = 0; i < trials.size(); ++i) {
        file.grasps[i].extra["sim"] = {{"success", trials[i].success},
                                       {"lifted_m", trials[i].lifted_m},
                                       {"reason", trials[i].reason}};
        ok += trials[i].success ? 1 : 0;
      }
      file.extra["sim_success_rate"] = trials.empty() ? 0.0 : double(ok) / trials.size();
      verified = ", " + std::to_string(ok) + "/" + std::to_string(trials.size()) + " lift in simulation";
    }
#endif
    // The options first: grasps.json is the recipe's file target, so it appears last.
    WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "grasps",
                         OptionsToYaml(opts), *common);
    WriteGraspFile(out, file);
    const auto& best = plan.grasps.front();
    std::printf("grasps: %zu grasps (%zu candidates in %.1f s), best epsilon %.3f robust %.3f, width %.1f mm%s -> %s\n",
                plan.grasps.size(), plan.candidates, plan.seconds, best.quality.epsilon,
                best.quality.robust_epsilon, best.width_m * 1000, verified.c_str(), f->out.c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("grasps", "plan distinct parallel-jaw grasps on a mesh (sampling, annealing, Bullet contacts)",
                    Setup);
}  // namespace gf::cli
