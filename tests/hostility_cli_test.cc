// Numeric hostility through the real binary (issue 16; docs/formats.md's error table): NaN and infinity
// in poses, intrinsics, masses, widths, options and network outputs, rotations that are not, flat and
// 1e6-scaled meshes, a one-pixel mask and an all-zero depth image. Each row exits with its code, its
// one-line error names the source, and the command writes nothing; a network's NaN output fails its
// sample in evaluate and the evaluation goes on.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/json_io.h"
#include "io/capture.h"
#include "io/grasp_file.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "testing/meshes.h"
#include "testing/noisy_box_capture.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using testing::CliResult;

const fs::path kFixtures = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime";

// A JSON file with one number replaced by `literal` (1e999: how a writer's infinity reaches JSON).
void WriteJsonWith(const fs::path& file, nlohmann::json j, const nlohmann::json::json_pointer& at,
                   const std::string& literal) {
  j[at] = "@HOSTILE@";
  std::string text = j.dump();
  text.replace(text.find("\"@HOSTILE@\""), 11, literal);
  WriteFileAtomic(file, text);
}

// The inputs of every row, made once: a two-step synthetic capture, a box mesh and its grasps, and
// box_a's labels with paths made absolute.
struct Inputs {
  fs::path dir, capture, mesh, grasps, manifest;
};

const Inputs& Fixture() {
  static const Inputs in = [] {
    Inputs i;
    i.dir = testing::TempDir("hostility");
    i.capture = i.dir / "capture";
    testing::SynthOptions so;
    so.steps = 2;
    testing::WriteSyntheticCapture(i.capture, {{{-0.03, -0.04, 0.0}, {0.03, 0.04, 0.08}}}, so);
    i.mesh = i.dir / "box.ply";
    SaveMesh(i.mesh, testing::MakeBox({0.06, 0.08, 0.1}));
    GraspFile g;
    g.gripper = "robotiq_2f85";
    g.object = "box";
    GraspRecord r;
    r.T_obj_grasp.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;
    r.T_obj_grasp.translation() << 0, 0, 0.05;
    r.width_m = 0.06;
    g.grasps = {r, r};
    i.grasps = i.dir / "grasps.json";
    WriteGraspFile(i.grasps, g);
    const fs::path src = kFixtures / "labels/box_a/labels";
    i.manifest = i.dir / "labels/manifest.jsonl";
    fs::create_directories(i.manifest.parent_path());
    std::ofstream out(i.manifest);
    for (nlohmann::json j : ReadManifest(src / "manifest.jsonl")) {
      for (const char* key : {"gray", "depth", "mask", "srnet_target"})
        if (j.contains(key)) j[key] = (src / j[key].get<std::string>()).string();
      out << j.dump() << "\n";
    }
    return i;
  }();
  return in;
}

// A copy of the capture in `dir`, for a row to damage.
fs::path CaptureCopy(const fs::path& dir) {
  const fs::path c = dir / "capture";
  fs::copy(Fixture().capture, c, fs::copy_options::recursive);
  return c;
}

// Every frame's mask (made from scratch: the synthetic capture is unsegmented) or depth image replaced.
void ReplaceImages(const fs::path& capture, const char* which, const cv::Mat& image) {
  Capture c = ReadCapture(capture);
  for (auto& f : c.frames) {
    if (std::string(which) == "mask") {
      f.mask = "mask/" + fs::path(f.depth).filename().string();
      fs::create_directories(capture / "mask");
    }
    WritePng(capture / (std::string(which) == "mask" ? f.mask : f.depth), image);
  }
  WriteCapture(c);
}

// One sample of box_a as its own manifest, with one of its images replaced.
fs::path OneSample(const fs::path& dir, const char* key, const cv::Mat& image) {
  nlohmann::json j = ReadManifest(Fixture().manifest).front();
  const fs::path png = dir / (std::string(key) + ".png");
  WritePng(png, image);
  j[key] = png.string();
  WriteFileAtomic(dir / "manifest.jsonl", j.dump() + "\n");
  return dir / "manifest.jsonl";
}

