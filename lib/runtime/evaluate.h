// graspforge evaluate: every proposal x refinement on the samples of a labels manifest, with errors
// against the labels and per-stage times (success rates in physics are not wired in yet).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "io/manifest.h"  // ReadManifest
#include "runtime/runtime.h"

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

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct EvaluateResult {
  nlohmann::json report;  ///< report.json
  std::string markdown;   ///< report.md
  int samples = 0;
};

EvaluateResult EvaluateManifest(const std::filesystem::path& manifest, InferInputs shared,
                                const EvaluateOptions& options, const ProgressFn& progress);

}  // namespace gf
