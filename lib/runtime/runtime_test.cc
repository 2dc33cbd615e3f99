#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_io.h"
#include "core/transform.h"
#include "runtime/runtime.h"
#include "runtime/sample_inputs.h"  // RawFrameCrop
#include "runtime/weights.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

// Committed fixtures: tiny networks from the project's own training scripts (regenerate with
// tests/fixtures/runtime/regenerate.sh). GF_RUNTIME_WEIGHTS points the same checks at freshly trained
// weights (the CTest `runtime_trained_tiny` test after `train_tiny`).
fs::path WeightsDir() {
  if (const char* env = std::getenv("GF_RUNTIME_WEIGHTS")) return env;
  return fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights";
}

std::vector<float> ToFloats(const nlohmann::json& j) { return j.get<std::vector<float>>(); }

struct Sample {
  nlohmann::json manifest_line;
  fs::path manifest;
};

// The reference sample's manifest line, to check the C++ preprocessing against PyTorch's inputs.
Sample FindSample(const fs::path& dir, const nlohmann::json& ref) {
  Sample s;
  s.manifest = dir / ref.at("manifest").get<std::string>();
  std::ifstream in(s.manifest);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line);
    if (j.at("id") == ref.at("id")) {
      s.manifest_line = j;
      return s;
    }
  }
  return s;
}

RgbdImage LoadSample(const Sample& s) {
  const auto& j = s.manifest_line;
  const fs::path base = s.manifest.parent_path();
  return LoadRgbdImage(base / j.at("gray").get<std::string>(), base / j.at("depth").get<std::string>(),
                       base / j.at("mask").get<std::string>(), j.at("depth_scale").get<double>(),
                       CameraFromJson(j.at("intrinsics")));
}

