#include "evaluate/evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/grasp_frame.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/statistics.h"
#include "core/transform.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "runtime/registration.h"
#include "runtime/sample_inputs.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

namespace gf {

void EvaluateOptions::Serialize(OptionsVisitor* v) {
  v->Visit("proposals", &proposals, "proposals compared: gpnet, naive, library, file");
  v->Visit("refines", &refines, "refinements compared: none, visible, srnet, library, srnet+orient");
  v->Visit("split", &split, "samples of these splits, comma-separated (test,val: the paper's protocol; empty = all)");
  v->Visit("max_samples", &max_samples, "at most this many samples (0 = all)");
  v->Visit("max_per_object", &max_per_object, "at most this many samples per object and split, evenly spaced (0 = all)");
  v->Visit("infer", &infer, "inference options (proposal/refine set per combination)");
  v->Visit("physics", &physics, "execute every final grasp in the simulator and report success rates");
  v->Visit("sim", &sim, "simulation of the grasps (physics)");
}

std::string EvaluateOptions::Check() const {
  if (proposals.empty() || refines.empty()) return "proposals and refines must not be empty";
  if (max_samples < 0 || max_per_object < 0) return "max_samples and max_per_object must be >= 0";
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

struct PhysicsTrial {
  std::string key;  // "proposal + refine"
  std::string object;
  size_t sim_object = 0;
  Eigen::Isometry3d T_obj_grasp;
  size_t row = 0;
  TrialResult result;
  bool no_grasp = false;  ///< the system proposed nothing: a failure without a simulation
};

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
  const bool oracle = o.infer.library_pose == "truth";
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
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.0f [%.0f, %.0f]", 100 * r.rate(), 100 * r.lo, 100 * r.hi);
  return buf;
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
  std::vector<uchar> png;
  cv::imencode(".png", img, png);
  return std::string(png.begin(), png.end());
}
}  // namespace

