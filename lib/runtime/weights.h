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
#include "io/net_contract.h"  // NetContract, ReadNetContract: the contract JSON
#include "io/rgbd_image.h"  // RgbdImage, the networks' input

namespace gf {

/// A network's output (or what is computed from it: the SRNet reconstruction, the GPNet pose) is NaN,
/// infinite or degenerate on one input: exit 3 naming the input, like any InputError, but evaluate
/// records that sample as failed ("network_output") and goes on with the others.
class NetworkOutputError : public InputError {
 public:
  using InputError::InputError;
};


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
