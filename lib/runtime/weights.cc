#include "runtime/weights.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/random.h"
#include "core/rng_streams.h"
#include "io/capture.h"
#include "io/plugin.h"
#include "runtime/dnn_plugin_abi.h"

namespace fs = std::filesystem;

namespace gf {

// ---------------------------------------------------------------------------------------------------

double VisibleMedianDepth(const RgbdImage& im, int mask_threshold) {
  return VisibleMedianDepthUnits(im, mask_threshold) * im.depth_scale;
}

double VisibleMedianDepthUnits(const RgbdImage& im, int mask_threshold) {
  std::vector<uint16_t> d;
  for (int y = 0; y < im.depth.rows; ++y)
    for (int x = 0; x < im.depth.cols; ++x) {
      const uint16_t v = im.depth.at<uint16_t>(y, x);
      if (v > 0 && im.mask.at<uint8_t>(y, x) >= mask_threshold) d.push_back(v);
    }
  if (d.empty()) throw InputError(im.source, "no object pixel has a depth reading");
  const size_t n = d.size(), h = n / 2;
  std::nth_element(d.begin(), d.begin() + h, d.end());
  double median = d[h];
  if (n % 2 == 0) median = (double(*std::max_element(d.begin(), d.begin() + h)) + median) / 2;
  return median;
}

std::vector<float> PrepareInput(const RgbdImage& im, const NetInputSpec& spec) {
  std::vector<int> iy(spec.height), ix(spec.width);
  for (int i = 0; i < spec.height; ++i)
    iy[i] = std::min(int(std::floor((i + 0.5) * im.gray.rows / spec.height)), im.gray.rows - 1);
  for (int i = 0; i < spec.width; ++i)
    ix[i] = std::min(int(std::floor((i + 0.5) * im.gray.cols / spec.width)), im.gray.cols - 1);
  std::vector<float> out(size_t(spec.height) * spec.width);
  const bool gray = spec.source == "gray";
  const double reference_m = spec.depth_reference == "visible_median" ? VisibleMedianDepth(im, spec.mask_threshold) : 0.0;
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const bool m = im.mask.at<uint8_t>(iy[y], ix[x]) >= spec.mask_threshold;
      double value = spec.background;
      if (gray) {
        if (m) value = (im.gray.at<uint8_t>(iy[y], ix[x]) / 255.0 - spec.offset) / spec.divisor;
      } else {
        const uint16_t d = im.depth.at<uint16_t>(iy[y], ix[x]);
        if (m && d > 0) value = (d * im.depth_scale - reference_m - spec.offset) / spec.divisor;
      }
      out[size_t(y) * spec.width + x] = float(value);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------

#define GF_DNN(fn) GF_PLUGIN_FN("libgf_dnn.so", fn, "running a network")

struct OnnxNet::Impl {
  NetContract contract;
  void* net = nullptr;  // a cv::dnn::Net in libgf_dnn.so
  ~Impl() {
    if (net) GF_DNN(gf_dnn_free)(net);
  }
};

OnnxNet::OnnxNet(const fs::path& contract_json) : impl_(std::make_unique<Impl>()) {
  impl_->contract = ReadNetContract(contract_json);
  const NetContract& c = impl_->contract;
  const std::string onnx_name = c.onnx_file.filename().string();
  if (!fs::is_regular_file(c.onnx_file)) throw InputError(contract_json, "its ONNX file " + c.onnx_file.string() + " is missing");
  const OnnxSignature sig = ReadOnnxSignature(c.onnx_file);
  auto mismatch = [&](const std::string& why) {
    throw InputError(contract_json, "does not match " + onnx_name + ": " + why);
  };
  if (sig.inputs.size() != c.inputs.size())
    mismatch("the model has " + std::to_string(sig.inputs.size()) + " inputs, the contract " +
             std::to_string(c.inputs.size()));
  for (const auto& spec : c.inputs) {
    auto it = std::find_if(sig.inputs.begin(), sig.inputs.end(), [&](const auto& t) { return t.name == spec.name; });
    if (it == sig.inputs.end()) mismatch("no input named '" + spec.name + "'");
    const std::vector<int64_t> want{1, 1, spec.height, spec.width};
    if (it->shape.size() != 4) mismatch("input '" + spec.name + "' is not 4-D");
    for (int k = 0; k < 4; ++k)
      if (it->shape[k] >= 0 && it->shape[k] != want[k])
        mismatch("input '" + spec.name + "' has shape [" + std::to_string(it->shape[0]) + "," +
                 std::to_string(it->shape[1]) + "," + std::to_string(it->shape[2]) + "," +
                 std::to_string(it->shape[3]) + "], the contract says [1,1," + std::to_string(spec.height) + "," +
                 std::to_string(spec.width) + "]");
  }
  auto out = std::find_if(sig.outputs.begin(), sig.outputs.end(), [&](const auto& t) { return t.name == c.output_name; });
  if (out == sig.outputs.end()) mismatch("no output named '" + c.output_name + "'");
  int64_t n = 1;
  for (int64_t d : out->shape) n *= d < 0 ? 1 : d;
  if (n != c.output_size)
    mismatch("output '" + c.output_name + "' has " + std::to_string(n) + " values, the contract says " +
             std::to_string(c.output_size));
  std::string why;
  impl_->net = GF_DNN(gf_dnn_load)(c.onnx_file.c_str(), &why);
  if (!impl_->net) throw InputError(c.onnx_file, why);
  // One run on zeros: OpenCV only reports shape errors at forward time.
  std::vector<std::vector<float>> zeros;
  for (const auto& spec : c.inputs) zeros.emplace_back(size_t(spec.height) * spec.width, 0.0f);
  try {
    Run(zeros, "zeros");
  } catch (const InputError& e) {
    if (e.file() == "zeros") return;  // a non-finite output on zeros says nothing about real inputs
    throw;
  } catch (const WorkError& e) {
    mismatch(e.what());
  }
}

OnnxNet::~OnnxNet() = default;
OnnxNet::OnnxNet(OnnxNet&&) noexcept = default;
OnnxNet& OnnxNet::operator=(OnnxNet&&) noexcept = default;

const NetContract& OnnxNet::contract() const { return impl_->contract; }

Eigen::VectorXf OnnxNet::Run(const std::vector<std::vector<float>>& inputs, const std::string& source) const {
  const NetContract& c = impl_->contract;
  if (inputs.size() != c.inputs.size())
    throw InputError(c.contract_file, "expects " + std::to_string(c.inputs.size()) + " inputs, got " +
                                          std::to_string(inputs.size()));
  std::vector<GfDnnInput> blobs;
  for (size_t k = 0; k < inputs.size(); ++k) {
    const auto& spec = c.inputs[k];
    if (inputs[k].size() != size_t(spec.height) * spec.width)
      throw InputError(c.contract_file, "input " + spec.name + " needs " +
                                            std::to_string(size_t(spec.height) * spec.width) + " values, got " +
                                            std::to_string(inputs[k].size()));
    blobs.push_back({spec.name, spec.height, spec.width, inputs[k].data()});
  }
  std::vector<float> output;
  std::string why;
  if (GF_DNN(gf_dnn_forward)(impl_->net, &blobs, c.output_name.c_str(), &output, &why))
    throw WorkError(c.onnx_file.string() + ": OpenCV DNN failed: " + why);
  if (int(output.size()) != c.output_size)
    throw InputError(c.contract_file, "the model's output has " + std::to_string(output.size()) +
                                          " values, the contract says " + std::to_string(c.output_size));
  Eigen::VectorXf y = Eigen::Map<const Eigen::VectorXf>(output.data(), c.output_size);
  if (!y.allFinite()) throw NetworkOutputError(source, "the " + c.model + " output is not finite");
  return y;
}

Eigen::VectorXf OnnxNet::Run(const RgbdImage& image) const {
  CheckRgbdImage(image);
  std::vector<std::vector<float>> inputs;
  for (const auto& spec : impl_->contract.inputs) inputs.push_back(PrepareInput(image, spec));
  return Run(inputs, image.source);
}

// ---------------------------------------------------------------------------------------------------

Eigen::MatrixX3d UnitSpherePoints(int n, uint64_t seed) {
  Eigen::MatrixX3d p(n, 3);
  for (int i = 0; i < n; ++i) {
    Rng rng(seed, {stream::kUnitSpherePoints, uint64_t(i)});
    p.row(i) = rng.UnitVector().transpose();
  }
  return p;
}

Eigen::MatrixX3d EvaluateHof(const Eigen::VectorXf& theta, const std::vector<int>& layers,
                             const Eigen::MatrixX3d& points, const std::string& activation) {
  if (layers.size() < 2 || layers.front() != 3 || layers.back() != 3 || theta.size() != MlpParamCount(layers))
    throw ValueError("theta has " + std::to_string(theta.size()) + " values, the layout needs " +
                                std::to_string(MlpParamCount(layers)));
  const Eigen::VectorXd th = theta.cast<double>();
  Eigen::MatrixXd x = points;  // n x fin
  Eigen::Index off = 0;
  for (size_t i = 0; i + 1 < layers.size(); ++i) {
    const int fin = layers[i], fout = layers[i + 1];
    // θ stores W (fout x fin) row-major: as a column-major map that is W^T (fin x fout).
    const Eigen::Map<const Eigen::MatrixXd> Wt(th.data() + off, fin, fout);
    off += Eigen::Index(fin) * fout;
    const Eigen::Map<const Eigen::RowVectorXd> b(th.data() + off, fout);
    off += fout;
    Eigen::MatrixXd y = x * Wt;
    y.rowwise() += b;
    if (i + 2 < layers.size()) y = activation == "tanh" ? Eigen::MatrixXd(y.array().tanh()) : Eigen::MatrixXd(y.cwiseMax(0.0));
    x = std::move(y);
  }
  return x;
}

Eigen::Matrix3d ViewRotation(const PinholeCamera& c) {
  const Eigen::Vector3d ray =
      Eigen::Vector3d(((c.width - 1) / 2.0 - c.cx) / c.fx, ((c.height - 1) / 2.0 - c.cy) / c.fy, 1).normalized();
  return Eigen::Quaterniond::FromTwoVectors(ray, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace gf
