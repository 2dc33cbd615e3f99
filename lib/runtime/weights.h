// The weights contract (docs/weights.md): an ONNX model with a JSON file beside it naming its inputs
// (size and normalisation of the masked grayscale and depth images), its output and the output's frame,
// and for SRNet the layout of θ. Networks run with OpenCV's DNN module, which is kept inside
// weights.cc. OpenCV ignores the shapes declared in the ONNX file and silently reuses an earlier input
// blob when one is not set, so the contract is checked against the ONNX graph at load time and every
// input is set, with its contract shape, on every call.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/error.h"
#include "io/crop.h"        // CropOptions, the label crop a contract declares
#include "io/rgbd_image.h"  // RgbdImage, the networks' input

namespace gf {

/// A network's output (or what is computed from it: the SRNet reconstruction, the GPNet pose) is NaN,
/// infinite or degenerate on one input: exit 3 naming the input, like any InputError, but evaluate
/// records that sample as failed ("network_output") and goes on with the others.
class NetworkOutputError : public InputError {
 public:
  using InputError::InputError;
};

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

/// The median depth (m) of the object's pixels with a reading (mask >= mask_threshold, depth > 0) at
/// full resolution: the median of the 16-bit values (the mean of the two middle ones for an even count)
/// times depth_scale, exactly as graspforge_nets.visible_median_depth. A median, not a mean: flying
/// pixels and mask errors at the silhouette barely move it. @throws InputError(image.source) when no
/// object pixel has a reading.
double VisibleMedianDepth(const RgbdImage& image, int mask_threshold);
/// The same median in the image's 16-bit depth units (a whole number or a half).
double VisibleMedianDepthUnits(const RgbdImage& image, int mask_threshold);

/// The network input for `spec` (height x width floats, row-major), exactly as scripts/graspforge_nets/contract.py.
std::vector<float> PrepareInput(const RgbdImage& image, const NetInputSpec& spec);

/// "none" or "visible_median": the depth_reference of the contract's depth input ("none" when it has
/// none: nothing to recentre).
std::string DepthReference(const NetContract& contract);

/// A network of the contract, loaded with OpenCV DNN.
class OnnxNet {
 public:
  /// Loads the contract and its ONNX file, checks that the ONNX inputs are exactly the contract's (names,
  /// shapes 1x1xHxW) and that its output has the contract's size, and runs it once on zeros.
  /// @throws InputError naming the contract when they disagree or OpenCV cannot load the model.
  explicit OnnxNet(const std::filesystem::path& contract_json);
  ~OnnxNet();
  OnnxNet(OnnxNet&&) noexcept;
  OnnxNet& operator=(OnnxNet&&) noexcept;

  const NetContract& contract() const;

  /// Runs on prepared inputs (one per contract input, in contract order, each height*width floats).
  /// @throws InputError(contract) on a wrong count or size, WorkError when OpenCV fails, and
  /// InputError(`source`) when the output is not finite.
  Eigen::VectorXf Run(const std::vector<std::vector<float>>& inputs, const std::string& source = "input") const;
  /// PrepareInput for every contract input, then Run.
  Eigen::VectorXf Run(const RgbdImage& image) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `n` points uniform on the unit sphere, the i-th from Rng(seed, {stream::kUnitSpherePoints, i}), rows x y z.
Eigen::MatrixX3d UnitSpherePoints(int n, uint64_t seed);

/// f_θ(points) for the contract's MLP layout: ReLU (or the contract's activation) between layers, none
/// after the last. `points` n x layers.front() (3), returns n x layers.back() (3).
/// @throws ValueError when theta's size does not match the layout.
Eigen::MatrixX3d EvaluateHof(const Eigen::VectorXf& theta, const std::vector<int>& layers,
                             const Eigen::MatrixX3d& points, const std::string& activation = "relu");

/// R_view_cam: the smallest rotation taking the ray through the image centre ((W-1)/2, (H-1)/2) onto
/// the optical axis. A crop re-centred on an object shows the same thing wherever it lay in the
/// original image; only its intrinsics say where, and a network never sees them. In this frame the
/// label no longer depends on them: T_view_grasp = R_view_cam * T_cam_grasp.
Eigen::Matrix3d ViewRotation(const PinholeCamera& camera);

}  // namespace gf
