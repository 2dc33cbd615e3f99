// `graspforge validate-labels`: executes every label of a labels folder (or merged dataset) in the
// simulator (lib/sim) and reports the success rate per object; since all labels of an object derive
// from one exemplar, any disagreement between them is reported as a label bug (exit 1).
#include <cstdio>
#include <exception>
#include <set>

#include "cli.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/stored_path.h"
#include "core/json_io.h"
#include "core/transform.h"
#include "gripper/gripper.h"
#include "io/mesh_io.h"
#include "with_mesh_load.h"
#include "sim/validate_labels.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct Flags {
  std::string labels, mesh, meshes, gripper, out, robot_cam;
};

fs::path FindMeshIn(const fs::path& dir, const std::string& object) {
  for (const char* ext : {".ply", ".obj", ".stl", ".off", ".glb"}) {
    std::error_code ec;
    if (fs::is_regular_file(dir / (object + ext), ec)) return dir / (object + ext);
    if (fs::is_regular_file(dir / object / (std::string("mesh") + ext), ec)) return dir / object / (std::string("mesh") + ext);
  }
  throw InputError(dir, "no mesh for object '" + object + "' (<object>.ply or <object>/mesh.ply)");
}

/// The manifest's samples, T_robot_cam from --robot-cam given to those that carry none.
std::vector<LabelSample> ReadSamples(const Flags& f, const fs::path& manifest, int threads) {
  std::vector<LabelSample> samples = ReadLabelManifest(manifest, threads);
  if (f.robot_cam.empty()) return samples;
  const nlohmann::json j = ReadJsonFile(f.robot_cam);
  Eigen::Isometry3d T_robot_cam;
  try {
    T_robot_cam = TransformFromJson(j.at("T_robot_cam"));
  } catch (const std::exception& e) {
    throw InputError(f.robot_cam, std::string("T_robot_cam: ") + e.what());
  }
  for (auto& s : samples)
    if (!s.T_robot_cam) s.T_robot_cam = T_robot_cam;
  return samples;
}

/// The object's mesh file and how to load it: --mesh, else --meshes, else the sample's own (metres,
/// z up, as a labels folder writes it).
fs::path MeshFileOf(const LabelSample& s, const Flags& f, const MeshLoadOptions& user_load, const fs::path& manifest,
                    MeshLoadOptions* load) {
  if (!f.mesh.empty()) {
    *load = user_load;
    return f.mesh;
  }
  if (!f.meshes.empty()) {
    *load = user_load;
    return FindMeshIn(f.meshes, s.object);
  }
  if (!s.mesh.empty()) return s.path_of(s.mesh);
  throw InputError(manifest, "sample " + s.id + " names no mesh: give --mesh or --meshes");
}

/// One SimObject per object and one gripper per name (--gripper replacing the samples' own). The
/// objects are loaded on the threads (a 100-object dataset's meshes and hulls were a seventh of the
/// command), after every sample's mesh file is resolved; a load error is the first object's, in the
/// samples' order, whatever the threads.
void LoadObjectsAndGrippers(std::vector<LabelSample>* samples, const Flags& f, const ValidateLabelsOptions& opts,
                            const MeshLoadOptions& user_load, const fs::path& manifest, int threads,
                            std::map<std::string, SimObject>* objects, std::map<std::string, GripperModel>* grippers) {
  struct ToLoad {
    std::string object;
    fs::path mesh_file;
    MeshLoadOptions load;
  };
  std::vector<ToLoad> to_load;
  std::set<std::string> seen;
  for (auto& s : *samples) {
    if (!f.gripper.empty()) s.gripper = f.gripper;
    if (!grippers->count(s.gripper))
      (*grippers)[s.gripper] = LoadGripper(FindGripperFile(s.gripper.empty() ? "robotiq_2f85" : s.gripper));
    if (!seen.insert(s.object).second) continue;
    ToLoad t{s.object, {}, {}};
    t.mesh_file = MeshFileOf(s, f, user_load, manifest, &t.load);
    to_load.push_back(std::move(t));
  }
  std::vector<SimObject> loaded(to_load.size());
  std::vector<std::exception_ptr> errors(to_load.size());
  ParallelFor(to_load.size(), threads, [&](size_t k) {
    const ToLoad& t = to_load[k];
    try {
      SimObjectOptions oo = opts.sim.object;
      // The mass evaluate simulates too: the mesh stage's mesh.json, unless --mass says otherwise.
      if (!(oo.mass_kg > 0)) oo.mass_kg = PipelineMass(t.mesh_file);
      try {
        loaded[k] = MakeSimObject(LoadMesh(t.mesh_file, t.load), oo);
      } catch (const ValueError& e) {
        throw InputError(t.mesh_file, e.what());
      }
    } catch (...) {
      errors[k] = std::current_exception();
    }
  });
  for (size_t k = 0; k < to_load.size(); ++k) {
    if (errors[k]) std::rethrow_exception(errors[k]);
    (*objects)[to_load[k].object] = std::move(loaded[k]);
  }
}

