#include "runtime/evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/transform.h"
#include "io/mesh_io.h"
#include "runtime/registration.h"

namespace fs = std::filesystem;

namespace gf {

InferInputs InferInputsFromSample(const nlohmann::json& s, const fs::path& manifest) {
  const fs::path base = manifest.parent_path();
  return WithJsonErrors(manifest, [&] {
    InferInputs in;
    const PinholeCamera cam = CameraFromJson(s.at("intrinsics"));
    in.image = LoadRgbdImage(base / s.at("gray").get<std::string>(), base / s.at("depth").get<std::string>(),
                             base / s.at("mask").get<std::string>(), s.at("depth_scale").get<double>(), cam);
    in.image.source = manifest.string() + ":" + s.at("id").get<std::string>();
    in.T_cam_obj_true = TransformFromJson(s.at("T_cam_obj"));
    in.T_cam_grasp_label = TransformFromJson(s.at("T_cam_grasp"));
    // The rig: T_cam_obj = T_cam_table * Rz(turntable) (T_table_obj is the identity for labels).
    in.T_cam_table = *in.T_cam_obj_true * RotZ(-s.value("turntable_deg", 0.0) * M_PI / 180);
    return in;
  });
}

void EvaluateOptions::Serialize(OptionsVisitor* v) {
  v->Visit("proposals", &proposals, "proposals compared: gpnet, naive, library, file");
  v->Visit("refines", &refines, "refinements compared: none, visible, srnet, library, srnet+orient");
  v->Visit("split", &split, "samples of this split (empty = all)");
  v->Visit("max_samples", &max_samples, "at most this many samples (0 = all)");
  v->Visit("infer", &infer, "inference options (proposal/refine set per combination)");
  v->Visit("physics", &physics, "execute every final grasp in the simulator and report success rates");
  v->Visit("sim", &sim, "simulation of the grasps (physics)");
}

std::string EvaluateOptions::Check() const {
  if (proposals.empty() || refines.empty()) return "proposals and refines must not be empty";
  if (max_samples < 0) return "max_samples must be >= 0";
  if (physics)
    if (auto why = sim.Check(); !why.empty()) return why;
  for (const auto& p : proposals)
    for (const auto& r : refines) {
      InferOptions o = infer;
      o.proposal = p;
      o.refine = r;
      if (auto why = o.Check(); !why.empty()) return why;
    }
  return "";
}

namespace {
double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The pipeline's mass for a mesh: mesh.json beside it (mesh stage) or one folder up (labels/mesh.ply).
double MassBeside(const fs::path& mesh) {
  for (const fs::path& j : {mesh.parent_path() / "mesh.json", mesh.parent_path().parent_path() / "mesh.json"}) {
    std::error_code ec;
    if (!fs::is_regular_file(j, ec)) continue;
    const nlohmann::json m = ReadJsonFile(j);  // a corrupt file is an InputError naming it
    if (!m.contains("mass_kg")) continue;
    if (!m["mass_kg"].is_number() || !(m["mass_kg"].get<double>() > 0))
      throw InputError(j, "mass_kg must be a positive number");
    return m["mass_kg"];
  }
  return 0;
}

struct PhysicsTrial {
  std::string key;  // "proposal + refine"
  size_t object = 0;
  Eigen::Isometry3d T_obj_grasp;
  size_t row = 0;
  TrialResult result;
};
}  // namespace

EvaluateResult EvaluateManifest(const fs::path& manifest, InferInputs shared, const EvaluateOptions& o,
                                const ProgressFn& progress, int threads) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  std::vector<nlohmann::json> samples;
  auto all = ReadManifest(manifest);
  if (all.empty()) throw InputError(manifest, "no samples");
  for (auto& s : all)
    if (o.split.empty() || s.value("split", "") == o.split) samples.push_back(std::move(s));
  if (o.max_samples > 0 && int(samples.size()) > o.max_samples) samples.resize(o.max_samples);
  if (samples.empty()) throw InputError(manifest, "no samples in split '" + o.split + "'");
  struct Acc {
    std::vector<double> t, r, ms, align_t, align_r;
  };
  std::map<std::string, Acc> acc;
  nlohmann::json rows = nlohmann::json::array();
  size_t done = 0;
  std::vector<SimObject> sim_objects;
  std::vector<std::vector<Eigen::Isometry3d>> symmetries;  // per sim object
  std::map<std::string, size_t> sim_object_of;  // mesh path -> index
  std::vector<PhysicsTrial> trials;
  for (const auto& s : samples) {
    InferInputs in = InferInputsFromSample(s, manifest);
    size_t object = 0;
    if (o.physics) {
      if (!s.contains("mesh") || !s["mesh"].is_string())
        throw InputError(manifest, "sample " + s.value("id", "?") + " names no mesh (needed for physics; --set physics=false)");
      const fs::path mesh = manifest.parent_path() / s["mesh"].get<std::string>();
      auto it = sim_object_of.find(mesh.string());
      if (it == sim_object_of.end()) {
        SimObjectOptions so = o.sim.object;
        if (!(so.mass_kg > 0)) so.mass_kg = MassBeside(mesh);
        try {
          sim_objects.push_back(MakeSimObject(LoadMesh(mesh), so));
          symmetries.push_back(ModelSymmetries(SampleMeshSurface(sim_objects.back().mesh, 4000, 0)));
        } catch (const std::invalid_argument& e) {
          throw InputError(mesh, e.what());
        }
        it = sim_object_of.emplace(mesh.string(), sim_objects.size() - 1).first;
      }
      object = it->second;
    }
    in.gpnet = shared.gpnet;
    in.srnet = shared.srnet;
    in.gripper = shared.gripper;
    // Without --mesh/--exemplar, each sample's own: its mesh and its T_obj_grasp (the exemplar all of
    // an object's labels derive from), so a merged dataset of many objects evaluates as well.
    in.library_mesh = shared.library_mesh ? shared.library_mesh : (o.physics ? &sim_objects[object].mesh : nullptr);
    in.T_obj_exemplar = shared.T_obj_exemplar;
    if (!in.T_obj_exemplar && s.contains("T_obj_grasp")) in.T_obj_exemplar = TransformFromJson(s["T_obj_grasp"]);
    in.seed = shared.seed;
    for (const auto& p : o.proposals)
      for (const auto& r : o.refines) {
        InferOptions io = o.infer;
        io.proposal = p;
        io.refine = r;
        const InferResult res = RunInfer(in, io);
        const auto& L = *in.T_cam_grasp_label;
        const double t = (res.T_cam_grasp.translation() - L.translation()).norm();
        // A parallel-jaw grasp is the same grasp turned half way about its approach axis.
        const double deg = std::min(RotationAngle(res.T_cam_grasp.linear(), L.linear()),
                                    RotationAngle(res.T_cam_grasp.linear() * RotZ(M_PI).linear(), L.linear())) *
                           180 / M_PI;
        Acc& a = acc[p + " + " + r];
        a.t.push_back(t);
        a.r.push_back(deg);
        a.ms.push_back(res.stage_ms.back().second);
        for (const auto* al : {&res.srnet_alignment, &res.library_alignment})
          if (*al) {
            // Up to the object's symmetries when its mesh is known (physics on).
            const PoseError e = SymmetricPoseError((*al)->T_cam_obj, *in.T_cam_obj_true,
                                                   o.physics ? symmetries[object] : std::vector<Eigen::Isometry3d>{Eigen::Isometry3d::Identity()});
            a.align_t.push_back(e.t_m);
            a.align_r.push_back(e.r_deg);
          }
        rows.push_back({{"id", s.value("id", "")}, {"proposal", p}, {"refine", r}, {"t_err_m", t}, {"r_err_deg", deg}});
        if (o.physics)
          trials.push_back({p + " + " + r, object, in.T_cam_obj_true->inverse() * res.T_cam_grasp, rows.size() - 1, {}});
      }
    Report(progress, ++done, samples.size(), "evaluate");
  }
  // Physics after inference: the trials run in parallel, each from Rng(seed, {its index}).
  std::atomic<size_t> simulated{0};
  ParallelFor(trials.size(), threads, [&](size_t i) {
    PhysicsTrial& tr = trials[i];
    tr.result = SimulateGrasp(sim_objects[tr.object], tr.T_obj_grasp, shared.gripper, o.sim, shared.seed, i);
    Report(progress, ++simulated, trials.size(), "physics");
  });
  struct Outcomes {
    int trials = 0, successes = 0;
    std::map<std::string, int> reasons;
  };
  std::map<std::string, Outcomes> physics;
  for (const auto& tr : trials) {
    Outcomes& oc = physics[tr.key];
    ++oc.trials;
    oc.successes += tr.result.success;
    if (!tr.result.success) ++oc.reasons[tr.result.reason];
    rows[tr.row]["success"] = tr.result.success;
    if (!tr.result.success) rows[tr.row]["failure"] = tr.result.reason;
  }

