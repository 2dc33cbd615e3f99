// The runtime's inputs from one sample of a labels manifest (docs/formats.md): what `infer --labels`
// runs on one sample and `evaluate` on every sample; and from a raw camera frame (`infer --raw`).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/crop.h"      // CropOptions
#include "io/manifest.h"  // LabelSample
#include "runtime/runtime.h"

namespace gf {

/// The InferInputs of one sample of `manifest` (image, true pose, label, table from the turntable
/// angle). @throws InputError naming the manifest for a sample without images, or the image for a bad one.
InferInputs InferInputsFromSample(const LabelSample& sample, const std::filesystem::path& manifest);

/// The InferInputs of a raw masked camera frame (a robot's image, or a capture's frame; colour or gray
/// PNG, 16-bit depth in `depth_scale`, mask): the geometry works on the frame, the networks on the
/// labels' training crop of it (MakeTrainingCrop with `crop`, which must be the framing of the labels
/// the networks were trained on). @throws InputError naming the file for a bad image, or the object
/// not fitting the crop.
InferInputs InferInputsFromRawFrame(const std::filesystem::path& rgb, const std::filesystem::path& depth,
                                    const std::filesystem::path& mask, double depth_scale,
                                    const PinholeCamera& camera, const CropOptions& crop);

/// The crop `infer --raw` builds for these networks: the label crop their contracts declare
/// (NetContract::crop), `size` and `margin` (the --crop-size and --crop-margin flags) overriding the
/// contracts' where given, CropOptions' defaults (the labels defaults) where neither says. Each override of
/// a declared value adds a sentence to `notes` (infer prints them: a documented override, not a silent one).
/// @throws UsageError when the two contracts declare different crops (one crop feeds both networks)
/// and the flags do not settle it.
CropOptions RawFrameCrop(const NetContract* gpnet, const NetContract* srnet, std::optional<int> size,
                         std::optional<double> margin, std::vector<std::string>* notes);

}  // namespace gf
