// The runtime's inputs from one sample of a labels manifest (docs/formats.md): what `infer --labels`
// runs on one sample and `evaluate` on every sample.
#pragma once

#include <filesystem>

#include "io/manifest.h"  // LabelSample
#include "runtime/runtime.h"

namespace gf {

/// The InferInputs of one sample of `manifest` (image, true pose, label, table from the turntable
/// angle). @throws InputError naming the manifest for a sample without images, or the image for a bad one.
InferInputs InferInputsFromSample(const LabelSample& sample, const std::filesystem::path& manifest);

}  // namespace gf
