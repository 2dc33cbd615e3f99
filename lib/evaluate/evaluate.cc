#include "evaluate/evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <iterator>
#include <sstream>

#include "core/error.h"
#include "core/grasp_frame.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/statistics.h"
#include "core/stored_path.h"
#include "core/transform.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "io/png_writer.h"
#include "io/symmetries.h"
#include "runtime/registration.h"
#include "runtime/sample_inputs.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

namespace gf {

void EvaluateOptions::Serialize(OptionsVisitor* v) {
  v->Visit("proposals", &proposals, "proposals compared: gpnet, naive, library, file");
  v->Visit("refines", &refines, "refinements compared: none, visible, srnet, library, srnet+orient");
  v->Visit("split", &split, "samples of these splits, comma-separated (test,val: the paper's protocol; empty = all)");
  v->Visit("max_samples", &max_samples, "at most this many samples (0 = all)", AtLeast(0));
  v->Visit("max_per_object", &max_per_object, "at most this many samples per object and split, evenly spaced (0 = all)", AtLeast(0));
  v->Visit("infer", &infer, "inference options (proposal/refine set per combination)");
  v->Visit("physics", &physics, "execute every final grasp in the simulator and report success rates");
  v->Visit("sim", &sim, "simulation of the grasps (physics)");
  v->Visit("pose_table", &pose_table,
           "also success per system and object pose (turntable angle): the shoe experiments' Tables I-II");
}

std::string EvaluateOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (proposals.empty() || refines.empty()) return "proposals and refines must not be empty";
  if (physics)
    if (auto why = sim.Check(); !why.empty()) return why;
  for (const auto& p : proposals)
    if (!ParseEnum(kProposalNames, p)) return "proposals: unknown proposal '" + p + "' (gpnet, naive, library, file, gpd)";
  for (const auto& r : refines)
    if (!ParseEnum(kRefineNames, r))
      return "refines: unknown refinement '" + r + "' (none, visible, srnet, library, srnet+orient)";
  if (auto why = infer.Check(); !why.empty()) return "infer." + why;
  return "";
}

Rate WilsonRate(int successes, int trials, double z) {
  Rate r;
  r.successes = successes;
  r.trials = trials;
  if (trials == 0) return r;
  const double n = trials, p = successes / n, z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n);
  r.lo = std::max(0.0, centre - half);
  r.hi = std::min(1.0, centre + half);
  return r;
}