struct Row {
  std::string hostile;  ///< the class, as docs/formats.md's table names it
  /// Makes the inputs in `dir` and returns the arguments; nothing named *out* may appear in `dir`.
  std::function<std::string(const fs::path& dir)> args;
  int code;
  std::string message;  ///< a part of the one-line error (the source and the reason)
  std::vector<std::string> absent = {};  ///< in `dir`, besides out*: what must not be written
};

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

const std::string kWeights = (kFixtures / "weights").string();

std::vector<Row> Rows() {
  const auto& in = Fixture();
  const auto sim_with = [&](const fs::path& dir, const nlohmann::json::json_pointer& at, const std::string& literal) {
    WriteJsonWith(dir / "grasps.json", ReadJsonFile(in.grasps), at, literal);
    return "sim --mesh " + Q(in.mesh) + " --grasps " + Q(dir / "grasps.json") + " --out " + Q(dir / "out.json") +
           " --mass 0.3";
  };
  const auto segment_with = [&](const fs::path& dir, const nlohmann::json::json_pointer& at, const std::string& literal) {
    const fs::path c = CaptureCopy(dir);
    WriteJsonWith(c / "capture.json", ReadJsonFile(c / "capture.json"), at, literal);
    return "fuse --capture " + Q(c) + " --out " + Q(dir / "out.ply");
  };
  const auto infer = [&](const fs::path& manifest) {
    return "infer --labels " + Q(manifest) + " --sample box_a/cam0_000 --gpnet " + kWeights + "/gpnet.json --srnet " +
           kWeights + "/srnet.json --out " + Q(manifest.parent_path() / "out.json");
  };
  return {
      {"infinite camera pose", [=](const fs::path& d) { return segment_with(d, "/cameras/1/T_table_cam/0/3"_json_pointer, "1e999"); },
       3, "capture.json: not valid JSON: number overflow"},
      {"NaN grasp pose", [=](const fs::path& d) { return sim_with(d, "/grasps/0/T_obj_grasp/1/3"_json_pointer, "NaN"); },
       3, "grasps.json: not valid JSON"},
      {"infinite grasp pose", [=](const fs::path& d) { return sim_with(d, "/grasps/1/T_obj_grasp/2/3"_json_pointer, "-1e999"); },
       3, "grasps.json: not valid JSON: number overflow"},
      {"non-rigid object pose (shear)", [=](const fs::path& d) { return segment_with(d, "/T_table_obj/0/1"_json_pointer, "0.3"); },
       3, "capture.json: T_table_obj: not a rigid transform"},
      {"non-rigid grasp rotation (scaled)", [=](const fs::path& d) { return sim_with(d, "/grasps/0/T_obj_grasp/0/1"_json_pointer, "2.0"); },
       3, "grasps.json: grasp 0: T_obj_grasp: not a rigid transform"},
      {"infinite intrinsic", [=](const fs::path& d) { return segment_with(d, "/cameras/0/fx"_json_pointer, "1e999"); },
       3, "capture.json: not valid JSON: number overflow"},
      {"absurd intrinsic (cx 1e300)", [=](const fs::path& d) { return segment_with(d, "/cameras/0/cx"_json_pointer, "1e300"); },
       3, "capture.json: camera 'cam0': bad intrinsics: principal point"},
      {"image size beyond int's range (height 7.8e33)", [=](const fs::path& d) { return segment_with(d, "/cameras/0/height"_json_pointer, "7.8e33"); },
       3, "capture.json: camera 'cam0': bad intrinsics: 'height' must be a whole number within +-2^31, not 7.8e+33"},
      {"fractional image size (width 32.5)", [=](const fs::path& d) { return segment_with(d, "/cameras/0/width"_json_pointer, "32.5"); },
       3, "capture.json: camera 'cam0': bad intrinsics: 'width' must be a whole number within +-2^31, not 32.5"},
      {"NaN mass option", [=](const fs::path& d) {
         return "sim --mesh " + Q(in.mesh) + " --grasps " + Q(in.grasps) + " --out " + Q(d / "out.json") + " --mass nan";
       }, 2, "option 'object.mass_kg': not a valid value"},
      {"infinite mass in sim.json", [=](const fs::path& d) {
         nlohmann::json sim = {{"results", {{{"index", 0}, {"success", true}}, {{"index", 1}, {"success", false}}}},
                               {"settings", {{"gripper", "robotiq_2f85"}, {"mass_kg", 0.3}, {"options", {{"object_friction", "0.8"}}}}}};
         WriteJsonWith(d / "sim.json", sim, "/settings/mass_kg"_json_pointer, "1e999");
         return "export acronym --grasps " + Q(in.grasps) + " --sim " + Q(d / "sim.json") + " --mesh " + Q(in.mesh) +
                " --out " + Q(d / "out.h5");
       }, 3, "sim.json: not valid JSON: number overflow"},
      {"infinite width", [=](const fs::path& d) { return sim_with(d, "/grasps/0/width_m"_json_pointer, "1e999"); },
       3, "grasps.json: not valid JSON: number overflow"},
      {"negative width", [=](const fs::path& d) { return sim_with(d, "/grasps/1/width_m"_json_pointer, "-0.01"); },
       3, "grasps.json: grasp 1: width_m must be >= 0"},
      {"NaN option", [=](const fs::path& d) {
         return "sim --mesh " + Q(in.mesh) + " --grasps " + Q(in.grasps) + " --out " + Q(d / "out.json") +
                " --mass 0.3 --set object_friction=nan";
       }, 2, "option 'object_friction': not a valid value"},
      {"NaN option in --config", [=](const fs::path& d) {
         WriteFileAtomic(d / "sim.yaml", "object_friction: .nan\n");
         return "sim --mesh " + Q(in.mesh) + " --grasps " + Q(in.grasps) + " --out " + Q(d / "out.json") +
                " --mass 0.3 --config " + Q(d / "sim.yaml");
       }, 2, "object_friction must be >= 0 (got nan)"},
      {"non-finite network output (infer)", [=](const fs::path& d) {
         fs::copy(kWeights, d / "w", fs::copy_options::recursive);
         WriteJsonWith(d / "w/gpnet.json", ReadJsonFile(d / "w/gpnet.json"), "/inputs/0/divisor"_json_pointer, "1e-300");
         return "infer --labels " + Q(Fixture().manifest) + " --sample box_a/cam0_000 --gpnet " + Q(d / "w/gpnet.json") +
                " --srnet " + kWeights + "/srnet.json --out " + Q(d / "out.json");
       }, 3, "manifest.jsonl:box_a/cam0_000: the gpnet output is not finite"},
      {"flat (zero-volume) mesh", [=](const fs::path& d) {
         WriteFileAtomic(d / "flat.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\n");
         return "grasps --mesh " + Q(d / "flat.obj") + " --out " + Q(d / "out.json");
       }, 3, "flat.obj: mesh is flat (100 x 100 x 0 mm): it encloses no volume"},
      {"1e6-scaled mesh (grasps)", [=](const fs::path& d) {
         return "grasps --mesh " + Q(in.mesh) + " --scale 1e6 --out " + Q(d / "out.json");
       }, 3, "box.ply: mesh is 6e+07 x 8e+07 x 1e+08 mm after scaling, larger than 10 m: wrong units?"},
      {"1e6-scaled mesh (render)", [=](const fs::path& d) {
         return "render --mesh " + Q(in.mesh) + " --scale 1e6 --steps 1 --out " + Q(d / "out");
       }, 3, "box.ply: mesh is 6e+07 x 8e+07 x 1e+08 mm after scaling"},
      {"PLY cut off in its vertex list", [=](const fs::path& d) {
         std::ostringstream ply;
         ply << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
                "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
         for (int i = 0; i < 8; ++i) ply << (i & 4 ? 0.05 : 0.0) << " " << (i & 2 ? 0.05 : 0.0) << " " << (i & 1 ? 0.05 : 0.0) << "\n";
         WriteFileAtomic(d / "cut.ply", ply.str().substr(0, 200));
         return "grasps --mesh " + Q(d / "cut.ply") + " --out " + Q(d / "out.json");
       }, 3, "cut.ply: PLY header declares elements of at least 60 bytes, but 46 bytes follow it (truncated file?)"},
      {"one-pixel mask (fuse)", [=](const fs::path& d) {
         const fs::path c = CaptureCopy(d);
         cv::Mat mask(240, 320, CV_8U, cv::Scalar(0));
         mask.at<uint8_t>(120, 160) = 255;
         ReplaceImages(c, "mask", mask);
         return "fuse --capture " + Q(c) + " --out " + Q(d / "out.ply");
       }, 3, "capture.json: only"},
      {"one-pixel mask (infer)", [=](const fs::path& d) {
         // One pixel of the object's own mask, where the depth image has a reading.
         const nlohmann::json s = ReadManifest(Fixture().manifest).front();
         const cv::Mat object = cv::imread(s.at("mask").get<std::string>(), cv::IMREAD_UNCHANGED);
         const cv::Mat depth = cv::imread(s.at("depth").get<std::string>(), cv::IMREAD_UNCHANGED);
         cv::Mat mask(object.size(), CV_8U, cv::Scalar(0));
         for (int v = 0, done = 0; v < mask.rows && !done; ++v)
           for (int u = 0; u < mask.cols && !done; ++u)
             if (object.at<uint8_t>(v, u) >= 128 && depth.at<uint16_t>(v, u) > 0) mask.at<uint8_t>(v, u) = done = 255;
         return infer(OneSample(d, "mask", mask));
       }, 3, "mask.png: mask too small: 1 object pixels with a depth reading, at least 10 needed"},
      {"all-zero depth (segment)", [=](const fs::path& d) {
         const fs::path c = CaptureCopy(d);
         ReplaceImages(c, "depth", cv::Mat(240, 320, CV_16U, cv::Scalar(0)));
         return "segment --capture " + Q(c);
       }, 3, "capture.json: 6 of 6 frames show no object above the table (empty masks)", {"capture/mask"}},
      {"all-zero depth (infer)", [=](const fs::path& d) {
         return infer(OneSample(d, "depth", cv::Mat(72, 96, CV_16U, cv::Scalar(0))));
       }, 3, "depth.png: no depth reading: none of the mask's"},
  };
}

