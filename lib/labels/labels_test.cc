#include "labels/labels.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/json_io.h"
#include "core/stored_path.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "labels/labels_internal.h"
#include "testing/exact_box_capture.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using testing::SyntheticBoxExemplar;
using testing::SyntheticCaptureSpec;
using testing::WriteSyntheticCapture;

fs::path TempRoot() {
  static const fs::path root = testing::TempDir("labels");
  return root;
}

// A top grasp across the box's thin (x) side, 15 mm below its top, off the axis.
ExemplarFile BoxExemplar(const SyntheticCaptureSpec& spec) {
  return SyntheticBoxExemplar(spec, Eigen::Vector2d(0.003, -0.01));
}

SyntheticCaptureSpec SmallSpec(const std::string& object = "box") {
  SyntheticCaptureSpec s;
  s.object = object;
  s.steps = 12;
  return s;
}

// One capture + exemplar shared by the tests (written once).
struct Fixture {
  SyntheticCaptureSpec spec = SmallSpec();
  fs::path capture, exemplar, mesh;
  Fixture() {
    const fs::path dir = TempRoot() / "box";
    capture = dir / "capture";
    WriteSyntheticCapture(capture, spec);
    exemplar = dir / "exemplar.json";
    WriteExemplarFile(exemplar, BoxExemplar(spec));
    mesh = capture / "truth/mesh.ply";
  }
};
const Fixture& F() {
  static const Fixture f;
  return f;
}

LabelsOptions Augmenting(int n) {
  LabelsOptions o;
  o.augment = n;
  o.augmentation.pan_deg = 20;
  o.augmentation.tilt_deg = 20;
  o.augmentation.roll_deg = 180;
  return o;
}

fs::path Out(const std::string& name) { return TempRoot() / "out" / name; }

TEST(Labels, DefaultOptionsAreValid) {
  EXPECT_EQ(LabelsOptions{}.Check(), "");
  LabelsOptions o;
  o.augmentation.scale_min = 2, o.augmentation.scale_max = 1;
  EXPECT_NE(o.Check(), "");
  o = {};
  EXPECT_THROW(ApplyOptionOverrides({{"split", "validation"}}, &o), UsageError);
  o = {};
  o.augmentation.pan_deg = 90;
  EXPECT_NE(o.Check(), "");
}

TEST(Labels, EverySampleLabelIsExactAndDepthLiesOnTheSurface) {
  const auto& f = F();
  const fs::path out = Out("exact");
  const LabelsResult r = MakeLabels(f.capture, f.exemplar, f.mesh, out, Augmenting(2), 7, 2);
  EXPECT_EQ(r.views, 36u);
  EXPECT_EQ(r.samples, 108u);
  const auto samples = ReadManifest(out / "manifest.jsonl");
  ASSERT_EQ(samples.size(), 108u);
  const ExemplarFile e = ReadExemplarFile(f.exemplar);
  const Capture cap = ReadCapture(f.capture);
  for (const auto& s : samples) {
    const Eigen::Isometry3d T_cam_obj = TransformFromJson(s["T_cam_obj"]);
    const Eigen::Isometry3d T_cam_grasp = TransformFromJson(s["T_cam_grasp"]);
    EXPECT_LE((T_cam_grasp.matrix() - (T_cam_obj * e.grasp.T_obj_grasp).matrix()).cwiseAbs().maxCoeff(), 1e-9);
    const auto l = s["label12"].get<std::vector<double>>();
    ASSERT_EQ(l.size(), 12u);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(l[k], T_cam_grasp.translation()[k], 1e-12);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(l[3 + k], T_cam_grasp.linear()(k / 3, k % 3), 1e-12);
    // The unaugmented sample's camera is the capture's own.
    if (!s["augmentation"]["augmented"].get<bool>()) {
      const auto& frame = cap.frames[s["source_frame"].get<size_t>()];
      EXPECT_LE((T_cam_obj.matrix() - cap.T_cam_obj(frame).matrix()).cwiseAbs().maxCoeff(), 1e-12);
    }
    for (const char* key : {"gray", "depth", "mask", "srnet_target", "mesh"})
      EXPECT_TRUE(fs::is_regular_file(out / s[key].get<std::string>())) << s[key];
    EXPECT_EQ(s["intrinsics"]["width"].get<int>(), 224);
  }
  const LabelsCheck c = CheckLabels(out / "manifest.jsonl", f.mesh, 2, 2);
  EXPECT_EQ(c.augmented, 72u);
  EXPECT_LE(c.max_label_error, 1e-9);
  EXPECT_LE(c.median_surface_error_m, 0.0015);
  // Independent of the poses the stage wrote: every augmented sample's tool point against its source
  // view's, through the homography (measured 1.3e-13 px), and the true mesh projected through each
  // sample's own intrinsics and T_cam_obj against its mask (IoU measured >= 0.980; a 1 px shift of a
  // ~100 px box costs ~0.02) and its depth (per-sample median measured <= 0.67 mm, the augmentation's
  // 0.5 mm depth noise included).
  EXPECT_EQ(c.tool_point_samples, 72u);
  EXPECT_LE(c.max_tool_point_px, 0.1);
  EXPECT_GE(c.min_mask_iou, 0.97);
  EXPECT_LE(c.max_median_depth_error_m, 0.001);
  EXPECT_GT(c.surface_points, 72u * 2000);
  EXPECT_EQ(c.failed_samples, 0u);
  std::printf("surface error median %.3f mm p95 %.3f mm; tool point %.3g px (%zu samples); mask IoU min %.4f; "
              "depth error max %.3f mm\n",
              1e3 * c.median_surface_error_m, 1e3 * c.p95_surface_error_m, c.max_tool_point_px, c.tool_point_samples,
              c.min_mask_iou, 1e3 * c.max_median_depth_error_m);
  EXPECT_TRUE(fs::is_regular_file(out / "contact_sheet.png"));
  const cv::Mat sheet = cv::imread((out / "contact_sheet.png").string());
  EXPECT_EQ(sheet.cols, 8 * 224);
  EXPECT_EQ(sheet.rows, 6 * 224);
}

