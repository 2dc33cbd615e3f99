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
#include "io/manifest.h"  // ReadManifest
#include "runtime/runtime.h"
#include "sim/sim.h"

namespace gf {

/// The InferInputs of one manifest line (image, true pose, label, table from the turntable angle).
/// @throws InputError naming the manifest for a malformed line or bad images.
InferInputs InferInputsFromSample(const nlohmann::json& sample, const std::filesystem::path& manifest);


struct EvaluateOptions {
  std::vector<std::string> proposals{"gpnet", "naive"};
  std::vector<std::string> refines{"none", "visible", "srnet"};
  std::string split = "test";  ///< samples of this split ("" = all)
  int max_samples = 0;         ///< 0 = all
  InferOptions infer;          ///< proposal/refine are overridden per combination
  /// Execute every final grasp in the simulator: the sample's mesh (manifest field `mesh`) in the
  /// object frame, its mass from `sim.object.mass_kg`, else the `mass_kg` of a mesh.json beside the
  /// mesh or one folder up (the pipeline's), else the density.
  bool physics = true;
  SimOptions sim;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct EvaluateResult {
  nlohmann::json report;  ///< report.json
  std::string markdown;   ///< report.md
  int samples = 0;
};

/// @param threads physics trials in parallel (0 = all cores); results are the same for any number.
EvaluateResult EvaluateManifest(const std::filesystem::path& manifest, InferInputs shared,
                                const EvaluateOptions& options, const ProgressFn& progress, int threads = 0);

}  // namespace gf