TEST(HostilityCli, EachClassExitsWithItsCodeNamesItsSourceAndWritesNothing) {
  ASSERT_TRUE(fs::exists(testing::GraspforgeBinary()));
  int i = 0;
  for (const Row& row : Rows()) {
    SCOPED_TRACE(row.hostile);
    const fs::path dir = testing::TempDir("hostility_row_" + std::to_string(i++));
    const std::string args = row.args(dir);
    const CliResult r = testing::RunGraspforge(args + " --quiet");
    EXPECT_EQ(r.code, row.code) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(row.message), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_EQ(e.path().filename().string().find("out"), std::string::npos) << e.path() << " written";
    for (const auto& a : row.absent) EXPECT_FALSE(fs::exists(dir / a)) << a << " written";
  }
}

// A network that outputs NaN on every view (its input normalisation divides by 1e-300) fails each
// sample in evaluate, recorded as "network_output"; the evaluation itself completes.
TEST(HostilityCli, EvaluateRecordsNonFiniteNetworkOutputsAsFailedSamples) {
  const fs::path dir = testing::TempDir("hostility_evaluate");
  fs::copy(kWeights, dir / "w", fs::copy_options::recursive);
  WriteJsonWith(dir / "w/gpnet.json", ReadJsonFile(dir / "w/gpnet.json"), "/inputs/0/divisor"_json_pointer, "1e-300");
  const CliResult r = testing::RunGraspforge(
      "evaluate --labels " + Q(Fixture().manifest) + " --gpnet " + Q(dir / "w/gpnet.json") + " --srnet " + kWeights +
      "/srnet.json --out " + Q(dir / "eval") + " --set physics=false --set 'proposals=[gpnet]' --set 'refines=[none]' --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json report = ReadJsonFile(dir / "eval/report.json");
  ASSERT_FALSE(report.at("results").empty());
  for (const auto& row : report.at("results")) {
    EXPECT_EQ(row.at("success"), false) << row.dump();
    EXPECT_EQ(row.at("failure"), "network_output") << row.dump();
    EXPECT_NE(row.at("error").get<std::string>().find("the gpnet output is not finite"), std::string::npos);
  }
}

}  // namespace
}  // namespace gf