// The committed GPNet fixture with the contract robust to camera distance (train_gpnet --contract
// relative: depth input and translation relative to the visible median depth).
fs::path RelativeWeightsDir() { return fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights_relative"; }

void CheckNetAgainstReference(const std::string& name, const fs::path& dir = WeightsDir()) {
  OnnxNet net(dir / (name + ".json"));
  const auto ref = ReadJsonFile(dir / (name + ".reference.json"));
  ASSERT_GE(ref.at("samples").size(), 1u);
  for (const auto& r : ref.at("samples")) {
    std::vector<std::vector<float>> inputs;
    for (const auto& spec : net.contract().inputs) inputs.push_back(ToFloats(r.at("inputs").at(spec.name)));
    const Eigen::VectorXf y = net.Run(inputs);
    const std::vector<float> want = ToFloats(r.at("output"));
    ASSERT_EQ(size_t(y.size()), want.size());
    double worst = 0;
    for (size_t i = 0; i < want.size(); ++i) worst = std::max(worst, double(std::abs(y[i] - want[i])));
    EXPECT_LE(worst, 1e-4) << name << " sample " << r.at("id");

    // The same inputs from the sample's PNGs through the C++ preprocessing.
    const Sample s = FindSample(dir, r);
    ASSERT_FALSE(s.manifest_line.is_null()) << "sample " << r.at("id") << " not in " << s.manifest;
    const RgbdImage im = LoadSample(s);
    for (size_t k = 0; k < net.contract().inputs.size(); ++k) {
      const auto x = PrepareInput(im, net.contract().inputs[k]);
      ASSERT_EQ(x.size(), inputs[k].size());
      double w = 0;
      for (size_t i = 0; i < x.size(); ++i) w = std::max(w, double(std::abs(x[i] - inputs[k][i])));
      EXPECT_LE(w, 1e-5) << "preprocessing of " << net.contract().inputs[k].name;
    }
    const Eigen::VectorXf y2 = net.Run(im);
    EXPECT_LE((y2 - y).cwiseAbs().maxCoeff(), 1e-4);
    if (r.contains("translation_reference_cam")) {
      const auto want_ref = r.at("translation_reference_cam").get<std::vector<double>>();
      const Eigen::Vector3d got_ref = GpnetTranslationReference(net.contract(), im);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(got_ref[k], want_ref[k], 1e-12) << "translation reference";
    } else {
      EXPECT_EQ(net.contract().translation_reference, "none") << "the reference file lacks the translation reference";
    }

    if (name == "srnet") {
      const auto sp = ToFloats(r.at("sphere_points"));
      const auto mp = ToFloats(r.at("mapped_points"));
      Eigen::MatrixX3d P(sp.size() / 3, 3);
      for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << sp[3 * i], sp[3 * i + 1], sp[3 * i + 2];
      const Eigen::MatrixX3d Q = EvaluateHof(y, net.contract().mlp_layers, P, net.contract().mlp_activation);
      double wq = 0;
      for (Eigen::Index i = 0; i < Q.rows(); ++i)
        for (int k = 0; k < 3; ++k) wq = std::max(wq, std::abs(Q(i, k) - mp[3 * i + k]));
      EXPECT_LE(wq, 1e-4) << "HOF mapping MLP";
    }
  }
}

TEST(Weights, GpnetMatchesPytorchReference) { CheckNetAgainstReference("gpnet"); }
TEST(Weights, SrnetMatchesPytorchReference) { CheckNetAgainstReference("srnet"); }
TEST(Weights, DistanceRelativeGpnetMatchesPytorchReference) {
  const NetContract c = ReadNetContract(RelativeWeightsDir() / "gpnet.json");
  ASSERT_EQ(c.translation_reference, "visible_median_depth");
  ASSERT_EQ(c.inputs.at(1).depth_reference, "visible_median");
  CheckNetAgainstReference("gpnet", RelativeWeightsDir());
}

// Weights from before the contract robust to distance have none of its keys: they read as absolute.
// (The committed absolute fixture declares depth_reference "none" as the training scripts now write it.)
TEST(Weights, ContractWithoutReferencesIsAbsolute) {
  const fs::path src = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights";
  EXPECT_EQ(ReadNetContract(src / "gpnet.json").inputs.at(1).depth_reference, "none");
  const fs::path d = testing::TempDir("old_contract");
  auto j = ReadJsonFile(src / "gpnet.json");
  for (auto& in : j.at("inputs")) in.erase("depth_reference");
  j["onnx"] = (src / "gpnet.onnx").string();
  WriteJsonFile(d / "gpnet.json", j);
  const NetContract c = ReadNetContract(d / "gpnet.json");
  EXPECT_EQ(c.translation_reference, "none");
  for (const auto& in : c.inputs) EXPECT_EQ(in.depth_reference, "none") << in.name;
  EXPECT_EQ(DepthReference(c), "none");
  EXPECT_FALSE(c.crop) << "no crop key: no declared label crop";
  fs::remove_all(d);
}

// The MLP layout is outside data: widths whose products overflowed an int (undefined behaviour, then a
// garbage parameter count in the message) and a zero width (accepted before: an MLP of constant output)
// are rejected naming the width. So is an ONNX file ending inside a fixed-size field.
TEST(Weights, ContractMlpWidthsAreChecked) {
  const fs::path src = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights";
  const fs::path d = testing::TempDir("mlp_contract");
  auto j = ReadJsonFile(src / "srnet.json");
  j["onnx"] = (src / "srnet.onnx").string();
  for (const auto& [layers, size] : std::vector<std::pair<std::vector<int>, int>>{
           {{3, 70000, 70000, 3}, 12}, {{3, 0, 3}, 3}, {{3, -2, 3}, 12}}) {
    j["mlp"]["layers"] = layers;
    j["output"]["size"] = size;
    WriteJsonFile(d / "srnet.json", j);
    try {
      ReadNetContract(d / "srnet.json");
      ADD_FAILURE() << "accepted layers of width " << layers.at(1);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("each width must be in [1, 4096], not " + std::to_string(layers.at(1))),
                std::string::npos)
          << e.what();
    }
  }
  std::string onnx;
  {
    std::ifstream in(src / "srnet.onnx", std::ios::binary);
    onnx.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::ofstream(d / "cut.onnx", std::ios::binary) << onnx << char(9 << 3 | 1) << "\x01\x02";
  EXPECT_THROW(ReadOnnxSignature(d / "cut.onnx"), InputError);
  fs::remove_all(d);
}

// The label crop a contract declares (the training scripts' "crop", the labels options' names).
TEST(Weights, ContractDeclaresItsLabelCrop) {
  const fs::path src = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights";
  const fs::path d = testing::TempDir("crop_contract");
  auto j = ReadJsonFile(src / "gpnet.json");
  j["onnx"] = (src / "gpnet.onnx").string();
  j["crop"] = {{"size", 160}, {"crop_margin", 0.5}, {"depth_scale", 0.0005}, {"depth_discontinuity_m", 0.02}};
  WriteJsonFile(d / "gpnet.json", j);
  const NetContract c = ReadNetContract(d / "gpnet.json");
  ASSERT_TRUE(c.crop);
  EXPECT_EQ(c.crop->size, 160);
  EXPECT_EQ(c.crop->margin, 0.5);
  EXPECT_EQ(c.crop->depth_scale, 0.0005);
  EXPECT_EQ(c.crop->depth_discontinuity_m, 0.02);
  // The depth encoding defaults as labels' does.
  j["crop"] = {{"size", 96}, {"crop_margin", 0.25}};
  WriteJsonFile(d / "gpnet.json", j);
  const NetContract c2 = ReadNetContract(d / "gpnet.json");
  ASSERT_TRUE(c2.crop);
  EXPECT_EQ(c2.crop->depth_scale, CropOptions{}.depth_scale);
  EXPECT_EQ(c2.crop->depth_discontinuity_m, CropOptions{}.depth_discontinuity_m);
  fs::remove_all(d);
}


// A small frame: 4 x 4 object pixels at 500 + 3k mm (k = 0..15), one without a reading, one reading off
// the mask; `shift_mm` moves the object away from the camera.
RgbdImage MedianDepthFrame(int shift_mm) {
  RgbdImage im;
  im.camera.width = 8;
  im.camera.height = 6;
  im.camera.fx = im.camera.fy = 400;
  im.camera.cx = 60;
  im.camera.cy = 150;
  im.depth_scale = 0.001;
  im.gray = cv::Mat(6, 8, CV_8U, cv::Scalar(128));
  im.depth = cv::Mat(6, 8, CV_16U, cv::Scalar(0));
  im.mask = cv::Mat(6, 8, CV_8U, cv::Scalar(0));
  for (int k = 0; k < 16; ++k) {
    im.mask.at<uint8_t>(1 + k / 4, 2 + k % 4) = 255;
    im.depth.at<uint16_t>(1 + k / 4, 2 + k % 4) = uint16_t(500 + 3 * k + shift_mm);
  }
  im.depth.at<uint16_t>(1, 2) = 0;
  im.depth.at<uint16_t>(0, 0) = 900;
  im.source = "frame";
  return im;
}

// The same known answers as graspforge_nets' DistanceContractTest (scripts/test_graspforge_nets.py).
TEST(Weights, VisibleMedianDepthKnownAnswer) {
  RgbdImage im = MedianDepthFrame(0);
  EXPECT_NEAR(VisibleMedianDepth(im, 128), 0.524, 1e-12);  // 15 readings 503 ... 545: the 8th
  im.depth.at<uint16_t>(1, 2) = 500;
  EXPECT_NEAR(VisibleMedianDepth(im, 128), 0.5225, 1e-12);  // 16: (521 + 524) / 2
  im.mask.setTo(0);
  EXPECT_THROW(VisibleMedianDepth(im, 128), InputError);
}

TEST(Weights, RelativeDepthInputIsTheSameAtAnyDistance) {
  NetInputSpec spec;
  spec.name = "depth";
  spec.source = "depth";
  spec.height = 6;
  spec.width = 8;
  spec.divisor = 0.01;
  spec.background = -3;
  spec.depth_reference = "visible_median";
  const std::vector<float> near = PrepareInput(MedianDepthFrame(0), spec);
  EXPECT_EQ(PrepareInput(MedianDepthFrame(200), spec), near);
  EXPECT_EQ(near[1 * 8 + 2], -3.0f);
  EXPECT_NEAR(near[4 * 8 + 5], (0.545 - 0.524) / 0.01, 1e-5);
  spec.depth_reference = "none";  // the absolute contract sees the 20 cm
  spec.offset = 0.5;
  EXPECT_NEAR(PrepareInput(MedianDepthFrame(200), spec)[4 * 8 + 5] - PrepareInput(MedianDepthFrame(0), spec)[4 * 8 + 5],
              20.0, 1e-4);
}


// Errors: a contract that disagrees with its ONNX file.

void ExpectContractRejected(const std::function<void(nlohmann::json*)>& edit, const std::string& what) {
  const fs::path src = WeightsDir();
  const fs::path d = testing::TempDir("bad");
  fs::copy_file(src / "gpnet.onnx", d / "gpnet.onnx");
  auto j = ReadJsonFile(src / "gpnet.json");
  edit(&j);
  WriteJsonFile(d / "gpnet.json", j);
  try {
    OnnxNet net(d / "gpnet.json");
    ADD_FAILURE() << "accepted a contract with " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.exit_code(), 3);
    EXPECT_NE(std::string(e.what()).find("gpnet.json"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(Weights, ContractNotMatchingOnnxIsInputError) {
  ExpectContractRejected([](nlohmann::json* j) { (*j)["inputs"][0]["height"] = (*j)["inputs"][0]["height"].get<int>() + 8; },
                         "a wrong input size");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["inputs"][0]["name"] = "grey"; }, "a wrong input name");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["inputs"].erase(1); }, "a missing input");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["output"]["name"] = "pose"; }, "a wrong output name");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["model"] = "srnet"; }, "no MLP layout");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["onnx"] = "missing.onnx"; }, "a missing ONNX file");
}

