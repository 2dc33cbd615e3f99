// graspforge evaluate: every proposal x refinement on the samples of a labels manifest, with errors
// against the labels, per-stage times, and, as the paper's tables, the success rate of executing each
// final grasp in the physics simulation (lib/sim) on the sample's object placed by its true pose.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "runtime/runtime.h"
#include "sim/sim.h"

namespace gf {

struct EvaluateOptions {
  std::vector<std::string> proposals{"gpnet", "naive"};
  std::vector<std::string> refines{"none", "visible", "srnet"};
  /// Samples of these splits, comma-separated ("test,val": the paper's protocol, the held-out object
  /// and held-out views of the training objects); "" = all. Table III lists the objects of the first
  /// split first.
  std::string split = "test";
  int max_samples = 0;         ///< 0 = all
  /// At most this many samples per object and split, evenly spaced in manifest order (0 = all).
  int max_per_object = 0;
  InferOptions infer;          ///< proposal/refine are overridden per combination
  /// Execute every final grasp in the simulator: the sample's mesh (manifest field `mesh`) in the
  /// object frame, its mass from `sim.object.mass_kg`, else the `mass_kg` of a mesh.json beside the
  /// mesh or one folder up (the pipeline's), else the density.
  bool physics = true;
  SimOptions sim;
  /// Also the layout of the paper's shoe experiments (Tables I-II): success per system and object pose
  /// (the sample's turntable angle, one column each), in report.md and report.json "pose_table".
  bool pose_table = false;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct EvaluateResult {
  nlohmann::json report;  ///< report.json
  std::string markdown;   ///< report.md
  std::string chart_png;  ///< table3.png: success per system with its 95% interval (empty without physics)
  int samples = 0;
};

/// A success rate with its Wilson score interval (95%: z = 1.96).
struct Rate {
  int successes = 0, trials = 0;
  double rate() const { return trials ? double(successes) / trials : 0.0; }
  double lo = 0, hi = 0;
};
Rate WilsonRate(int successes, int trials, double z = 1.96);

/// @param threads physics trials in parallel (0 = all cores); results are the same for any number.
/// @param report_file where report.json will lie: the report records the manifest relative to its
/// folder (docs/formats.md), so that a moved or copied evaluation gives the same bytes; empty = as given.
EvaluateResult EvaluateManifest(const std::filesystem::path& manifest, InferInputs shared,
                                const EvaluateOptions& options, const ProgressFn& progress, int threads = 0,
                                const std::filesystem::path& report_file = {});

}  // namespace gf
