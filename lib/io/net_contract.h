// The weights contract JSON (docs/weights.md) and the signature of the ONNX graph beside it: outside
// data (a lab's own weights), read with plain JSON and a protobuf wire reader, so that the readers stay in
// gf_io, beside the other loaders, and are fuzzed there without OpenCV DNN (fuzz/README.md). Running the
// networks is runtime/weights.h's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/crop.h"  // CropOptions, the label crop a contract declares

namespace gf {

/// One network input: an image channel resized (nearest neighbour at pixel centres) to width x height,
/// value = (v - offset) / divisor on masked pixels with a reading (v = gray / 255, or depth in metres,
/// minus the image's VisibleMedianDepth with depth_reference "visible_median"), `background` elsewhere.
struct NetInputSpec {
  std::string name;    ///< ONNX input name
  std::string source;  ///< "gray" or "depth"
  int height = 0, width = 0;
  double offset = 0.0, divisor = 1.0, background = 0.0;
  int mask_threshold = 128;  ///< mask pixels >= this are the object
  /// Depth only: "none" (absolute depth: weights from before the contract robust to camera distance,
  /// and contracts without the key) or "visible_median" (depth relative to the object's median depth:
  /// the same object at another distance gives the same input).
  std::string depth_reference = "none";
};

struct NetContract {
  std::filesystem::path contract_file;  ///< the JSON
  std::filesystem::path onnx_file;      ///< resolved relative to the JSON
  std::string model;                    ///< "gpnet" or "srnet"
  std::string arch;
  std::vector<NetInputSpec> inputs;
  std::string output_name;
  int output_size = 0;
  /// "cam", "obj" (SRNet) or "view" (GPNet: the camera turned to look through the image centre,
  /// ViewRotation; a crop's label then depends only on what the crop shows).
  std::string output_frame;
  /// GPNet: the point the regressed translation is relative to. "none" (absolute; contracts without the
  /// key) or "visible_median_depth": the point of the view axis (the ray through the image centre) at the
  /// image's VisibleMedianDepth (GpnetTranslationReference in runtime.h), with reference_mask_threshold.
  std::string translation_reference = "none";
  int reference_mask_threshold = 128;
  /// The label crop the network was trained on (the labels' `size`, `crop_margin`, `depth_scale` and
  /// `depth_discontinuity_m`, key "crop"): what `infer --raw` makes of a raw camera frame. Unset for
  /// contracts without the key (weights written before it, or trained on images that were not label crops).
  std::optional<CropOptions> crop;
  // SRNet only: the mapping MLP f_θ (θ = per layer weights out x in row-major, then biases).
  std::vector<int> mlp_layers;
  std::string mlp_activation = "relu";  ///< between layers; none after the last
  int mlp_points = 2048;                ///< default number of sphere points
};

/// Reads and checks a contract JSON. @throws InputError naming the file for a missing or malformed key,
/// an unknown source/activation, an MLP layout whose parameter count differs from output.size, or a crop
/// outside the labels' ranges.
NetContract ReadNetContract(const std::filesystem::path& json_file);

/// Inputs and outputs declared in an ONNX file's graph (initialisers excluded), with their shapes
/// (-1 for symbolic dimensions). @throws InputError when the file is missing or not an ONNX model.
struct OnnxSignature {
  struct Tensor {
    std::string name;
    std::vector<int64_t> shape;
  };
  std::vector<Tensor> inputs, outputs;
};
OnnxSignature ReadOnnxSignature(const std::filesystem::path& onnx_file);

/// The number of parameters θ of an MLP of these widths (per layer out x in weights, then out biases).
int64_t MlpParamCount(const std::vector<int>& layers);

/// "none" or "visible_median": the depth_reference of the contract's depth input ("none" when it has
/// none: nothing to recentre).
std::string DepthReference(const NetContract& contract);

}  // namespace gf