TEST(Weights, BadReferencesAreRejected) {
  ExpectContractRejected([](nlohmann::json* j) { (*j)["inputs"][1]["depth_reference"] = "mean"; },
                         "an unknown depth reference");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["inputs"][0]["depth_reference"] = "visible_median"; },
                         "a depth reference on the gray input");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["output"]["translation_reference"] = "centroid"; },
                         "an unknown translation reference");
}

TEST(Weights, BadCropIsRejected) {
  ExpectContractRejected([](nlohmann::json* j) { (*j)["crop"] = {{"crop_margin", 0.3}}; }, "a crop without size");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["crop"] = {{"size", 224}}; }, "a crop without margin");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["crop"] = {{"size", 8}, {"crop_margin", 0.3}}; },
                         "a crop below 16 px");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["crop"] = {{"size", 224}, {"crop_margin", -0.1}}; },
                         "a negative crop margin");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["crop"] = {{"size", 224}, {"crop_margin", 0.3}, {"depth_scale", 0}}; },
                         "a zero crop depth scale");
  ExpectContractRejected([](nlohmann::json* j) { (*j)["crop"] = {{"size", "224"}, {"crop_margin", 0.3}}; },
                         "a crop size that is not a number");
}

// infer --raw's crop: the contracts' label crop, a flag overriding it with a note, the labels defaults
// where nothing declares one, and an error when the two networks declare different crops.
TEST(Weights, RawFrameCropComesFromTheContracts) {
  NetContract g, sr, none;
  g.contract_file = "gpnet.json";
  sr.contract_file = "srnet.json";
  g.crop = CropOptions{};
  g.crop->size = 160;
  g.crop->margin = 0.5;
  std::vector<std::string> notes;
  CropOptions c = RawFrameCrop(&g, nullptr, std::nullopt, std::nullopt, &notes);
  EXPECT_EQ(c.size, 160);
  EXPECT_EQ(c.margin, 0.5);
  EXPECT_TRUE(notes.empty());
  // Without declared crops: the labels defaults (224, 0.30), as before the key.
  c = RawFrameCrop(&none, nullptr, std::nullopt, std::nullopt, &notes);
  EXPECT_EQ(c.size, CropOptions{}.size);
  EXPECT_EQ(c.margin, CropOptions{}.margin);
  c = RawFrameCrop(nullptr, &none, 128, 0.2, &notes);
  EXPECT_EQ(c.size, 128);
  EXPECT_EQ(c.margin, 0.2);
  EXPECT_TRUE(notes.empty()) << "nothing declared, nothing overridden";
  // A flag that agrees says nothing; one that differs overrides, and says so.
  c = RawFrameCrop(&g, &none, 160, std::nullopt, &notes);
  EXPECT_TRUE(notes.empty());
  c = RawFrameCrop(&g, &none, 224, 0.3, &notes);
  EXPECT_EQ(c.size, 224);
  EXPECT_EQ(c.margin, 0.3);
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("--crop-size 224 overrides the size 160"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("--crop-margin 0.3 overrides the crop_margin 0.5"), std::string::npos) << notes[1];
  // SRNet's crop alone; both the same; both different: one crop cannot serve both.
  notes.clear();
  sr.crop = g.crop;
  EXPECT_EQ(RawFrameCrop(nullptr, &sr, std::nullopt, std::nullopt, &notes).size, 160);
  EXPECT_EQ(RawFrameCrop(&g, &sr, std::nullopt, std::nullopt, &notes).size, 160);
  sr.crop->size = 224;
  EXPECT_THROW(RawFrameCrop(&g, &sr, std::nullopt, std::nullopt, &notes), UsageError);
  EXPECT_EQ(RawFrameCrop(&g, &sr, 224, std::nullopt, &notes).size, 224) << "the flag settles it";
  sr.crop->depth_scale = 0.0001;
  EXPECT_THROW(RawFrameCrop(&g, &sr, 224, std::nullopt, &notes), UsageError);
}

