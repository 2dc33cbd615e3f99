#include "runtime/evaluate.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"
#include "core/transform.h"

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
}

std::string EvaluateOptions::Check() const {
  if (proposals.empty() || refines.empty()) return "proposals and refines must not be empty";
  if (max_samples < 0) return "max_samples must be >= 0";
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
}  // namespace

EvaluateResult EvaluateManifest(const fs::path& manifest, InferInputs shared, const EvaluateOptions& o,
                                const ProgressFn& progress) {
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
  for (const auto& s : samples) {
    InferInputs in = InferInputsFromSample(s, manifest);
    in.gpnet = shared.gpnet;
    in.srnet = shared.srnet;
    in.gripper = shared.gripper;
    in.library_mesh = shared.library_mesh;
    in.T_obj_exemplar = shared.T_obj_exemplar;
    in.seed = shared.seed;
    for (const auto& p : o.proposals)
      for (const auto& r : o.refines) {
        InferOptions io = o.infer;
        io.proposal = p;
        io.refine = r;
        const InferResult res = RunInfer(in, io);
        const auto& L = *in.T_cam_grasp_label;
        const double t = (res.T_cam_grasp.translation() - L.translation()).norm();
        const double deg = RotationAngle(res.T_cam_grasp.linear(), L.linear()) * 180 / M_PI;
        Acc& a = acc[p + " + " + r];
        a.t.push_back(t);
        a.r.push_back(deg);
        a.ms.push_back(res.stage_ms.back().second);
        for (const auto* al : {&res.srnet_alignment, &res.library_alignment})
          if (*al) {
            a.align_t.push_back(((*al)->T_cam_obj.translation() - in.T_cam_obj_true->translation()).norm());
            a.align_r.push_back(RotationAngle((*al)->T_cam_obj.linear(), in.T_cam_obj_true->linear()) * 180 / M_PI);
          }
        rows.push_back({{"id", s.value("id", "")}, {"proposal", p}, {"refine", r}, {"t_err_m", t}, {"r_err_deg", deg}});
      }
    Report(progress, ++done, samples.size(), "evaluate");
  }
  EvaluateResult out;
  out.samples = int(samples.size());
  std::ostringstream md;
  md << "# graspforge evaluate: " << manifest.string() << "\n\n" << samples.size() << " samples (split "
     << (o.split.empty() ? "all" : o.split) << ")\n\n| proposal + refine | median t error (mm) | median R error (deg) | "
     << "median alignment error (mm / deg) | median time (ms) |\n|---|---|---|---|---|\n";
  nlohmann::json summary = nlohmann::json::object();
  for (const auto& [k, a] : acc) {
    summary[k] = {{"median_t_err_m", Median(a.t)}, {"median_r_err_deg", Median(a.r)}, {"median_ms", Median(a.ms)},
                  {"median_align_t_err_m", Median(a.align_t)}, {"median_align_r_err_deg", Median(a.align_r)}};
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %.1f | %.1f | %s | %.1f |\n", k.c_str(), Median(a.t) * 1000, Median(a.r),
                  a.align_t.empty() ? "-" : (std::to_string(Median(a.align_t) * 1000).substr(0, 5) + " / " +
                                             std::to_string(Median(a.align_r)).substr(0, 5)).c_str(),
                  Median(a.ms));
    md << line;
  }
  out.report = {{"manifest", manifest.string()}, {"samples", samples.size()}, {"summary", summary}, {"results", rows},
                {"physics", "not run (success rates need the sim stage)"}};
  out.markdown = md.str();
  return out;
}

}  // namespace gf