namespace {
std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// The samples evaluated: those of the chosen splits, at most max_per_object of each object and split
// (evenly spaced, so that a subset still covers the turntable), at most max_samples in all.
std::vector<LabelSample> SelectSamples(const fs::path& manifest, const EvaluateOptions& o) {
  auto all = ReadLabelManifest(manifest);
  if (all.empty()) throw InputError(manifest, "no samples");
  const std::vector<std::string> splits = SplitList(o.split);
  std::map<std::pair<std::string, std::string>, std::vector<size_t>> groups;  // (split, object) -> lines
  std::vector<std::pair<std::string, std::string>> order;
  for (size_t i = 0; i < all.size(); ++i) {
    const std::string& split = all[i].split;
    if (!splits.empty() && std::find(splits.begin(), splits.end(), split) == splits.end()) continue;
    const auto key = std::make_pair(split, all[i].object);
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(i);
  }
  std::vector<size_t> keep;
  for (const auto& [key, lines] : groups) {
    const size_t n = lines.size(), m = o.max_per_object > 0 ? std::min(n, size_t(o.max_per_object)) : n;
    for (size_t k = 0; k < m; ++k) keep.push_back(lines[k * n / m]);
  }
  std::sort(keep.begin(), keep.end());
  if (o.max_samples > 0 && int(keep.size()) > o.max_samples) keep.resize(o.max_samples);
  std::vector<LabelSample> samples;
  for (size_t i : keep) samples.push_back(std::move(all[i]));
  if (samples.empty()) throw InputError(manifest, "no samples in split '" + o.split + "'");
  return samples;
}

// One final grasp to execute in physics, and where its outcome goes in report.json.
struct PhysicsTrial {
  std::string key;  // "proposal + refine"
  std::string object;
  size_t sim_object = 0;
  Eigen::Isometry3d T_obj_grasp;
  size_t row = 0;
  TrialResult result;
  bool no_grasp = false;  ///< the system proposed nothing: a failure without a simulation
  int pose_deg = 0;       ///< the sample's turntable angle, rounded: the object's pose on the table
  uint64_t trial_id = 0;  ///< the physics perturbation's stream: the sample's, whichever system
};

int PoseDeg(const LabelSample& s) { return int(((std::lround(s.turntable_or_zero()) % 360) + 360) % 360); }

// Table III's row names, as the paper writes them.
std::string SystemName(const std::string& key, const EvaluateOptions& o) {
  static const std::map<std::string, std::string> names{
      {"gpnet", "GPNet"}, {"naive", "Naive"}, {"library", "Library"}, {"file", "File"},
      {"gpd", "GPD candidates, geometric ranking"}, {"none", "None"}, {"visible", "Visible"},
      {"srnet", "SRNet"}, {"srnet+orient", "SRNet+orient"}};
  const size_t plus = key.find(" + ");
  const std::string p = key.substr(0, plus), r = key.substr(plus + 3);
  auto name = [&](const std::string& k) { return names.count(k) ? names.at(k) : k; };
  std::string proposal = name(p), refine = name(r);
  const bool oracle = o.infer.library_pose == LibraryPose::kTruth;
  if (p == "library" && oracle) proposal += " (true pose, oracle)";
  if (r == "library" && oracle) refine += " (true pose, oracle)";
  return proposal + " + " + refine;
}

// The paper's row order of Table III first, then the other combinations as evaluated.
std::vector<std::string> TableOrder(const std::vector<std::string>& keys) {
  static const std::vector<std::string> paper{
      "naive + visible", "gpd + none", "library + visible", "library + none", "naive + srnet", "gpnet + none",
      "gpnet + visible", "gpnet + srnet", "gpnet + library", "library + srnet"};
  std::vector<std::string> out;
  for (const auto& k : paper)
    if (std::find(keys.begin(), keys.end(), k) != keys.end()) out.push_back(k);
  for (const auto& k : keys)
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  return out;
}

struct Outcomes {
  int trials = 0, successes = 0;
  std::map<std::string, int> reasons;
};

std::string Percent(const Rate& r) {
  return fmt::format("{:.0f} [{:.0f}, {:.0f}]", 100 * r.rate(), 100 * r.lo, 100 * r.hi);
}

nlohmann::json RateJson(const Rate& r) {
  return {{"successes", r.successes}, {"trials", r.trials}, {"rate", r.rate()}, {"ci95", {r.lo, r.hi}}};
}

std::string ReasonsText(const std::map<std::string, int>& reasons) {
  std::vector<std::pair<int, std::string>> v;
  for (const auto& [why, n] : reasons) v.emplace_back(-n, why);
  std::sort(v.begin(), v.end());
  std::string s;
  for (const auto& [n, why] : v) s += (s.empty() ? "" : ", ") + why + " " + std::to_string(-n);
  return s.empty() ? "-" : s;
}

// Horizontal bars of each system's total success with its 95% interval.
std::string ChartPng(const std::vector<std::pair<std::string, Rate>>& bars) {
  const int row_h = 28, left = 420, width = 900, bar_w = width - left - 40, top = 40;
  cv::Mat img(top + row_h * int(bars.size()) + 40, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(img, "grasp success in physics (total, 95% Wilson interval)", {10, 25}, font, 0.55, {0, 0, 0}, 1, cv::LINE_AA);
  for (int pct = 0; pct <= 100; pct += 25) {
    const int x = left + bar_w * pct / 100;
    cv::line(img, {x, top - 5}, {x, top + row_h * int(bars.size())}, {210, 210, 210}, 1);
    cv::putText(img, std::to_string(pct) + "%", {x - 12, top + row_h * int(bars.size()) + 20}, font, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
  }
  for (size_t i = 0; i < bars.size(); ++i) {
    const int y = top + row_h * int(i);
    const Rate& r = bars[i].second;
    cv::putText(img, bars[i].first, {10, y + 18}, font, 0.42, {0, 0, 0}, 1, cv::LINE_AA);
    cv::rectangle(img, {left, y + 5}, {left + int(bar_w * r.rate()), y + row_h - 5}, {180, 120, 40}, cv::FILLED);
    const int xl = left + int(bar_w * r.lo), xh = left + int(bar_w * r.hi), ym = y + row_h / 2;
    cv::line(img, {xl, ym}, {xh, ym}, {0, 0, 0}, 1);
    cv::line(img, {xl, ym - 5}, {xl, ym + 5}, {0, 0, 0}, 1);
    cv::line(img, {xh, ym - 5}, {xh, ym + 5}, {0, 0, 0}, 1);
  }
  return EncodePngFast(img);
}

// Table III's columns: the objects in order of first appearance, those of the first split listed
// (the held-out object) first.
std::vector<std::string> ObjectOrder(const std::vector<LabelSample>& samples, const std::string& split) {
  const std::vector<std::string> split_order = SplitList(split);
  auto split_rank = [&](const LabelSample& s) {
    return std::find(split_order.begin(), split_order.end(), s.split) - split_order.begin();
  };
  std::vector<std::pair<long, std::string>> seen;
  for (const auto& s : samples)
    if (std::none_of(seen.begin(), seen.end(), [&](const auto& e) { return e.second == s.object; }))
      seen.emplace_back(split_rank(s), s.object);
  std::stable_sort(seen.begin(), seen.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> objects;
  for (const auto& e : seen) objects.push_back(e.second);
  return objects;
}

// The meshes the trials run on, each loaded once: the simulated object, and the symmetries its
// alignment errors are taken up to.
struct SimScene {
  std::vector<SimObject> objects;
  std::vector<std::vector<Eigen::Isometry3d>> symmetries;
  std::map<std::string, size_t> index_of;  // mesh path -> index
};

// The sample's mesh in `scene` (loaded on first use), its mass as EvaluateOptions::physics says.
size_t SimObjectOf(const LabelSample& s, const fs::path& manifest, const SimObjectOptions& options,
                   SimScene* scene) {
  if (s.mesh.empty())
    throw InputError(manifest, "sample " + s.id + " names no mesh (needed for physics; --set physics=false)");
  const fs::path mesh = s.path_of(s.mesh);
  if (const auto it = scene->index_of.find(mesh.string()); it != scene->index_of.end()) return it->second;
  SimObjectOptions so = options;
  if (!(so.mass_kg > 0)) so.mass_kg = PipelineMass(mesh);
  try {
    scene->objects.push_back(MakeSimObject(LoadMesh(mesh), so));
    scene->symmetries.push_back(ModelSymmetries(SampleMeshSurface(scene->objects.back().mesh, 4000, 0)));
  } catch (const ValueError& e) {
    throw InputError(mesh, e.what());
  }
  return scene->index_of.emplace(mesh.string(), scene->objects.size() - 1).first->second;
}

// Without --mesh/--exemplar, each sample's own: its mesh and its T_obj_grasp (the exemplar all of an
// object's labels derive from), so a merged dataset of many objects evaluates as well.
void AddSharedInputs(const LabelSample& s, const InferInputs& shared, const TriMesh* sample_mesh, InferInputs* in) {
  in->gpnet = shared.gpnet;
  in->srnet = shared.srnet;
  in->gripper = shared.gripper;
  in->library_mesh = shared.library_mesh ? shared.library_mesh : sample_mesh;
  in->T_obj_exemplar = shared.T_obj_exemplar;
  if (!in->T_obj_exemplar && s.T_obj_grasp) in->T_obj_exemplar = s.T_obj_grasp;
  in->seed = shared.seed;
}

// Per system: errors against the labels, inference times, and the errors of its alignments.
struct SystemErrors {
  std::vector<double> t, r, ms, align_t, align_r;
};

// What the inference pass gathers for the physics pass and the report.
struct Evaluation {
  std::map<std::string, SystemErrors> errors;  // per system ("proposal + refine")
  std::vector<std::string> keys;               // the systems in order of evaluation
  nlohmann::json rows = nlohmann::json::array();  // report.json "results", one per sample and system
  std::vector<PhysicsTrial> trials;
  SimScene scene;
  /// The symmetries samples state (manifest `symmetries`, from a BOP models_info.json), expanded;
  /// keyed by their JSON text.
  std::map<std::string, std::vector<Eigen::Isometry3d>> stated_symmetries;

  SystemErrors& System(const std::string& key) {
    if (!errors.count(key)) keys.push_back(key);
    return errors[key];
  }
};

// One system on one sample: its errors against the label and, with physics, its trial.
void EvaluateSystem(const LabelSample& s, const InferInputs& in, size_t object, const std::string& proposal,
                    const std::string& refine, const EvaluateOptions& o,
                    const std::vector<Eigen::Isometry3d>* stated_symmetries, Evaluation* ev) {
  InferOptions io = o.infer;
  io.proposal = *ParseEnum(kProposalNames, proposal);  // names checked by EvaluateOptions::Check
  io.refine = *ParseEnum(kRefineNames, refine);
  const std::string key = proposal + " + " + refine;
  const auto fail_trial = [&](const std::string& failure, const char* error) {
    ev->System(key);
    ev->rows.push_back({{"id", s.id}, {"object", s.object}, {"proposal", proposal}, {"refine", refine},
                        {"success", false}, {"failure", failure}, {"error", error}});
    if (o.physics) {
      PhysicsTrial tr{key, s.object, object, Eigen::Isometry3d::Identity(), ev->rows.size() - 1, {}};
      tr.no_grasp = true;
      tr.pose_deg = PoseDeg(s);
      tr.trial_id = HashString(s.id);
      tr.result.reason = failure;
      ev->trials.push_back(tr);
    }
  };
  InferResult res;
  try {
    res = RunInfer(in, io);
  } catch (const WorkError& e) {
    // A system that finds no grasp on this view (GPD with no surviving hand) fails the trial.
    fail_trial("no_grasp", e.what());
    return;
  } catch (const NetworkOutputError& e) {
    // A network that outputs NaN or infinity on one view fails that trial; the others still count.
    fail_trial("network_output", e.what());
    return;
  }
  const auto& L = *in.T_cam_grasp_label;
  const double t = (res.T_cam_grasp.translation() - L.translation()).norm();
  const double deg = GraspRotationDistance(res.T_cam_grasp.linear(), L.linear()) * 180 / M_PI;
  SystemErrors& a = ev->System(key);
  a.t.push_back(t);
  a.r.push_back(deg);
  a.ms.push_back(res.stage_ms.back().second);
  // Up to the object's symmetries: those the sample states, else its mesh's when known (physics on).
  const std::vector<Eigen::Isometry3d> identity{Eigen::Isometry3d::Identity()};
  const auto& symmetries =
      stated_symmetries ? *stated_symmetries : o.physics ? ev->scene.symmetries[object] : identity;
  for (const auto* al : {&res.srnet_alignment, &res.library_alignment})
    if (*al) {
      const PoseError e = SymmetricPoseError((*al)->T_cam_obj, *in.T_cam_obj_true, symmetries);
      a.align_t.push_back(e.t_m);
      a.align_r.push_back(e.r_deg);
    }
  nlohmann::json row{{"id", s.id}, {"object", s.object}, {"proposal", proposal},
                     {"refine", refine}, {"t_err_m", t}, {"r_err_deg", deg}};
  if (res.snap) row["snap"] = res.snap->how;
  ev->rows.push_back(row);
  if (o.physics)
    ev->trials.push_back(
        {key, s.object, object, in.T_cam_obj_true->inverse() * res.T_cam_grasp, ev->rows.size() - 1, {}, false,
         PoseDeg(s), HashString(s.id)});
}

// The symmetries sample `s` states (its manifest `symmetries`), expanded once per distinct set; null
// when it states none.
const std::vector<Eigen::Isometry3d>* StatedSymmetries(const LabelSample& s, const fs::path& manifest, Evaluation* ev) {
  if (!s.extra.contains("symmetries")) return nullptr;
  const std::string key = s.extra["symmetries"].dump();
  auto it = ev->stated_symmetries.find(key);
  if (it == ev->stated_symmetries.end()) {
    try {
      it = ev->stated_symmetries.emplace(key, ExpandSymmetries(SymmetriesFromJson(s.extra["symmetries"]))).first;
    } catch (const ValueError& e) {
      throw InputError(manifest, "sample " + s.id + ": " + e.what());
    }
  }
  return &it->second;
}

// The inference pass: every system on every sample, in manifest order.
Evaluation InferAll(const std::vector<LabelSample>& samples, const fs::path& manifest, const InferInputs& shared,
                    const EvaluateOptions& o, const ProgressFn& progress) {
  Evaluation ev;
  size_t done = 0;
  for (const auto& s : samples) {
    InferInputs in = InferInputsFromSample(s, manifest);
    const size_t object = o.physics ? SimObjectOf(s, manifest, o.sim.object, &ev.scene) : 0;
    AddSharedInputs(s, shared, o.physics ? &ev.scene.objects[object].mesh : nullptr, &in);
    for (const auto& p : o.proposals)
      for (const auto& r : o.refines) EvaluateSystem(s, in, object, p, r, o, StatedSymmetries(s, manifest, &ev), &ev);
    Report(progress, ++done, samples.size(), "evaluate");
  }
  return ev;
}

// Physics after inference: the trials run in parallel. Every system's trial on one view draws the same
// perturbation (Rng(seed, {the sample id's hash})): the systems are compared on common random
// numbers, so that a refinement that leaves a grasp where it is gets its proposal's outcome, a
// difference between two systems is a difference between their grasps, and a system's outcomes do not
// change with the systems evaluated beside it (a trial's index did).
void RunTrials(const InferInputs& shared, const SimOptions& sim, const ProgressFn& progress, int threads,
               Evaluation* ev) {
  std::atomic<size_t> simulated{0};
  ParallelFor(ev->trials.size(), threads, [&](size_t i) {
    PhysicsTrial& tr = ev->trials[i];
    if (tr.no_grasp) return;
    tr.result = SimulateGrasp(ev->scene.objects[tr.sim_object], tr.T_obj_grasp, shared.gripper, sim, shared.seed, tr.trial_id);
    Report(progress, ++simulated, ev->trials.size(), "physics");
  });
}

struct PhysicsTally {
  std::map<std::string, Outcomes> per_system;
  std::map<std::pair<std::string, std::string>, Outcomes> per_object;  // per (system, object)
  std::map<std::pair<std::string, int>, Outcomes> per_pose;            // per (system, pose in deg)
};

// Counts the outcomes per system and per system and object, and writes each into its result row.
PhysicsTally TallyTrials(const std::vector<PhysicsTrial>& trials, nlohmann::json* rows) {
  PhysicsTally tally;
  for (const auto& tr : trials) {
    for (Outcomes* oc :
         {&tally.per_system[tr.key], &tally.per_object[{tr.key, tr.object}], &tally.per_pose[{tr.key, tr.pose_deg}]}) {
      ++oc->trials;
      oc->successes += tr.result.success;
      if (!tr.result.success) ++oc->reasons[tr.result.reason];
    }
    (*rows)[tr.row]["success"] = tr.result.success;
    if (!tr.no_grasp) (*rows)[tr.row]["lifted_m"] = tr.result.lifted_m;
    if (!tr.result.success) (*rows)[tr.row]["failure"] = tr.result.reason;
  }
  return tally;
}

const Outcomes& OutcomesOf(const PhysicsTally& tally, const std::string& key) {
  static const Outcomes none;
  const auto it = tally.per_system.find(key);
  return it == tally.per_system.end() ? none : it->second;
}

// report.json "summary": median errors and times per system, and its physics outcomes.
nlohmann::json SummaryJson(const std::vector<std::string>& order, const Evaluation& ev, const PhysicsTally& tally) {
  nlohmann::json summary = nlohmann::json::object();
  for (const auto& k : order) {
    const SystemErrors& a = ev.errors.at(k);
    summary[k] = {{"median_t_err_m", Median(a.t)}, {"median_r_err_deg", Median(a.r)}, {"median_ms", Median(a.ms)},
                  {"median_align_t_err_m", Median(a.align_t)}, {"median_align_r_err_deg", Median(a.align_r)}};
    if (tally.per_system.count(k)) {
      const Outcomes& oc = tally.per_system.at(k);
      const Rate r = WilsonRate(oc.successes, oc.trials);
      summary[k]["physics"] = {{"trials", oc.trials}, {"successes", oc.successes}, {"success_rate", r.rate()},
                               {"ci95", {r.lo, r.hi}}, {"failures", oc.reasons}};
    }
  }
  return summary;
}

// Table III: success (%) per system and object, the test object first, with 95% Wilson intervals, as
// Markdown (appended to `md`), as report.json "table3" and as the chart.
void AddTableIII(const std::vector<std::string>& order, const std::vector<std::string>& objects,
                 const PhysicsTally& tally, const EvaluateOptions& o, std::string* md, EvaluateResult* out) {
  auto md_out = std::back_inserter(*md);
  fmt::format_to(md_out, "## Table III: grasp success in physics (%, [95% Wilson interval])\n\n| system |");
  for (const auto& ob : objects) fmt::format_to(md_out, " {} |", ob);
  fmt::format_to(md_out, " total | failures |\n|---|");
  for (size_t i = 0; i <= objects.size(); ++i) fmt::format_to(md_out, "---|");
  fmt::format_to(md_out, "---|\n");
  nlohmann::json table = {{"objects", objects}, {"rows", nlohmann::json::array()}};
  std::vector<std::pair<std::string, Rate>> bars;
  for (const auto& k : order) {
    const Outcomes& oc = OutcomesOf(tally, k);
    const Rate total = WilsonRate(oc.successes, oc.trials);
    const std::string system = SystemName(k, o);
    fmt::format_to(md_out, "| {} |", system);
    nlohmann::json row{{"key", k}, {"system", system}, {"per_object", nlohmann::json::object()},
                       {"total", RateJson(total)}, {"failures", oc.reasons}};
    for (const auto& ob : objects) {
      const auto it = tally.per_object.find({k, ob});
      const Rate r = it == tally.per_object.end() ? Rate{} : WilsonRate(it->second.successes, it->second.trials);
      fmt::format_to(md_out, " {} |", r.trials ? Percent(r) : "-");
      row["per_object"][ob] = RateJson(r);
    }
    fmt::format_to(md_out, " {} ({}/{}) | {} |\n", Percent(total), oc.successes, oc.trials, ReasonsText(oc.reasons));
    table["rows"].push_back(row);
    bars.emplace_back(system, total);
  }
  fmt::format_to(md_out, "\n![grasp success per system](table3.png)\n\n");
  out->report["table3"] = table;
  out->chart_png = ChartPng(bars);
}

// The paper's shoe experiments (Tables I-II): success (%) per system and object pose, with 95% Wilson
// intervals, as Markdown and as report.json "pose_table".
void AddPoseTable(const std::vector<std::string>& order, const PhysicsTally& tally, const EvaluateOptions& o,
                  std::string* md, EvaluateResult* out) {
  std::vector<int> poses;
  for (const auto& [k, oc] : tally.per_pose)
    if (std::find(poses.begin(), poses.end(), k.second) == poses.end()) poses.push_back(k.second);
  std::sort(poses.begin(), poses.end());
  auto md_out = std::back_inserter(*md);
  fmt::format_to(md_out, "## Success per object pose (the layout of the paper's Tables I-II; %, [95% Wilson interval])\n\n| system |");
  for (int p : poses) fmt::format_to(md_out, " {} deg |", p);
  fmt::format_to(md_out, " total |\n|---|");
  for (size_t i = 0; i <= poses.size(); ++i) fmt::format_to(md_out, "---|");
  fmt::format_to(md_out, "\n");
  nlohmann::json table = {{"poses_deg", poses}, {"rows", nlohmann::json::array()}};
  for (const auto& k : order) {
    const Outcomes& oc = OutcomesOf(tally, k);
    nlohmann::json row{{"key", k}, {"system", SystemName(k, o)}, {"per_pose", nlohmann::json::object()},
                       {"total", RateJson(WilsonRate(oc.successes, oc.trials))}};
    fmt::format_to(md_out, "| {} |", SystemName(k, o));
    for (int p : poses) {
      const auto it = tally.per_pose.find({k, p});
      const Rate r = it == tally.per_pose.end() ? Rate{} : WilsonRate(it->second.successes, it->second.trials);
      fmt::format_to(md_out, " {} |", r.trials ? Percent(r) : "-");
      row["per_pose"][std::to_string(p)] = RateJson(r);
    }
    fmt::format_to(md_out, " {} ({}/{}) |\n", Percent(WilsonRate(oc.successes, oc.trials)), oc.successes, oc.trials);
    table["rows"].push_back(row);
  }
  fmt::format_to(md_out, "\n");
  out->report["pose_table"] = table;
}

// The Markdown table of median errors against the labels, alignment errors and times per system.
std::string ErrorsTable(const std::vector<std::string>& order, const Evaluation& ev, const EvaluateOptions& o) {
  std::string md =
      "## Errors against the labels and times\n\n| system | median t error (mm) | median R error (deg) | "
      "median alignment error (mm / deg) | median time (ms) |\n|---|---|---|---|---|\n";
  for (const auto& k : order) {
    const SystemErrors& a = ev.errors.at(k);
    const std::string align =
        a.align_t.empty() ? "-" : fmt::format("{:.2f} / {:.2f}", Median(a.align_t) * 1000, Median(a.align_r));
    fmt::format_to(std::back_inserter(md), "| {} | {:.1f} | {:.1f} | {} | {:.1f} |\n", SystemName(k, o),
                   Median(a.t) * 1000, Median(a.r), align, Median(a.ms));
  }
  return md;
}

// report.json and report.md from both passes.
EvaluateResult MakeReport(const std::string& manifest, const std::vector<LabelSample>& samples, const Evaluation& ev,
                          const PhysicsTally& tally, const InferInputs& shared, const EvaluateOptions& o) {
  EvaluateResult out;
  out.samples = int(samples.size());
  const std::vector<std::string> order = TableOrder(ev.keys);
  std::string md = fmt::format("# graspforge evaluate: {}\n\n{} samples (split {})\n\n", manifest,
                               samples.size(), o.split.empty() ? "all" : o.split);
  if (o.physics) AddTableIII(order, ObjectOrder(samples, o.split), tally, o, &md, &out);
  if (o.physics && o.pose_table) AddPoseTable(order, tally, o, &md, &out);
  md += ErrorsTable(order, ev, o);
  out.report["manifest"] = manifest;
  out.report["samples"] = samples.size();
  out.report["summary"] = SummaryJson(order, ev, tally);
  out.report["results"] = ev.rows;
  out.report["physics"] = o.physics ? nlohmann::json{{"trials", ev.trials.size()}, {"seed", shared.seed},
                                                     {"gripper", shared.gripper.name}}
                                    : nlohmann::json("not run (physics=false)");
  out.markdown = std::move(md);
  return out;
}
}  // namespace

EvaluateResult EvaluateManifest(const fs::path& manifest, InferInputs shared, const EvaluateOptions& o,
                                const ProgressFn& progress, int threads, const fs::path& report_file) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  // Before any view: RunInfer would refuse every one.
  if (auto why = CheckInferWeights(o.infer, shared.gpnet); !why.empty()) throw UsageError("infer." + why);
  const std::vector<LabelSample> samples = SelectSamples(manifest, o);
  Evaluation ev = InferAll(samples, manifest, shared, o, progress);
  RunTrials(shared, o.sim, progress, threads, &ev);
  const PhysicsTally tally = TallyTrials(ev.trials, &ev.rows);
  const std::string recorded = report_file.empty() ? manifest.string() : PathRelativeToHolder(manifest, report_file);
  return MakeReport(recorded, samples, ev, tally, shared, o);
}

}  // namespace gf