// infer --raw builds a raw frame's crop with MakeTrainingCrop (io/crop.h): it must be, to the bit, the
// unaugmented sample labels wrote of that frame (images and intrinsics), augmenting or not.
TEST(Labels, UnaugmentedSampleIsTheTrainingCropOfItsFrame) {
  const auto& f = F();
  const fs::path out = Out("training_crop");
  const LabelsOptions o = Augmenting(1);
  MakeLabels(f.capture, f.exemplar, f.mesh, out, o, 5, 2);
  const Capture cap = ReadCapture(f.capture);
  size_t compared = 0;
  for (const auto& s : ReadManifest(out / "manifest.jsonl")) {
    if (s["augmentation"]["augmented"].get<bool>()) continue;
    const CaptureFrame& frame = cap.frames[s["source_frame"].get<size_t>()];
    const PinholeCamera& K = cap.camera(frame.camera).intrinsics;
    const CropSource source =
        ReadCropSource(cap.path_of(frame.rgb), cap.path_of(frame.depth), cap.path_of(frame.mask), K);
    const TrainingCrop crop = MakeTrainingCrop(source, K, cap.depth_scale, CropOptionsOf(o), cap.path_of(frame.rgb));
    EXPECT_TRUE(crop.view.R_sample_source.isIdentity(0));
    EXPECT_EQ(CameraToJson(crop.view.camera), s["intrinsics"]);
    const std::pair<const cv::Mat*, const char*> images[] = {{&crop.gray, "gray"}, {&crop.depth, "depth"}, {&crop.mask, "mask"}};
    for (const auto& [image, key] : images) {
      const cv::Mat written = cv::imread((out / s[key].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(written.type(), image->type()) << key;
      ASSERT_EQ(written.size(), image->size()) << key;
      EXPECT_EQ(cv::countNonZero(written != *image), 0) << key << " of " << s["id"];
    }
    ++compared;
  }
  EXPECT_EQ(compared, 36u);
}

TEST(Labels, NoiseFreeAugmentationIsSubMillimetre) {
  const auto& f = F();
  LabelsOptions o = Augmenting(2);
  o.augmentation.depth_noise_m = 0;
  o.depth_scale = 0.0001;
  const fs::path out = Out("noisefree");
  MakeLabels(f.capture, f.exemplar, f.mesh, out, o, 3, 2);
  const LabelsCheck c = CheckLabels(out / "manifest.jsonl", f.mesh, 2, 2);
  // Only the capture's 1 mm depth quantisation is left.
  EXPECT_LE(c.median_surface_error_m, 0.0005);
  EXPECT_LE(c.p95_surface_error_m, 0.002);
}

TEST(Labels, ToolPointLandsOnTheSameImageFeature) {
  // A blob painted at the tool point's source projection must be re-rendered where the label's tool
  // point projects in every augmented view.
  PinholeCamera src;
  src.width = 320, src.height = 240, src.fx = src.fy = 300, src.cx = 159.5, src.cy = 119.5;
  const Eigen::Vector3d p_src(0.02, -0.015, 0.6);
  const Eigen::Vector2d uv = src.Project(p_src);
  cv::Mat gray(src.height, src.width, CV_8U), depth(src.height, src.width, CV_16U, cv::Scalar(600));
  for (int v = 0; v < gray.rows; ++v)
    for (int u = 0; u < gray.cols; ++u)
      gray.at<uint8_t>(v, u) =
          static_cast<uint8_t>(std::lround(250 * std::exp(-((u - uv.x()) * (u - uv.x()) + (v - uv.y()) * (v - uv.y())) / 8.0)));
  // The object: a 60x60 px square around the blob.
  cv::Mat mask = cv::Mat::zeros(src.height, src.width, CV_8U);
  cv::rectangle(mask, cv::Rect(static_cast<int>(uv.x()) - 30, static_cast<int>(uv.y()) - 30, 60, 60), 255, -1);
  std::vector<cv::Point> nz, hull;
  cv::findNonZero(mask, nz);
  cv::convexHull(nz, hull);
  LabelsOptions o = Augmenting(1);
  o.augmentation.gain_min = o.augmentation.gain_max = 1;
  o.augmentation.bias = o.augmentation.gray_noise = 0;
  double worst = 0;
  for (int k = 0; k < 40; ++k) {
    Rng rng(5, {static_cast<uint64_t>(k)});
    internal::SampleDraw d;
    ASSERT_TRUE(internal::DrawSampleView(hull, src, o, k > 0, &rng, &d));
    cv::Mat g, z, m;
    RenderSampleImages(gray, depth, mask, src, 0.001, d.view, 0.001, 0.01, &g, &z, &m);
    double sw = 0, su = 0, sv = 0;
    for (int v = 0; v < g.rows; ++v)
      for (int u = 0; u < g.cols; ++u) {
        const double w = g.at<uint8_t>(v, u) > 20 ? g.at<uint8_t>(v, u) : 0;
        sw += w, su += w * u, sv += w * v;
      }
    ASSERT_GT(sw, 0);
    const Eigen::Vector2d want = d.view.camera.Project(d.view.R_sample_source * p_src);
    worst = std::max(worst, (Eigen::Vector2d(su / sw, sv / sw) - want).norm());
  }
  EXPECT_LE(worst, 1.0);
  std::printf("tool point blob: worst %.3f px\n", worst);
}

TEST(Labels, DeterministicForAnyThreadCount) {
  const auto& f = F();
  MakeLabels(f.capture, f.exemplar, f.mesh, Out("t1"), Augmenting(1), 11, 1);
  MakeLabels(f.capture, f.exemplar, f.mesh, Out("t2"), Augmenting(1), 11, 2);
  MakeLabels(f.capture, f.exemplar, f.mesh, Out("t3"), Augmenting(1), 12, 2);
  auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(read(Out("t1") / "manifest.jsonl"), read(Out("t2") / "manifest.jsonl"));
  EXPECT_NE(read(Out("t1") / "manifest.jsonl"), read(Out("t3") / "manifest.jsonl"));
  const auto s = ReadManifest(Out("t1") / "manifest.jsonl");
  EXPECT_EQ(read(Out("t1") / s[1]["gray"].get<std::string>()), read(Out("t2") / s[1]["gray"].get<std::string>()));
  EXPECT_EQ(read(Out("t1") / s[1]["depth"].get<std::string>()), read(Out("t2") / s[1]["depth"].get<std::string>()));
}

TEST(Labels, SplitsByViewAndHeldOutObjectsAreTest) {
  const auto& f = F();
  LabelsOptions o = Augmenting(1);
  const LabelsResult r = MakeLabels(f.capture, f.exemplar, f.mesh, Out("split"), o, 1, 2);
  EXPECT_EQ(r.val, 2u * 4);  // round(0.1 * 36) views, two samples each
  EXPECT_EQ(r.train, 2u * 32);
  std::map<size_t, std::set<std::string>> per_view;
  for (const auto& s : ReadManifest(Out("split") / "manifest.jsonl"))
    per_view[s["source_frame"].get<size_t>()].insert(s["split"].get<std::string>());
  for (const auto& [v, splits] : per_view) EXPECT_EQ(splits.size(), 1u) << v;
  o.split = LabelSplit::kTest;
  const LabelsResult t = MakeLabels(f.capture, f.exemplar, f.mesh, Out("split_test"), o, 1, 2);
  EXPECT_EQ(t.test, t.samples);
}

TEST(Labels, MergeJoinsObjects) {
  const SyntheticCaptureSpec other = [] {
    auto s = SmallSpec("tall");
    s.size_m = {0.05, 0.09, 0.17};
    s.steps = 4;
    return s;
  }();
  const fs::path dir = TempRoot() / "tall";
  WriteSyntheticCapture(dir / "capture", other);
  WriteExemplarFile(dir / "exemplar.json", BoxExemplar(other));
  LabelsOptions o;
  o.split = LabelSplit::kTest;
  MakeLabels(dir / "capture", dir / "exemplar.json", dir / "capture/truth/mesh.ply", Out("m_tall"), o, 1, 2);
  const auto& f = F();
  MakeLabels(f.capture, f.exemplar, f.mesh, Out("m_box"), LabelsOptions{}, 1, 2);
  const MergeResult m = MergeLabels({Out("m_box"), Out("m_tall")}, Out("merged"));
  EXPECT_EQ(m.objects.size(), 2u);
  EXPECT_EQ(m.samples, 36u + 12u);
  EXPECT_EQ(m.test, 12u);
  const auto samples = ReadManifest(Out("merged") / "manifest.jsonl");
  ASSERT_EQ(samples.size(), 48u);
  for (const auto& s : samples)
    for (const char* key : {"gray", "depth", "mask", "srnet_target", "mesh"})
      EXPECT_TRUE(fs::is_regular_file(Out("merged") / s[key].get<std::string>())) << s[key];
  EXPECT_TRUE(fs::is_regular_file(Out("merged") / "objects/tall/contact_sheet.png"));
  // labels.json's inputs are relative to it, and re-based in the merged copy: both lead to the same files.
  const fs::path summary = Out("m_tall") / "labels.json", copy = Out("merged") / "objects/tall/labels.json";
  const nlohmann::json js = ReadJsonFile(summary), jc = ReadJsonFile(copy);
  EXPECT_EQ(js["capture"], "../../tall/capture");
  for (const char* key : {"capture", "exemplar", "mesh_source"}) {
    EXPECT_FALSE(fs::path(jc[key].get<std::string>()).is_absolute()) << jc[key];
    EXPECT_EQ(ResolveStoredPath(jc[key], copy), ResolveStoredPath(js[key], summary)) << key;
  }
  EXPECT_EQ(ResolveStoredPath(js["capture"], summary), (dir / "capture").lexically_normal());
  const LabelsCheck c = CheckLabels(Out("merged") / "manifest.jsonl", {}, 4, 2);
  EXPECT_LE(c.median_surface_error_m, 0.0015);
  EXPECT_THROW(MergeLabels({Out("m_box"), Out("m_box")}, Out("merged2")), InputError);
  EXPECT_FALSE(fs::exists(Out("merged2")));
}

TEST(Labels, ExemplarOfAnotherObjectIsRejected) {
  const auto& f = F();
  ExemplarFile e = BoxExemplar(f.spec);
  e.object = "cracker";
  WriteExemplarFile(TempRoot() / "wrong_name.json", e);
  try {
    MakeLabels(f.capture, TempRoot() / "wrong_name.json", f.mesh, Out("bad1"), {}, 1, 2);
    FAIL();
  } catch (const InputError& err) {
    EXPECT_EQ(err.exit_code(), 3);
    EXPECT_NE(std::string(err.what()).find("cracker"), std::string::npos);
  }
  // Unnamed but made for a wider box: its pads do not meet this box's faces.
  e.object.clear();
  e.grasp.width_m = 0.09;
  WriteExemplarFile(TempRoot() / "wrong_size.json", e);
  EXPECT_THROW(MakeLabels(f.capture, TempRoot() / "wrong_size.json", f.mesh, Out("bad2"), {}, 1, 2), InputError);
  // A grasp in mid-air.
  e.grasp.width_m = f.spec.size_m.x();
  e.grasp.T_obj_grasp.translation().z() = 0.4;
  WriteExemplarFile(TempRoot() / "wrong_place.json", e);
  EXPECT_THROW(MakeLabels(f.capture, TempRoot() / "wrong_place.json", f.mesh, Out("bad3"), {}, 1, 2), InputError);
  for (const char* d : {"bad1", "bad2", "bad3"}) EXPECT_FALSE(fs::exists(Out(d)));
}

// The exemplar's gripper sizes the fit check and the contact sheet: a gripper file that does not
// load is the user's error, never a reason to draw the default gripper instead.
TEST(Labels, CorruptGripperFileIsAnInputErrorNamingIt) {
  const auto& f = F();
  const fs::path gripper = TempRoot() / "corrupt_gripper.yaml";
  std::ofstream(gripper) << "name: broken\npad_width_m: wide\n";
  ExemplarFile e = BoxExemplar(f.spec);
  e.gripper = gripper.string();
  const fs::path exemplar = TempRoot() / "corrupt_gripper.json";
  WriteExemplarFile(exemplar, e);
  try {
    MakeLabels(f.capture, exemplar, f.mesh, Out("bad_gripper"), {}, 1, 2);
    FAIL() << "labels made with the default gripper in place of " << gripper;
  } catch (const InputError& err) {
    EXPECT_EQ(err.exit_code(), 3);
    EXPECT_EQ(err.file(), gripper) << err.what();
  }
  EXPECT_FALSE(fs::exists(Out("bad_gripper")));
  EXPECT_EQ(testing::RunGraspforge("labels --capture " + f.capture.string() + " --mesh " + f.mesh.string() +
                                   " --exemplar " + exemplar.string() + " --out " + Out("bad_gripper").string() +
                                   " --quiet").code,
            3);
  EXPECT_FALSE(fs::exists(Out("bad_gripper")));
}

TEST(Labels, MissingFramesAreRejected) {
  const auto& f = F();
  const fs::path dir = TempRoot() / "missing";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy(f.capture, dir / "capture", fs::copy_options::recursive);
  Capture c = ReadCapture(dir / "capture");
  const Capture full = c;
  c.frames.erase(c.frames.begin() + 5);
  WriteCapture(c);
  try {
    MakeLabels(dir / "capture", f.exemplar, f.mesh, Out("missing1"), {}, 1, 2);
    FAIL();
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("missing frames"), std::string::npos) << err.what();
  }
  // Listed, but its image is gone.
  WriteCapture(full);
  fs::remove(dir / "capture" / full.frames[7].depth);
  EXPECT_THROW(MakeLabels(dir / "capture", f.exemplar, f.mesh, Out("missing2"), {}, 1, 2), InputError);
  // No masks from segment and not told to use the truth.
  c = full;
  for (auto& fr : c.frames) fr.mask.clear();
  WriteCapture(c);
  fs::copy_file(f.capture / full.frames[7].depth, dir / "capture" / full.frames[7].depth);
  EXPECT_THROW(MakeLabels(dir / "capture", f.exemplar, f.mesh, Out("missing3"), {}, 1, 2), InputError);
  LabelsOptions truth;
  truth.mask = LabelMasks::kTruth;
  EXPECT_NO_THROW(MakeLabels(dir / "capture", f.exemplar, f.mesh, Out("truthmask"), truth, 1, 2));
  for (const char* d : {"missing1", "missing2", "missing3"}) EXPECT_FALSE(fs::exists(Out(d)));
}

TEST(Labels, OutOfViewAugmentationIsRedrawnOrRejected) {
  const auto& f = F();
  LabelsOptions o = Augmenting(2);
  o.augmentation.shift = 0.2;
  const LabelsResult r = MakeLabels(f.capture, f.exemplar, f.mesh, Out("redraw"), o, 1, 2);
  EXPECT_GT(r.redraws, 0u);
  size_t recorded = 0;
  for (const auto& s : ReadManifest(Out("redraw") / "manifest.jsonl"))
    recorded += s["augmentation"]["redraws"].get<size_t>();
  EXPECT_EQ(recorded, r.redraws);
  o.augmentation.shift = 0.5;
  o.augmentation.scale_min = 1.2;
  o.augmentation.scale_max = 1.3;
  try {
    MakeLabels(f.capture, f.exemplar, f.mesh, Out("outofview"), o, 1, 2);
    FAIL();
  } catch (const InputError& err) {
    EXPECT_EQ(err.exit_code(), 3);
    EXPECT_NE(std::string(err.what()).find("out of view"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(Out("outofview")));
}

TEST(Labels, UsersMeshInCentimetresYUp) {
  const auto& f = F();
  TriMesh m = testing::MakeBox(f.spec.size_m);
  // Object frame (z up, metres) -> y-up centimetres: y_file = z, z_file = -y.
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    const Eigen::Vector3d p = m.vertex(i);
    m.V.row(i) << 100 * p.x(), 100 * p.z(), -100 * p.y();
  }
  SaveMesh(TempRoot() / "box_cm_yup.obj", m);
  LabelsOptions o;
  o.mesh.scale = 0.01;
  o.mesh.up = UpAxis::kY;
  MakeLabels(f.capture, f.exemplar, TempRoot() / "box_cm_yup.obj", Out("cm"), o, 1, 2);
  const TriMesh copied = LoadMesh(Out("cm") / "mesh.ply");
  const auto b = copied.Bounds();
  EXPECT_NEAR(b.max().z(), f.spec.size_m.z(), 1e-6);
  EXPECT_NEAR(b.min().y(), -0.5 * f.spec.size_m.y(), 1e-6);
  // The SRNet target: numpy float32 (N, 3) in the object frame.
  std::ifstream in(Out("cm") / "srnet_target.npy", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(1, 5), "NUMPY");
  const size_t header = 10 + (uint8_t(bytes[8]) | (uint8_t(bytes[9]) << 8));
  EXPECT_EQ(header % 64, 0u);
  EXPECT_EQ(bytes.size(), header + 2048u * 12);
  const float* p = reinterpret_cast<const float*>(bytes.data() + header);
  for (int i = 0; i < 2048; ++i) {
    EXPECT_LE(std::abs(p[3 * i]), 0.5 * f.spec.size_m.x() + 1e-6);
    EXPECT_GE(p[3 * i + 2], -1e-6);
  }
}

TEST(LabelsCommand, ExitCodesAndMerge) {
  const auto& f = F();
  const std::string common = " --capture " + f.capture.string() + " --mesh " + f.mesh.string() + " --quiet";
  const fs::path a = Out("cli_a"), b = Out("cli_b");
  EXPECT_EQ(testing::RunGraspforge("labels" + common + " --exemplar " + f.exemplar.string() + " --out " + a.string() +
                       " --augment 1 --seed 3").code, 0);
  EXPECT_TRUE(fs::is_regular_file(a / "labels.options.yaml"));
  // The resolved options read back give the same labels.
  EXPECT_EQ(testing::RunGraspforge("labels" + common + " --exemplar " + f.exemplar.string() + " --out " + b.string() +
                       " --seed 3 --config " + (a / "labels.options.yaml").string()).code, 0);
  EXPECT_EQ(ReadManifest(a / "manifest.jsonl"), ReadManifest(b / "manifest.jsonl"));
  EXPECT_EQ(testing::RunGraspforge("labels check " + a.string() + " --mesh " + f.mesh.string()).code, 0);
  ExemplarFile e = BoxExemplar(f.spec);
  e.object = "sugar";
  WriteExemplarFile(TempRoot() / "cli_sugar.json", e);
  EXPECT_EQ(testing::RunGraspforge("labels" + common + " --exemplar " + (TempRoot() / "cli_sugar.json").string() + " --out " +
                       Out("cli_bad").string()).code, 3);
  EXPECT_EQ(testing::RunGraspforge("labels" + common + " --exemplar " + f.exemplar.string() + " --out " + Out("cli_bad").string() +
                       " --augment 1 --set augmentation.shift=0.5 --set augmentation.scale_min=1.3 "
                       "--set augmentation.scale_max=1.3").code, 3);
  EXPECT_EQ(testing::RunGraspforge("labels" + common + " --exemplar " + f.exemplar.string() + " --out " + Out("cli_bad").string() +
                       " --set augmentation.shift=0.9").code, 2);
  EXPECT_EQ(testing::RunGraspforge("labels --out " + Out("cli_bad").string()).code, 2);
  EXPECT_FALSE(fs::exists(Out("cli_bad")));
  EXPECT_EQ(testing::RunGraspforge("labels merge --out " + Out("cli_merged").string() + " " + a.string()).code, 0);
  EXPECT_EQ(ReadManifest(Out("cli_merged") / "manifest.jsonl").size(), 72u);
  EXPECT_EQ(testing::RunGraspforge("labels merge --out " + Out("cli_merged2").string() + " " + (TempRoot() / "nowhere").string()).code, 3);
}

struct CleanUp : ::testing::Environment {
  void TearDown() override { fs::remove_all(TempRoot()); }
};
const auto* const clean_up = ::testing::AddGlobalTestEnvironment(new CleanUp);

}  // namespace
}  // namespace gf