  EvaluateResult out;
  out.samples = int(samples.size());
  std::ostringstream md;
  md << "# graspforge evaluate: " << manifest.string() << "\n\n" << samples.size() << " samples (split "
     << (o.split.empty() ? "all" : o.split) << ")\n\n| proposal + refine | median t error (mm) | median R error (deg) | "
     << "median alignment error (mm / deg) | median time (ms) | grasp success in physics |\n|---|---|---|---|---|---|\n";
  nlohmann::json summary = nlohmann::json::object();
  for (const auto& [k, a] : acc) {
    summary[k] = {{"median_t_err_m", Median(a.t)}, {"median_r_err_deg", Median(a.r)}, {"median_ms", Median(a.ms)},
                  {"median_align_t_err_m", Median(a.align_t)}, {"median_align_r_err_deg", Median(a.align_r)}};
    std::string success = "-";
    if (physics.count(k)) {
      const Outcomes& oc = physics[k];
      summary[k]["physics"] = {{"trials", oc.trials}, {"successes", oc.successes},
                               {"success_rate", oc.trials ? double(oc.successes) / oc.trials : 0.0},
                               {"failures", oc.reasons}};
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.1f%% (%d/%d)", oc.trials ? 100.0 * oc.successes / oc.trials : 0.0,
                    oc.successes, oc.trials);
      success = buf;
    }
    char line[320];
    std::snprintf(line, sizeof line, "| %s | %.1f | %.1f | %s | %.1f | %s |\n", k.c_str(), Median(a.t) * 1000, Median(a.r),
                  a.align_t.empty() ? "-" : (std::to_string(Median(a.align_t) * 1000).substr(0, 5) + " / " +
                                             std::to_string(Median(a.align_r)).substr(0, 5)).c_str(),
                  Median(a.ms), success.c_str());
    md << line;
  }
  out.report = {{"manifest", manifest.string()}, {"samples", samples.size()}, {"summary", summary}, {"results", rows},
                {"physics", o.physics ? nlohmann::json{{"trials", trials.size()}, {"seed", shared.seed},
                                                       {"gripper", shared.gripper.name}}
                                      : nlohmann::json("not run (physics=false)")}};
  out.markdown = md.str();
  return out;
}

}  // namespace gf