EvaluateResult EvaluateManifest(const fs::path& manifest, InferInputs shared, const EvaluateOptions& o,
                                const ProgressFn& progress, int threads) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  const std::vector<LabelSample> samples = SelectSamples(manifest, o);
  struct Acc {
    std::vector<double> t, r, ms, align_t, align_r;
  };
  std::map<std::string, Acc> acc;
  std::vector<std::string> keys;  // in order of evaluation
  std::vector<std::string> objects;  // in order of first appearance (the first split's first)
  nlohmann::json rows = nlohmann::json::array();
  size_t done = 0;
  std::vector<SimObject> sim_objects;
  std::vector<std::vector<Eigen::Isometry3d>> symmetries;  // per sim object
  std::map<std::string, size_t> sim_object_of;  // mesh path -> index
  std::vector<PhysicsTrial> trials;
  const std::vector<std::string> split_order = SplitList(o.split);
  auto split_rank = [&](const LabelSample& s) {
    const auto it = std::find(split_order.begin(), split_order.end(), s.split);
    return it - split_order.begin();
  };
  {
    std::vector<std::pair<long, std::string>> seen;
    for (const auto& s : samples) {
      const std::string& name = s.object;
      if (std::none_of(seen.begin(), seen.end(), [&](const auto& e) { return e.second == name; }))
        seen.emplace_back(split_rank(s), name);
    }
    std::stable_sort(seen.begin(), seen.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& e : seen) objects.push_back(e.second);
  }
  for (const auto& s : samples) {
    InferInputs in = InferInputsFromSample(s, manifest);
    size_t object = 0;
    if (o.physics) {
      if (s.mesh.empty())
        throw InputError(manifest, "sample " + s.id + " names no mesh (needed for physics; --set physics=false)");
      const fs::path mesh = s.path_of(s.mesh);
      auto it = sim_object_of.find(mesh.string());
      if (it == sim_object_of.end()) {
        SimObjectOptions so = o.sim.object;
        if (!(so.mass_kg > 0)) so.mass_kg = PipelineMass(mesh);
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
    if (!in.T_obj_exemplar && s.T_obj_grasp) in.T_obj_exemplar = s.T_obj_grasp;
    in.seed = shared.seed;
    for (const auto& p : o.proposals)
      for (const auto& r : o.refines) {
        InferOptions io = o.infer;
        io.proposal = p;
        io.refine = r;
        const std::string key = p + " + " + r;
        InferResult res;
        try {
          res = RunInfer(in, io);
        } catch (const WorkError& e) {
          // A system that finds no grasp on this view (GPD with no surviving hand) fails the trial.
          if (!acc.count(key)) keys.push_back(key);
          acc[key];
          rows.push_back({{"id", s.id}, {"object", s.object}, {"proposal", p}, {"refine", r},
                          {"success", false}, {"failure", "no_grasp"}, {"error", e.what()}});
          if (o.physics) {
            PhysicsTrial tr{key, s.object, object, Eigen::Isometry3d::Identity(), rows.size() - 1, {}};
            tr.no_grasp = true;
            tr.result.reason = "no_grasp";
            trials.push_back(tr);
          }
          continue;
        }
        const auto& L = *in.T_cam_grasp_label;
        const double t = (res.T_cam_grasp.translation() - L.translation()).norm();
        const double deg = GraspRotationDistance(res.T_cam_grasp.linear(), L.linear()) * 180 / M_PI;
        if (!acc.count(key)) keys.push_back(key);
        Acc& a = acc[key];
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
        nlohmann::json row{{"id", s.id}, {"object", s.object}, {"proposal", p},
                           {"refine", r}, {"t_err_m", t}, {"r_err_deg", deg}};
        if (res.snap) row["snap"] = res.snap->how;
        rows.push_back(row);
        if (o.physics)
          trials.push_back({key, s.object, object, in.T_cam_obj_true->inverse() * res.T_cam_grasp, rows.size() - 1, {}});
      }
    Report(progress, ++done, samples.size(), "evaluate");
  }
  // Physics after inference: the trials run in parallel, each from Rng(seed, {its index}).
  std::atomic<size_t> simulated{0};
  ParallelFor(trials.size(), threads, [&](size_t i) {
    PhysicsTrial& tr = trials[i];
    if (tr.no_grasp) return;
    tr.result = SimulateGrasp(sim_objects[tr.sim_object], tr.T_obj_grasp, shared.gripper, o.sim, shared.seed, i);
    Report(progress, ++simulated, trials.size(), "physics");
  });
  std::map<std::string, Outcomes> physics;                          // per system
  std::map<std::pair<std::string, std::string>, Outcomes> per_object;  // per (system, object)
  for (const auto& tr : trials) {
    for (Outcomes* oc : {&physics[tr.key], &per_object[{tr.key, tr.object}]}) {
      ++oc->trials;
      oc->successes += tr.result.success;
      if (!tr.result.success) ++oc->reasons[tr.result.reason];
    }
    rows[tr.row]["success"] = tr.result.success;
    if (!tr.result.success) rows[tr.row]["failure"] = tr.result.reason;
  }

  EvaluateResult out;
  out.samples = int(samples.size());
  const std::vector<std::string> order = TableOrder(keys);
  std::ostringstream md;
  md << "# graspforge evaluate: " << manifest.string() << "\n\n" << samples.size() << " samples (split "
     << (o.split.empty() ? "all" : o.split) << ")\n\n";
  nlohmann::json summary = nlohmann::json::object();
  for (const auto& k : order) {
    const Acc& a = acc[k];
    summary[k] = {{"median_t_err_m", Median(a.t)}, {"median_r_err_deg", Median(a.r)}, {"median_ms", Median(a.ms)},
                  {"median_align_t_err_m", Median(a.align_t)}, {"median_align_r_err_deg", Median(a.align_r)}};
    if (physics.count(k)) {
      const Outcomes& oc = physics[k];
      const Rate r = WilsonRate(oc.successes, oc.trials);
      summary[k]["physics"] = {{"trials", oc.trials}, {"successes", oc.successes}, {"success_rate", r.rate()},
                               {"ci95", {r.lo, r.hi}}, {"failures", oc.reasons}};
    }
  }
  if (o.physics) {
    // Table III: success (%) per system and object, the test object first, with 95% Wilson intervals.
    md << "## Table III: grasp success in physics (%, [95% Wilson interval])\n\n| system |";
    for (const auto& ob : objects) md << " " << ob << " |";
    md << " total | failures |\n|---|";
    for (size_t i = 0; i <= objects.size(); ++i) md << "---|";
    md << "---|\n";
    nlohmann::json table = {{"objects", objects}, {"rows", nlohmann::json::array()}};
    std::vector<std::pair<std::string, Rate>> bars;
    for (const auto& k : order) {
      const Outcomes& oc = physics[k];
      const Rate total = WilsonRate(oc.successes, oc.trials);
      md << "| " << SystemName(k, o) << " |";
      nlohmann::json row{{"key", k}, {"system", SystemName(k, o)}, {"per_object", nlohmann::json::object()},
                         {"total", RateJson(total)}, {"failures", oc.reasons}};
      for (const auto& ob : objects) {
        const auto it = per_object.find({k, ob});
        const Rate r = it == per_object.end() ? Rate{} : WilsonRate(it->second.successes, it->second.trials);
        md << " " << (r.trials ? Percent(r) : "-") << " |";
        row["per_object"][ob] = RateJson(r);
      }
      md << " " << Percent(total) << " (" << oc.successes << "/" << oc.trials << ") | " << ReasonsText(oc.reasons) << " |\n";
      table["rows"].push_back(row);
      bars.emplace_back(SystemName(k, o), total);
    }
    md << "\n![grasp success per system](table3.png)\n\n";
    out.report["table3"] = table;
    out.chart_png = ChartPng(bars);
  }
  md << "## Errors against the labels and times\n\n| system | median t error (mm) | median R error (deg) | "
     << "median alignment error (mm / deg) | median time (ms) |\n|---|---|---|---|---|\n";
  for (const auto& k : order) {
    const Acc& a = acc[k];
    char align[64] = "-";
    if (!a.align_t.empty()) std::snprintf(align, sizeof align, "%.2f / %.2f", Median(a.align_t) * 1000, Median(a.align_r));
    char line[96];
    std::snprintf(line, sizeof line, " | %.1f | %.1f | %s | %.1f |\n", Median(a.t) * 1000, Median(a.r), align, Median(a.ms));
    md << "| " << SystemName(k, o) << line;
  }
  out.report["manifest"] = manifest.string();
  out.report["samples"] = samples.size();
  out.report["summary"] = summary;
  out.report["results"] = rows;
  out.report["physics"] = o.physics ? nlohmann::json{{"trials", trials.size()}, {"seed", shared.seed}, {"gripper", shared.gripper.name}}
                                    : nlohmann::json("not run (physics=false)");
  out.markdown = md.str();
  return out;
}

}  // namespace gf