TEST(Weights, CorruptOnnxIsInputError) {
  const fs::path d = testing::TempDir("corrupt");
  fs::copy_file(WeightsDir() / "gpnet.json", d / "gpnet.json");
  std::ofstream(d / "gpnet.onnx") << "not a model";
  EXPECT_THROW(OnnxNet(d / "gpnet.json"), InputError);
  fs::remove_all(d);
}

TEST(Weights, WrongInputCountOrSizeIsRejected) {
  OnnxNet net(WeightsDir() / "gpnet.json");
  EXPECT_THROW(net.Run({std::vector<float>(10)}), InputError);
  const auto& s = net.contract().inputs[0];
  std::vector<std::vector<float>> bad{std::vector<float>(size_t(s.height) * s.width),
                                      std::vector<float>(7)};
  EXPECT_THROW(net.Run(bad), InputError);
}

TEST(Weights, NonFiniteInputGivesInputErrorNotGarbage) {
  OnnxNet net(WeightsDir() / "gpnet.json");
  std::vector<std::vector<float>> x;
  for (const auto& s : net.contract().inputs)
    x.emplace_back(size_t(s.height) * s.width, std::numeric_limits<float>::quiet_NaN());
  try {
    net.Run(x, "nan-sample");
    ADD_FAILURE() << "a NaN input gave a finite output";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "nan-sample");
  }
}

TEST(Weights, EmptyMaskAndSizeMismatchAreInputErrors) {
  RgbdImage im;
  im.camera.width = 8;
  im.camera.height = 6;
  im.gray = cv::Mat(6, 8, CV_8U, cv::Scalar(100));
  im.depth = cv::Mat(6, 8, CV_16U, cv::Scalar(500));
  im.mask = cv::Mat(6, 8, CV_8U, cv::Scalar(0));
  im.source = "empty";
  EXPECT_THROW(CheckRgbdImage(im), InputError);
  im.mask.at<uint8_t>(2, 3) = 255;
  EXPECT_THROW(CheckRgbdImage(im), InputError);  // one pixel: fewer than the alignment needs (issue 16)
  im.mask(cv::Rect(1, 1, 5, 2)).setTo(255);
  EXPECT_NO_THROW(CheckRgbdImage(im));  // kMinObjectPixels
  im.camera.width = 9;
  EXPECT_THROW(CheckRgbdImage(im), InputError);
}

TEST(Hof, LayoutIsRowMajorWeightsThenBiases) {
  // 3 -> 2 -> 3 with hand-written weights.
  const std::vector<int> layers{3, 2, 3};
  Eigen::VectorXf th(3 * 2 + 2 + 2 * 3 + 3);
  th << 1, 0, 0, 0, 2, 0,  // W1 rows
      0.5, -10,            // b1 (second unit always off)
      1, 0, 0, 1, 0, 0,    // W2 (3x2 row-major)
      0, 0, 0.25;          // b2
  Eigen::MatrixX3d p(1, 3);
  p << 1, 1, 1;
  const Eigen::MatrixX3d q = EvaluateHof(th, layers, p);
  EXPECT_NEAR(q(0, 0), 1.5, 1e-12);
  EXPECT_NEAR(q(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(q(0, 2), 0.25, 1e-12);
  EXPECT_THROW(EvaluateHof(th.head(5), layers, p), ValueError);
}

TEST(Hof, SpherePointsAreUnitAndSeeded) {
  const auto a = UnitSpherePoints(500, 3), b = UnitSpherePoints(500, 3), c = UnitSpherePoints(500, 4);
  EXPECT_TRUE(a.isApprox(b));
  EXPECT_FALSE(a.isApprox(c));
  EXPECT_NEAR(a.rowwise().norm().minCoeff(), 1.0, 1e-12);
  EXPECT_LT(a.colwise().mean().norm(), 0.1);
}

}  // namespace
}  // namespace gf