/// One line per object, then the first 20 samples that fail or are pose outliers.
void PrintReport(const ValidateLabelsResult& r) {
  for (const auto& o : r.objects)
    std::printf("validate-labels: %-20s %zu/%zu lift (%.1f%%) from %zu distinct grasps%s\n", o.object.c_str(),
                o.successes, o.samples, 100.0 * o.successes / std::max<size_t>(1, o.samples), o.trials,
                o.consistent ? "" : "  <- LABEL BUG: its samples disagree");
  size_t listed = 0;
  for (const auto& c : r.samples) {
    if (c.success && !c.pose_outlier) continue;
    if (listed++ < 20)
      std::printf("  %s %s: %s%s\n", c.object.c_str(), c.id.c_str(), c.success ? "lifts" : c.reason.c_str(),
                  c.pose_outlier ? (" (grasp " + std::to_string(c.pose_error_m * 1000).substr(0, 6) + " mm / " +
                                    std::to_string(c.pose_error_deg).substr(0, 5) + " deg off the exemplar)")
                                       .c_str()
                                 : "");
  }
  if (listed > 20) std::printf("  ... %zu more (see --out)\n", listed - 20);
}

/// validate_labels.json: every object's summary and every sample's check.
nlohmann::json ReportJson(const ValidateLabelsResult& r, const fs::path& manifest, const fs::path& out,
                          uint64_t seed) {
  nlohmann::json j;
  j["consistent"] = r.consistent;
  j["objects"] = nlohmann::json::array();
  for (const auto& o : r.objects)
    j["objects"].push_back({{"object", o.object}, {"samples", o.samples}, {"successes", o.successes},
                            {"success_rate", double(o.successes) / std::max<size_t>(1, o.samples)},
                            {"distinct_grasps", o.trials}, {"pose_outliers", o.pose_outliers},
                            {"consistent", o.consistent}});
  j["samples"] = nlohmann::json::array();
  for (const auto& c : r.samples)
    j["samples"].push_back({{"id", c.id}, {"object", c.object}, {"success", c.success}, {"reason", c.reason},
                            {"pose_error_m", c.pose_error_m}, {"pose_error_deg", c.pose_error_deg},
                            {"pose_outlier", c.pose_outlier}});
  j["manifest"] = PathRelativeToHolder(manifest, out);
  j["seed"] = seed;
  return j;
}

int Run(const Flags& f, const CommonFlags& common) {
  WithMeshLoad<ValidateLabelsOptions> resolved;
  ResolveOptions(common, &resolved);
  if (auto why = resolved.Check(); !why.empty()) throw UsageError(why);
  const ValidateLabelsOptions& opts = resolved.stage;
  const MeshLoadOptions& user_load = resolved.mesh;
  fs::path manifest(f.labels);
  std::error_code ec;
  if (fs::is_directory(manifest, ec)) manifest /= "manifest.jsonl";
  std::vector<LabelSample> samples = ReadSamples(f, manifest, common.threads);
  std::map<std::string, SimObject> objects;
  std::map<std::string, GripperModel> grippers;
  LoadObjectsAndGrippers(&samples, f, opts, user_load, manifest, common.threads, &objects, &grippers);
  const ValidateLabelsResult r =
      ValidateLabels(samples, objects, grippers, opts, common.seed, common.threads, MakeProgressBar(common.quiet));

  PrintReport(r);
  if (!f.out.empty()) {
    const fs::path out(f.out);
    // The options first: the report is the recipe's file target, so it appears last.
    WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "validate-labels",
                         OptionsToYaml(resolved), common);
    WriteJsonFile(out, ReportJson(r, manifest, out, common.seed));
  }
  size_t ok = 0;
  for (const auto& c : r.samples) ok += c.success;
  std::printf("validate-labels: %zu/%zu samples lift over %zu objects%s\n", ok, r.samples.size(), r.objects.size(),
              r.consistent ? ", labels consistent" : "");
  if (!r.consistent)
    throw WorkError("label bug: samples of one object disagree (every label derives from one exemplar)");
  return 0;
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<Flags>();
  app->add_option("--labels", f->labels, "labels folder (or merged dataset) with manifest.jsonl, or the manifest")
      ->required();
  app->add_option("--mesh", f->mesh, "the object's mesh, for every sample [default: each sample's own mesh]");
  app->add_option("--meshes", f->meshes, "folder of meshes, <object>.ply or <object>/mesh.ply");
  app->add_option("--gripper", f->gripper, "gripper name or YAML file [default: each sample's gripper]");
  app->add_option("--robot-cam", f->robot_cam,
                  "JSON file with T_robot_cam (gravity along -z of the robot) for samples that carry none");
  app->add_option("--out", f->out, "write the full report (every sample) to this JSON file");
  const auto infos = DescribeOptions(WithMeshLoad<ValidateLabelsOptions>{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--scale", "mesh.scale", infos);  // of --mesh/--meshes, not the samples' own
  AddOptionFlag(app, common, "--up", "mesh.up", infos);
  AddOptionFlag(app, common, "--mass", "sim.object.mass_kg", infos);
  AddOptionFlag(app, common, "--density", "sim.object.density_kg_m3", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int { return Run(*f, *common); };
}

}  // namespace
GF_REGISTER_COMMAND("validate-labels", "execute every label in simulation; report success per object and label bugs",
                    Setup);
}  // namespace gf::cli
