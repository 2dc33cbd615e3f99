#include "io/net_contract.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <set>

#include "core/error.h"
#include "core/json_io.h"

namespace fs = std::filesystem;

namespace gf {

namespace {

constexpr int kMaxMlpWidth = 4096;

// The label crop in the labels options' own names and ranges (LabelsOptions::Serialize); size and
// crop_margin are required, the depth encoding defaults as labels' does.
CropOptions ReadCrop(const nlohmann::json& j) {
  CropOptions c;
  c.size = JsonInt(j, "size");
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

// 64-bit: a contract's widths are outside data, and their product overflowed an int (undefined
// behaviour) before the reader checked them.
int64_t MlpParamCount(const std::vector<int>& layers) {
  int64_t n = 0;
  for (size_t i = 0; i + 1 < layers.size(); ++i) n += int64_t(layers[i + 1]) * layers[i] + layers[i + 1];
  return n;
}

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
    if (JsonInt(j, "graspforge_weights") != 1)
      throw ValueError("unsupported graspforge_weights version");
    c.model = j.at("model").get<std::string>();
    c.arch = j.value("arch", "");
    c.onnx_file = json_file.parent_path() / j.at("onnx").get<std::string>();
    for (const auto& ji : j.at("inputs")) {
      NetInputSpec s;
      s.name = ji.at("name").get<std::string>();
      s.source = ji.at("source").get<std::string>();
      s.height = JsonInt(ji, "height");
      s.width = JsonInt(ji, "width");
      s.offset = ji.at("offset").get<double>();
      s.divisor = ji.at("divisor").get<double>();
      s.background = ji.value("background", 0.0);
      s.mask_threshold = JsonIntOr(ji, "mask_threshold", 128);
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
    c.output_size = JsonInt(jo, "size");
    c.output_frame = jo.value("frame", "cam");
    c.translation_reference = jo.value("translation_reference", "none");
    c.reference_mask_threshold = JsonIntOr(jo, "reference_mask_threshold", 128);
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
      c.mlp_layers = JsonInts(jm, "layers");
      c.mlp_activation = jm.value("activation", "relu");
      c.mlp_points = JsonIntOr(jm, "points", 2048);
      if (c.mlp_layers.size() < 2 || c.mlp_layers.front() != 3 || c.mlp_layers.back() != 3)
        throw ValueError("mlp.layers must go from 3 to 3");
      for (int w : c.mlp_layers)
        if (w < 1 || w > kMaxMlpWidth)
          throw ValueError("mlp.layers: each width must be in [1, " + std::to_string(kMaxMlpWidth) + "], not " +
                           std::to_string(w));
      if (c.mlp_points < 1 || c.mlp_points > 1000000) throw ValueError("mlp.points must be in [1, 1000000]");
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
      } else if (type == 1 || type == 5) {
        // Fixed-size payloads are checked before the pointer moves: p + 8 past the end is undefined.
        const ptrdiff_t n = type == 1 ? 8 : 4;
        if (end - p < n) {
          ok = false;
          return;
        }
        sub.end = p + n;
        p += n;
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

}  // namespace gf