// ---------------------------------------------------------------------------------------------------
// Alignment and refinement on synthetic views with known truth.

#include "core/random.h"
#include "runtime/runtime.h"
#include "runtime/registration.h"
#include "testing/eigen_matchers.h"
#include "testing/meshes.h"
#include "testing/synthetic_view.h"

namespace gf {
namespace {

using testing::LObjectMesh;
using testing::RenderSyntheticView;
using testing::SyntheticView;

// Snapping and srnet+orient: refine_test.cc.

// The library never prints: ICP from a start where no point has a correspondence is what a coarse
// reconstruction gives, and PCL printed "Not enough correspondences found" for each (thousands of lines
// on evaluate's stderr); the returned transform is the start, which the candidates' scores judge.
TEST(Align, IcpWithoutCorrespondencesPrintsNothing) {
  const Eigen::MatrixX3d target = SampleMeshSurface(LObjectMesh(), 500, 1);
  const Eigen::MatrixX3d source = target.rowwise() + Eigen::RowVector3d(1.0, 0, 0);
  ::testing::internal::CaptureStderr();
  const Eigen::Isometry3d T = RefineByIcp(source, target, Eigen::Isometry3d::Identity(), 30, 0.01);
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "");
  EXPECT_TRUE(T.matrix().allFinite());
}

TEST(Align, RegistersDemoLikeViewsWithGlobalInitialisation) {
  const int kViews = std::getenv("GF_ALIGN_VIEWS") ? std::atoi(std::getenv("GF_ALIGN_VIEWS")) : 8;
  const TriMesh mesh = LObjectMesh();
  const Eigen::MatrixX3d dense = SampleMeshSurface(mesh, 150000, 3);
  const Eigen::MatrixX3d model = SampleMeshSurface(mesh, 3000, 4);
  AlignOptions global, centroid;
  centroid.init = AlignInit::kCentroid;
  int views = 0, ok_global = 0, ok_centroid = 0;
  std::vector<double> et, er;
  for (double elev : {25.0, 45.0, 65.0})
    for (int k = 0; k < kViews; ++k) {
      const SyntheticView v = RenderSyntheticView(mesh, dense, elev, 360.0 / kViews * k + 5, 0.001, k);
      if (v.visible_fraction < 0.30) continue;
      ++views;
      const Eigen::MatrixX3d vis = VisibleCloud(v.image);
      for (int pass = 0; pass < 2; ++pass) {
        const AlignResult a = AlignToVisible(model, vis, pass ? centroid : global, TablePrior{v.T_cam_table}, &v.image);
        const double t = (a.T_cam_obj.translation() - v.T_cam_obj.translation()).norm();
        const double deg = RotationAngle(a.T_cam_obj.linear(), v.T_cam_obj.linear()) * 180 / M_PI;
        const bool ok = t <= 0.003 && deg <= 2.0;
        (pass ? ok_centroid : ok_global) += ok;
        if (!ok && !pass)
          std::printf("  global miss: elevation %.0f turntable %.0f visible %.2f: %.1f mm %.1f deg fitness %.2f violation %.3f\n",
                      elev, 360.0 / kViews * k + 5, v.visible_fraction, t * 1000, deg, a.fitness, a.violation);
        if (!pass) {
          et.push_back(t);
          er.push_back(deg);
        }
      }
    }
  ASSERT_GE(views, 12);
  std::sort(et.begin(), et.end());
  std::sort(er.begin(), er.end());
  std::printf("registration over %d views: global %d ok, centroid ICP %d ok; global median %.2f mm %.2f deg, "
              "max %.2f mm %.2f deg\n", views, ok_global, ok_centroid, et[et.size() / 2] * 1000, er[er.size() / 2],
              et.back() * 1000, er.back());
  EXPECT_GE(ok_global, std::ceil(0.95 * views));
  EXPECT_GT(ok_global, ok_centroid);
}

// The view frame of GPNet labels (training: graspforge_nets.view_rotation): the ray through the image
// centre becomes the optical axis, by the smallest rotation; the figures are the Python function's.
TEST(Weights, ViewRotationMatchesTrainingAndCentresTheImage) {
  PinholeCamera cam;
  cam.fx = cam.fy = 490.119658119658;
  cam.cx = 111.5;
  cam.cy = 140.25;
  cam.width = cam.height = 224;
  const Eigen::Matrix3d R = ViewRotation(cam);
  Eigen::Matrix3d python;
  python << 1, 0, 0, 0, 0.998283979582, 0.05855848452, 0, -0.05855848452, 0.998283979582;
  EXPECT_LT((R - python).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::Vector3d centre_ray(((cam.width - 1) / 2.0 - cam.cx) / cam.fx, ((cam.height - 1) / 2.0 - cam.cy) / cam.fy, 1);
  EXPECT_LT((R * centre_ray.normalized() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  cam.cx = 111.5;
  cam.cy = 111.5;  // a centred principal point: the view frame is the camera frame
  EXPECT_TRUE(ViewRotation(cam).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

// Symmetries and visibility on known shapes: a box has the four half-turns about its axes (a box with
// two equal sides would have more), the L-object none; a view's visible fraction of a box is the
// area of the faces turned to the camera.
TEST(Registration, SymmetriesAndVisibleFraction) {
  const Eigen::Vector3d size(0.06, 0.04, 0.12);
  const TriMesh box = testing::MakeBox(size);
  const auto sym_box = ModelSymmetries(SampleMeshSurface(box, 4000, 1));
  EXPECT_EQ(sym_box.size(), 4u);
  for (size_t i = 1; i < sym_box.size(); ++i) {  // half turns about the centre; the first is the identity
    EXPECT_NEAR(RotationAngle(sym_box[i].linear(), Eigen::Matrix3d::Identity()), M_PI, 0.01);
    const Eigen::Vector3d centre(0, 0, 0.06);
    EXPECT_LT((sym_box[i] * centre - centre).norm(), 0.001);
  }
  EXPECT_TRUE(sym_box[0].isApprox(Eigen::Isometry3d::Identity()));
  const TriMesh l = LObjectMesh();
  const Eigen::MatrixX3d l_points = SampleMeshSurface(l, 4000, 1);
  EXPECT_EQ(ModelSymmetries(l_points).size(), 1u);
  // An estimate a half turn off is exact up to the box's symmetry, and not for the L.
  const Eigen::Isometry3d T_true = Eigen::Translation3d(0.01, 0.02, 0.5) * Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX());
  const Eigen::Isometry3d flipped = T_true * Eigen::Translation3d(0, 0, 0.06) * RotZ(M_PI) * Eigen::Translation3d(0, 0, -0.06);
  EXPECT_LT(SymmetricPoseError(flipped, T_true, sym_box).r_deg, 0.5);
  EXPECT_LT(SymmetricPoseError(flipped, T_true, sym_box).t_m, 0.001);
  EXPECT_GT(SymmetricPoseError(flipped, T_true, ModelSymmetries(l_points)).r_deg, 170);

  // A convex box shows exactly the faces that face the camera: the analytic fraction.
  const Eigen::MatrixX3d dense = SampleMeshSurface(box, 150000, 3);
  const SurfaceSample surface = SampleMeshSurfaceWithNormals(box, 20000, 5);
  // (Views whose faces are all well inside VisibleFraction's 80 degree limit, or well outside it.)
  for (double elevation : {25.0, 45.0})
    for (double turntable : {30.0, 55.0}) {
      const SyntheticView v = RenderSyntheticView(box, dense, elevation, turntable, 0.0005, 1);
      const Eigen::Vector3d cam_obj = v.T_cam_obj.inverse().translation();
      const Eigen::Vector3d h = size / 2;
      double facing = 0;
      const double area[3] = {size.y() * size.z(), size.x() * size.z(), size.x() * size.y()};
      for (int axis = 0; axis < 3; ++axis)
        for (int sign : {-1, 1}) {
          Eigen::Vector3d centre(0, 0, h.z());
          centre[axis] += sign * h[axis];
          if (sign * (cam_obj - centre)[axis] > 0) facing += area[axis];
        }
      const double analytic = facing / (2 * (area[0] + area[1] + area[2]));
      EXPECT_NEAR(VisibleFraction(surface, v.T_cam_obj, v.image), analytic, 0.03) << elevation << " " << turntable;
      EXPECT_LT(VisibleFraction(surface, v.T_cam_obj * Eigen::Translation3d(0.03, 0, 0), v.image), analytic - 0.1);
    }
}

}  // namespace
}  // namespace gf

namespace gf {
namespace {

// PoseFromLabel12: [t, R row-major] -> the nearest rigid transform; a non-finite or degenerate output
// is an InputError naming the image.
TEST(Infer, PoseFromLabel12IsTheNearestRigidTransform) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.03, -0.05, 0.42);
  Eigen::VectorXf y(12);
  for (int k = 0; k < 3; ++k) y[k] = float(T.translation()[k]);
  for (int k = 0; k < 9; ++k) y[3 + k] = float(T.linear()(k / 3, k % 3));
  EXPECT_THAT(PoseFromLabel12(y, "img"), testing::IsNearTransform(T, 1e-6, 1e-6));
  // A scaled, slightly sheared rotation block: projected back onto SO(3), translation kept.
  Eigen::VectorXf noisy = y;
  for (int k = 3; k < 12; ++k) noisy[k] = 1.5f * y[k] + (k == 4 ? 0.02f : 0.0f);
  const Eigen::Isometry3d P = PoseFromLabel12(noisy, "img");
  EXPECT_LT((P.linear() * P.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(P.linear().determinant(), 1.0, 1e-9);
  EXPECT_THAT(P, testing::IsNearTransform(T, 1e-6, 0.02));
  Eigen::VectorXf bad = y;
  bad[7] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(PoseFromLabel12(bad, "img"), InputError);
  bad = y;
  bad.tail<9>().setZero();
  EXPECT_THROW(PoseFromLabel12(bad, "img"), InputError);
  EXPECT_THROW(PoseFromLabel12(Eigen::VectorXf::Zero(11), "img"), InputError);
}

// GpnetGraspInCamera inverts the training's view-frame label (graspforge_nets.label12_in_view:
// T_view_grasp = R_view_cam T_cam_grasp) for a crop's off-centre principal point, on a fixture
// sample's label; a "cam" output is read as it is.
TEST(Infer, GpnetGraspInCameraInvertsTheViewFrameLabel) {
  const fs::path manifest = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/labels/box_a/labels/manifest.jsonl";
  std::ifstream lines(manifest);
  std::string first;
  ASSERT_TRUE(std::getline(lines, first)) << manifest;
  const nlohmann::json sample = nlohmann::json::parse(first);
  const Eigen::Isometry3d T_cam_grasp = TransformFromJson(sample.at("T_cam_grasp"));
  PinholeCamera cam = CameraFromJson(sample.at("intrinsics"));
  cam.cx = 0.3 * cam.width;
  cam.cy = 0.65 * cam.height;
  const Eigen::Matrix3d R_view_cam = ViewRotation(cam);
  ASSERT_GT(Eigen::AngleAxisd(R_view_cam).angle(), 0.2);
  Eigen::Isometry3d T_view_grasp = Eigen::Isometry3d::Identity();
  T_view_grasp.linear() = R_view_cam * T_cam_grasp.linear();
  T_view_grasp.translation() = R_view_cam * T_cam_grasp.translation();
  Eigen::VectorXf label12(12);
  for (int k = 0; k < 3; ++k) label12[k] = float(T_view_grasp.translation()[k]);
  for (int k = 0; k < 9; ++k) label12[3 + k] = float(T_view_grasp.linear()(k / 3, k % 3));
  // float rounding of the 12 numbers: measured below 1e-7 m and 1e-7 rad; allowed 1e-6 each.
  EXPECT_THAT(GpnetGraspInCamera(label12, "view", cam, "img"), testing::IsNearTransform(T_cam_grasp, 1e-6, 1e-6));
  EXPECT_THAT(GpnetGraspInCamera(label12, "cam", cam, "img"), testing::IsNearTransform(T_view_grasp, 1e-6, 1e-6));
  // The crop moved the label by centimetres: the frames are far apart here.
  EXPECT_GT((T_view_grasp.translation() - T_cam_grasp.translation()).norm(), 0.05);
  label12[0] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(GpnetGraspInCamera(label12, "view", cam, "img"), InputError);
}

// The committed GPNet fixture regresses in the view frame ("frame": "view"): RunInfer maps its
// T_view_grasp back to the camera, T_cam_grasp = R_view_cam^T T_view_grasp. A copy of its contract
// reading "cam" (weights from before the view frame) runs the same network on one image: same 12
// numbers, two readings.
TEST(Infer, GpnetViewFrameOutputIsMappedBackToTheCamera) {
  const OnnxNet view_net(WeightsDir() / "gpnet.json");
  ASSERT_EQ(view_net.contract().output_frame, "view");
  const fs::path dir = testing::TempDir("gpnet_cam");
  fs::copy_file(WeightsDir() / "gpnet.onnx", dir / "gpnet.onnx");
  nlohmann::json contract = ReadJsonFile(WeightsDir() / "gpnet.json");
  contract["onnx"] = "gpnet.onnx";
  contract["output"]["frame"] = "cam";
  std::ofstream(dir / "cam.json") << contract.dump();
  const OnnxNet cam_net(dir / "cam.json");

  const nlohmann::json ref = ReadJsonFile(WeightsDir() / "gpnet.reference.json").at("samples").at(0);
  const Sample s = FindSample(WeightsDir(), ref);
  ASSERT_FALSE(s.manifest_line.is_null());
  InferInputs in;
  in.image = LoadSample(s);
  // A crop that lay off the original image's centre: a principal point far from the image centre.
  in.image.camera.cx = 0.25 * in.image.camera.width;
  in.image.camera.cy = 0.7 * in.image.camera.height;
  const Eigen::Matrix3d R_view_cam = ViewRotation(in.image.camera);
  ASSERT_GT(Eigen::AngleAxisd(R_view_cam).angle(), 0.2);
  in.gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  InferOptions o;
  o.proposal = Proposal::kGpnet;
  o.refine = Refine::kNone;
  in.gpnet = &view_net;
  const InferResult as_view = RunInfer(in, o);
  in.gpnet = &cam_net;
  const InferResult as_cam = RunInfer(in, o);
  const Eigen::Isometry3d T_net = PoseFromLabel12(view_net.Run(in.image), "img");
  // Same numbers, so only rounding differs: measured 0 m and 6.7e-8 rad (the matcher's angle, acos near
  // 1, resolves ~1e-8 rad); allowed 1e-9 m and 1e-6 rad.
  EXPECT_THAT(as_cam.T_cam_proposal, testing::IsNearTransform(T_net, 1e-9, 1e-6));
  Eigen::Isometry3d T_cam_view = Eigen::Isometry3d::Identity();
  T_cam_view.linear() = R_view_cam.transpose();
  EXPECT_THAT(as_view.T_cam_proposal, testing::IsNearTransform(T_cam_view * T_net, 1e-9, 1e-6));
  // Not the other way round (R_view_cam instead of its inverse), which a symmetric test would miss.
  Eigen::Isometry3d T_wrong = Eigen::Isometry3d::Identity();
  T_wrong.linear() = R_view_cam;
  EXPECT_GT((as_view.T_cam_proposal.translation() - (T_wrong * T_net).translation()).norm(), 0.01);
}

// "visible_median_depth": the network's translation is relative to the view axis's point at the
// visible median depth; GpnetGraspInCamera adds it back after the view frame's rotation.
TEST(Infer, GpnetTranslationIsRelativeToTheVisibleMedianDepth) {
  const RgbdImage im = MedianDepthFrame(0);
  NetContract contract;
  contract.model = "gpnet";
  EXPECT_EQ(GpnetTranslationReference(contract, im), Eigen::Vector3d::Zero());
  contract.translation_reference = "visible_median_depth";
  const Eigen::Vector3d ray((3.5 - 60) / 400, (2.5 - 150) / 400, 1);
  const Eigen::Vector3d ref_cam = GpnetTranslationReference(contract, im);
  EXPECT_LT((ref_cam - 0.524 * ray).norm(), 1e-15);
  // A grasp regressed 3 cm beyond the reference along the view axis, turned 90 deg about it.
  Eigen::VectorXf label12(12);
  label12 << 0, 0, 0.03, 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Isometry3d T_cam_grasp = GpnetGraspInCamera(label12, "view", im.camera, "img", ref_cam);
  EXPECT_LT((T_cam_grasp.translation() - (0.524 + 0.03 / ray.norm()) * ray).norm(), 1e-7);
  EXPECT_LT((T_cam_grasp.linear().col(2) - ray.normalized()).norm(), 1e-7);
}

// The same object moved along the view axis: a network with the relative contract sees the same input
// and proposes the same grasp moved with the object, exactly (known answer: the depth shift times the
// image centre's ray). One with the absolute contract (the committed fixture) does not.
TEST(Infer, RelativeGpnetProposalMovesWithTheObject) {
  const nlohmann::json ref = ReadJsonFile(RelativeWeightsDir() / "gpnet.reference.json").at("samples").at(0);
  const Sample s = FindSample(RelativeWeightsDir(), ref);
  ASSERT_FALSE(s.manifest_line.is_null());
  InferInputs in;
  in.image = LoadSample(s);
  in.gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  RgbdImage further = in.image;
  further.depth = in.image.depth.clone();
  const int shift_units = 150;
  for (int y = 0; y < further.depth.rows; ++y)
    for (int x = 0; x < further.depth.cols; ++x)
      if (further.depth.at<uint16_t>(y, x) > 0) further.depth.at<uint16_t>(y, x) += shift_units;
  const PinholeCamera& c = in.image.camera;
  const Eigen::Vector3d shift_cam = shift_units * in.image.depth_scale *
      Eigen::Vector3d(((c.width - 1) / 2.0 - c.cx) / c.fx, ((c.height - 1) / 2.0 - c.cy) / c.fy, 1);
  InferOptions o;
  o.proposal = Proposal::kGpnet;
  o.refine = Refine::kNone;
  for (const fs::path& dir : {RelativeWeightsDir(), fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights"}) {
    const OnnxNet net(dir / "gpnet.json");
    in.gpnet = &net;
    in.image = LoadSample(s);
    const Eigen::Isometry3d T_near = RunInfer(in, o).T_cam_proposal;
    in.image = further;
    const Eigen::Isometry3d T_far = RunInfer(in, o).T_cam_proposal;
    const double miss = (T_far.translation() - T_near.translation() - shift_cam).norm();
    if (dir == RelativeWeightsDir()) {
      // Same input, same 12 numbers: only the reference moved. Measured 0 m; allowed 1e-9 m.
      EXPECT_LT(miss, 1e-9);
      EXPECT_LT((T_far.linear() - T_near.linear()).norm(), 1e-12);
    } else {
      EXPECT_GT(miss, 0.02) << "the absolute contract followed the object";
    }
    std::printf("%s: the proposal misses the object's 15 cm move by %.3g mm\n", dir.filename().c_str(), 1e3 * miss);
  }

  // infer.gpnet_recentre_depth on the absolute fixture: both images reach the network with the object
  // at the training mean depth, and each proposal is moved back by its own shift along the optical
  // axis (known answer: 15 cm along z, whole depth units either way).
  const OnnxNet absolute(fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime/weights/gpnet.json");
  in.gpnet = &absolute;
  o.gpnet_recentre_depth = true;
  in.image = LoadSample(s);
  const Eigen::Isometry3d T_near = RunInfer(in, o).T_cam_proposal;
  in.image = further;
  const Eigen::Isometry3d T_far = RunInfer(in, o).T_cam_proposal;
  EXPECT_LT((T_far.translation() - T_near.translation() - Eigen::Vector3d(0, 0, 0.150)).norm(), 1e-9);
  EXPECT_LT((T_far.linear() - T_near.linear()).norm(), 1e-12);
  // The relative fixture declares its input relative already: recentring on top of it is refused
  // (a usage error before any work), not silently ignored.
  const OnnxNet relative(RelativeWeightsDir() / "gpnet.json");
  in.gpnet = &relative;
  EXPECT_THROW(RunInfer(in, o), UsageError);
  EXPECT_NE(CheckInferWeights(o, &relative).find("depth_reference \"visible_median\""), std::string::npos)
      << CheckInferWeights(o, &relative);
  EXPECT_EQ(CheckInferWeights(o, &absolute), "");
  EXPECT_EQ(CheckInferWeights(o, nullptr), "");
  o.gpnet_recentre_depth = false;
  EXPECT_EQ(CheckInferWeights(o, &relative), "");
  EXPECT_NO_THROW(RunInfer(in, o));
}

}  // namespace
}  // namespace gf
