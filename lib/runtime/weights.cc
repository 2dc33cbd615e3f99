#include "runtime/weights.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"
#include "core/random.h"
#include "core/rng_streams.h"
#include "io/capture.h"

namespace fs = std::filesystem;

namespace gf {

namespace {

int MlpParamCount(const std::vector<int>& layers) {
  int n = 0;
  for (size_t i = 0; i + 1 < layers.size(); ++i) n += layers[i + 1] * layers[i] + layers[i + 1];
  return n;
}

// The label crop in the labels options' own names and ranges (LabelsOptions::Serialize); size and
// crop_margin are required, the depth encoding defaults as labels' does.
CropOptions ReadCrop(const nlohmann::json& j) {
  CropOptions c;
  c.size = j.at("size").get<int>();
  c.margin = j.at("crop_margin").get<double>();
  c.depth_scale = j.value("depth_scale", c.depth_scale);
  c.depth_discontinuity_m = j.value("depth_discontinuity_m", c.depth_discontinuity_m);
  if (c.size < 16 || c.size > 4096) throw ValueError("crop.size must be in [16, 4096]");
  if (!(c.margin >= 0 && c.margin <= 10)) throw ValueError("crop.crop_margin must be in [0, 10]");
  if (!(c.depth_scale > 0 && c.depth_scale <= 0.01)) throw ValueError("crop.depth_scale must be in (0, 0.01]");
  if (!(c.depth_discontinuity_m > 0) || !std::isfinite(c.depth_discontinuity_m))
    throw ValueError("crop.depth_discontinuity_m must be > 0");
  return c;
}

}  // namespace

std::string DepthReference(const NetContract& contract) {
  for (const auto& s : contract.inputs)
    if (s.source == "depth") return s.depth_reference;
  return "none";
}

NetContract ReadNetContract(const fs::path& json_file) {
  const nlohmann::json j = ReadJsonFile(json_file);
  NetContract c = WithJsonErrors(json_file, [&] {
    NetContract c;
    c.contract_file = json_file;
    if (j.at("graspforge_weights").get<int>() != 1)
      throw ValueError("unsupported graspforge_weights version");
    c.model = j.at("model").get<std::string>();
    c.arch = j.value("arch", "");
    c.onnx_file = json_file.parent_path() / j.at("onnx").get<std::string>();
    for (const auto& ji : j.at("inputs")) {
      NetInputSpec s;
      s.name = ji.at("name").get<std::string>();
      s.source = ji.at("source").get<std::string>();
      s.height = ji.at("height").get<int>();
      s.width = ji.at("width").get<int>();
      s.offset = ji.at("offset").get<double>();
      s.divisor = ji.at("divisor").get<double>();
      s.background = ji.value("background", 0.0);
      s.mask_threshold = ji.value("mask_threshold", 128);
      s.depth_reference = ji.value("depth_reference", "none");
      if (s.depth_reference != "none" && s.depth_reference != "visible_median")
        throw ValueError("input " + s.name + ": depth_reference must be none or visible_median");
      if (s.depth_reference != "none" && s.source != "depth")
        throw ValueError("input " + s.name + ": depth_reference is for a depth input");
      if (ji.value("resize", "nearest") != "nearest")
        throw ValueError("input " + s.name + ": only resize \"nearest\" is supported");
      if (s.source != "gray" && s.source != "depth")
        throw ValueError("input " + s.name + ": source must be gray or depth");
      if (s.height <= 0 || s.width <= 0 || !(s.divisor != 0.0) || !std::isfinite(s.offset) ||
          !std::isfinite(s.divisor) || !std::isfinite(s.background))
        throw ValueError("input " + s.name + ": bad size or normalisation");
      c.inputs.push_back(s);
    }
    if (c.inputs.empty()) throw ValueError("no inputs");
    const auto& jo = j.at("output");
    c.output_name = jo.at("name").get<std::string>();
    c.output_size = jo.at("size").get<int>();
    c.output_frame = jo.value("frame", "cam");
    c.translation_reference = jo.value("translation_reference", "none");
    c.reference_mask_threshold = jo.value("reference_mask_threshold", 128);
    if (c.translation_reference != "none" && c.translation_reference != "visible_median_depth")
      throw ValueError("output.translation_reference must be none or visible_median_depth");
    if (c.translation_reference != "none" && c.model != "gpnet")
      throw ValueError("output.translation_reference is for a gpnet output");
    if (c.output_size <= 0) throw ValueError("output.size must be > 0");
    if (j.contains("crop")) c.crop = ReadCrop(j.at("crop"));
    if (c.model == "gpnet" && c.output_size != 12)
      throw ValueError("a gpnet output is the 12-vector, not " + std::to_string(c.output_size));
    if (c.model == "srnet") {
      const auto& jm = j.at("mlp");
      c.mlp_layers = jm.at("layers").get<std::vector<int>>();
      c.mlp_activation = jm.value("activation", "relu");
      c.mlp_points = jm.value("points", 2048);
      if (c.mlp_layers.size() < 2 || c.mlp_layers.front() != 3 || c.mlp_layers.back() != 3)
        throw ValueError("mlp.layers must go from 3 to 3");
      if (c.mlp_activation != "relu" && c.mlp_activation != "tanh")
        throw ValueError("mlp.activation must be relu or tanh");
      if (MlpParamCount(c.mlp_layers) != c.output_size)
        throw ValueError("mlp.layers need " + std::to_string(MlpParamCount(c.mlp_layers)) +
                                    " parameters but output.size is " + std::to_string(c.output_size));
      if (c.output_frame != "obj" && c.output_frame != "cam")
        throw ValueError("output.frame must be obj or cam");
    } else if (c.model != "gpnet") {
      throw ValueError("model must be gpnet or srnet");
    } else if (c.output_frame != "cam" && c.output_frame != "view") {
      throw ValueError("a gpnet output frame must be cam or view");
    }
    return c;
  });
  return c;
}

// ---------------------------------------------------------------------------------------------------
// Minimal protobuf wire-format reader for the few ONNX fields the contract check needs
// (ModelProto.graph -> GraphProto.{input, output, initializer} -> ValueInfoProto.{name, type.shape}).

namespace {

struct Wire {
  const uint8_t* p;
  const uint8_t* end;
  bool ok = true;
  uint64_t value = 0;  ///< the value of a varint field

  uint64_t Varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64 && p < end; shift += 7) {
      const uint8_t b = *p++;
      v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    ok = false;
    return 0;
  }
  // Calls fn(field, wire_type, sub) for every field; `sub` spans length-delimited payloads.
  template <class Fn>
  void Fields(Fn&& fn) {
    while (ok && p < end) {
      const uint64_t key = Varint();
      const int field = int(key >> 3), type = int(key & 7);
      Wire sub{p, p};
      if (type == 0) {
        sub.value = Varint();
      } else if (type == 1) {
        sub.end = p + 8;
        p += 8;
      } else if (type == 5) {
        sub.end = p + 4;
        p += 4;
      } else if (type == 2) {
        const uint64_t n = Varint();
        if (n > uint64_t(end - p)) {
          ok = false;
          return;
        }
        sub = {p, p + n};
        p += n;
      } else {
        ok = false;
        return;
      }
      if (p > end) {
        ok = false;
        return;
      }
      fn(field, type, sub);
    }
  }
  std::string Str() const { return std::string(reinterpret_cast<const char*>(p), size_t(end - p)); }
};

OnnxSignature::Tensor ParseValueInfo(Wire w, bool* ok) {
  OnnxSignature::Tensor t;
  w.Fields([&](int f, int type, Wire sub) {
    if (f == 1 && type == 2) t.name = sub.Str();
    if (f == 2 && type == 2) {  // TypeProto
      sub.Fields([&](int f2, int type2, Wire tensor) {
        if (f2 != 1 || type2 != 2) return;  // tensor_type
        tensor.Fields([&](int f3, int type3, Wire shape) {
          if (f3 != 2 || type3 != 2) return;  // shape
          shape.Fields([&](int f4, int type4, Wire dim) {
            if (f4 != 1 || type4 != 2) return;
            int64_t value = -1;
            dim.Fields([&](int f5, int type5, Wire v) {
              if (f5 == 1 && type5 == 0) value = int64_t(v.value);
            });
            t.shape.push_back(value);
          });
        });
      });
    }
  });
  *ok = *ok && w.ok;
  return t;
}

}  // namespace

OnnxSignature ReadOnnxSignature(const fs::path& onnx_file) {
  std::ifstream in(onnx_file, std::ios::binary);
  if (!in) throw InputError(onnx_file, "cannot open the ONNX file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Wire model{reinterpret_cast<const uint8_t*>(bytes.data()),
             reinterpret_cast<const uint8_t*>(bytes.data()) + bytes.size()};
  OnnxSignature sig;
  std::vector<OnnxSignature::Tensor> inputs;
  std::set<std::string> initializers;
  bool ok = true, have_graph = false;
  model.Fields([&](int f, int type, Wire graph) {
    if (f != 7 || type != 2) return;
    have_graph = true;
    graph.Fields([&](int g, int gtype, Wire sub) {
      if (gtype != 2) return;
      if (g == 11) inputs.push_back(ParseValueInfo(sub, &ok));
      if (g == 12) sig.outputs.push_back(ParseValueInfo(sub, &ok));
      if (g == 5) {  // TensorProto: name is field 8
        sub.Fields([&](int tf, int ttype, Wire name) {
          if (tf == 8 && ttype == 2) initializers.insert(name.Str());
        });
      }
    });
    ok = ok && graph.ok;
  });
  if (!model.ok || !ok || !have_graph || sig.outputs.empty())
    throw InputError(onnx_file, "not an ONNX model (no graph with outputs)");
  for (auto& t : inputs)
    if (!initializers.count(t.name)) sig.inputs.push_back(std::move(t));
  return sig;
}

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

struct OnnxNet::Impl {
  NetContract contract;
  mutable cv::dnn::Net net;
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
  try {
    impl_->net = cv::dnn::readNetFromONNX(c.onnx_file.string());
    impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  } catch (const cv::Exception& e) {
    throw InputError(c.onnx_file, std::string("OpenCV cannot load the model: ") + e.err);
  }
  if (impl_->net.empty()) throw InputError(c.onnx_file, "OpenCV loaded an empty network");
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
  cv::Mat output;
  try {
    // Every input is set on every call: OpenCV would silently reuse an earlier blob otherwise.
    std::vector<cv::Mat> blobs;
    for (size_t k = 0; k < inputs.size(); ++k) {
      const auto& spec = c.inputs[k];
      if (inputs[k].size() != size_t(spec.height) * spec.width)
        throw InputError(c.contract_file, "input " + spec.name + " needs " +
                                              std::to_string(size_t(spec.height) * spec.width) + " values, got " +
                                              std::to_string(inputs[k].size()));
      const int shape[4] = {1, 1, spec.height, spec.width};
      blobs.emplace_back(4, shape, CV_32F, const_cast<float*>(inputs[k].data()));
      impl_->net.setInput(blobs.back(), spec.name);
    }
    output = impl_->net.forward(c.output_name);
  } catch (const cv::Exception& e) {
    throw WorkError(c.onnx_file.string() + ": OpenCV DNN failed: " + e.err);
  }
  if (int(output.total()) != c.output_size)
    throw InputError(c.contract_file, "the model's output has " + std::to_string(output.total()) +
                                          " values, the contract says " + std::to_string(c.output_size));
  Eigen::VectorXf y = Eigen::Map<const Eigen::VectorXf>(output.ptr<float>(), c.output_size);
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
