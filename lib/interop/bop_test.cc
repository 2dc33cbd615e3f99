// BOP import and export on the project's own renders (issue 14's test): render a box on a turntable,
// write it as a BOP scene (the test writes every file itself, as bop_toolkit lays them out: mm,
// row-major cam_K and cam_R_m2c, depth_scale 0.1, a bbox-centred model frame, another object's
// instance before ours, jpg and png colour), import, and compare with the render: poses, depth,
// masks, back-projection onto the true mesh, and the fused cloud. Then labels from posed frames,
// export bop -> import bop, and bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/json_io.h"
#include "core/surface_sampling.h"
#include "core/transform.h"
#include "interop/bop.h"
#include "io/capture.h"
#include "io/cloud_io.h"
#include "io/grasp_file.h"
#include "io/manifest.h"
#include "io/symmetries.h"
#include "render/render.h"
#include "testing/exact_box_capture.h"
#include "testing/meshes.h"
#include "testing/reconstruction_accuracy.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using Shell = gf::testing::CliResult;

Shell Graspforge(const std::string& args) {
  testing::CliResult r = testing::RunGraspforge(args);
  r.out += r.err;
  return r;
}

constexpr int kObject = 5, kScene = 2;
std::string Id6(long n) {
  char b[16];
  std::snprintf(b, sizeof b, "%06ld", n);
  return b;
}
long ImageId(size_t k) { return static_cast<long>(3 * k + 1); }  // sparse ids, as BOP test sets have

Eigen::Isometry3d Translation(const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = t;
  return T;
}

std::vector<double> Flat(const Eigen::MatrixXd& M) {
  std::vector<double> v;
  for (int r = 0; r < M.rows(); ++r)
    for (int c = 0; c < M.cols(); ++c) v.push_back(M(r, c));
  return v;
}

// The render written as BOP scene kScene of split "test": the model frame is the box's bounding-box
// centre (`center_obj`, the render's object frame), in mm.
void WriteBopScene(const Capture& orig, const Eigen::Vector3d& center_obj, const Eigen::Vector3d& size,
                   const fs::path& ds) {
  const fs::path scene = ds / "test" / Id6(kScene);
  for (const char* sub : {"rgb", "depth", "mask_visib"}) fs::create_directories(scene / sub);
  fs::create_directories(ds / "models");
  nlohmann::json cams = nlohmann::json::object(), gts = nlohmann::json::object();
  const auto& truth_masks = orig.extra.at("truth").at("masks");
  for (size_t k = 0; k < orig.frames.size(); ++k) {
    const CaptureFrame& f = orig.frames[k];
    const PinholeCamera& K = orig.camera(f.camera).intrinsics;
    const std::string key = std::to_string(ImageId(k)), im = Id6(ImageId(k));
    cams[key] = {{"cam_K", {K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0}}, {"depth_scale", 0.1}};
    const Eigen::Isometry3d T_cam_model = orig.T_cam_obj(f) * Translation(center_obj);
    const Eigen::Vector3d t_mm = 1000 * T_cam_model.translation();
    // Another object first: ours is gt 1 (mask_visib/<im>_000001.png).
    gts[key] = {{{"obj_id", 2}, {"cam_R_m2c", Flat(Eigen::Matrix3d::Identity())}, {"cam_t_m2c", {0.0, 0.0, 900.0}}},
                {{"obj_id", kObject}, {"cam_R_m2c", Flat(T_cam_model.linear())}, {"cam_t_m2c", {t_mm.x(), t_mm.y(), t_mm.z()}}}};
    const cv::Mat depth = ReadDepthImage(orig.path_of(f.depth), K);  // 1 mm units
    cv::Mat depth_bop;
    depth.convertTo(depth_bop, CV_16U, orig.depth_scale * 1000 / 0.1);
    cv::imwrite((scene / "depth" / (im + ".png")).string(), depth_bop);
    const cv::Mat mask = ReadMaskImage(orig.path_of(truth_masks[k].get<std::string>()), K);
    cv::imwrite((scene / "mask_visib" / (im + "_000001.png")).string(), mask);
    cv::imwrite((scene / "mask_visib" / (im + "_000000.png")).string(), cv::Mat::zeros(mask.size(), CV_8U));
    const cv::Mat rgb = ReadColorImage(orig.path_of(f.rgb), K);
    cv::imwrite((scene / "rgb" / (im + (k % 2 ? ".jpg" : ".png"))).string(), rgb);
  }
  WriteJsonFile(scene / "scene_camera.json", cams);
  WriteJsonFile(scene / "scene_gt.json", gts);
  const Eigen::Vector3d lo = -500 * size, sz = 1000 * size;
  // The box's half turns about its three axes (through the bounding-box centre).
  nlohmann::json sym = nlohmann::json::array();
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)}) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.block<3, 3>(0, 0) = d.asDiagonal();
    sym.push_back(Flat(M));
  }
  WriteJsonFile(ds / "models" / "models_info.json",
                {{std::to_string(kObject),
                  {{"diameter", sz.norm()}, {"min_x", lo.x()}, {"min_y", lo.y()}, {"min_z", lo.z()}, {"size_x", sz.x()},
                   {"size_y", sz.y()}, {"size_z", sz.z()}, {"symmetries_discrete", sym}}},
                 {"2", {{"diameter", 50.0}}}});
}

struct Fixture {
  fs::path dir, render, bop;
  TriMesh mesh, mesh_model;  ///< the true mesh in the render's object frame and in BOP's model frame
  Eigen::Vector3d center;    ///< the model frame's origin in the object frame
  Fixture() {
    dir = testing::TempRoot() / "bop";
    fs::create_directories(dir);
    const Eigen::Vector3d size(0.06, 0.09, 0.14);
    mesh = testing::MakeBox(size, 4);
    center = Eigen::Vector3d(0, 0, size.z() / 2);
    mesh_model = mesh;
    mesh_model.Transform(Translation(-center));
    Rig rig = LoadRig(FindRigFile("turntable_3x_d435"));
    rig.elevations_deg = {25, 55};
    rig.azimuths_deg = {0, 0};
    rig.steps = 12;
    rig.turntable_step_deg = 30;
    RenderOptions ro;
    ro.noise = false;
    ro.object = "box";
    render = dir / "render";
    const RenderResult rr = RenderCapture(mesh, rig, ro, render, 1, 2);
    EXPECT_TRUE(rr.T_table_obj.isApprox(Eigen::Isometry3d::Identity()));  // the box rests centred already
    bop = dir / "bop_ds";
    WriteBopScene(ReadCapture(render), center, size, bop);
  }
};
const Fixture& F() {
  static const Fixture f;
  return f;
}

Shell ImportInto(const fs::path& ds, const fs::path& out, const std::string& more = "") {
  return Graspforge("import bop --quiet --in " + ds.string() + " --split test --scene " + std::to_string(kScene) +
                    " --object " + std::to_string(kObject) + " --out " + out.string() + more);
}

double IoU(const cv::Mat& a, const cv::Mat& b) {
  const int inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni ? double(inter) / uni : 1.0;
}

// The masked depth readings of every frame (every 2nd pixel), back-projected into the object frame by
// the frame's T_cam_obj. `masks`: per frame, the mask file to use.
OrientedCloud BackProject(const Capture& c, const std::vector<fs::path>& masks) {
  std::vector<Eigen::Vector3d> pts;
  for (size_t k = 0; k < c.frames.size(); ++k) {
    const CaptureFrame& f = c.frames[k];
    const PinholeCamera& K = c.camera(f.camera).intrinsics;
    const cv::Mat depth = ReadDepthImage(c.path_of(f.depth), K), mask = ReadMaskImage(masks[k], K);
    const Eigen::Isometry3d T_obj_cam = c.T_cam_obj(f).inverse();
    for (int v = 0; v < depth.rows; v += 2)
      for (int u = 0; u < depth.cols; u += 2)
        if (depth.at<uint16_t>(v, u) && mask.at<uint8_t>(v, u) > 127)
          pts.push_back(T_obj_cam * K.Backproject(u, v, depth.at<uint16_t>(v, u) * c.depth_scale));
  }
  OrientedCloud cloud;
  cloud.points.resize(static_cast<Eigen::Index>(pts.size()), 3);
  cloud.normals = Eigen::MatrixX3d::Zero(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) cloud.points.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
  return cloud;
}

std::vector<fs::path> TruthMasks(const Capture& c) {
  std::vector<fs::path> out;
  for (const auto& m : c.extra.at("truth").at("masks")) out.push_back(c.path_of(m.get<std::string>()));
  return out;
}
std::vector<fs::path> OwnMasks(const Capture& c) {
  std::vector<fs::path> out;
  for (const auto& f : c.frames) out.push_back(c.path_of(f.mask));
  return out;
}

// Poses, depth and masks of the imported capture against the render; the symmetries and the table.
TEST(ImportBop, PosesDepthMasksAndTableMatchTheRender) {
  const Fixture& f = F();
  const fs::path out = f.dir / "imported";
  const Shell r = ImportInto(f.bop, out, " --threads 2");
  ASSERT_EQ(r.code, 0) << r.out;
  std::printf("%s", r.out.c_str());
  const Capture imp = ReadCapture(out), orig = ReadCapture(f.render);
  ASSERT_EQ(imp.frames.size(), orig.frames.size());
  EXPECT_EQ(imp.cameras.size(), 1u);  // both elevations share the intrinsics
  EXPECT_NEAR(imp.depth_scale, 1e-4, 1e-18);
  double worst_t = 0, worst_r = 0, worst_depth = 0, min_iou = 1;
  const std::vector<fs::path> truth = TruthMasks(orig);
  for (size_t k = 0; k < orig.frames.size(); ++k) {
    const CaptureFrame &o = orig.frames[k], &i = imp.frames[k];
    ASSERT_TRUE(i.T_cam_obj.has_value());
    EXPECT_EQ(i.depth, "depth/cam0_" + Id6(ImageId(k)) + ".png");
    const Eigen::Isometry3d T_true = orig.T_cam_obj(o) * Translation(f.center), T_imp = imp.T_cam_obj(i);
    worst_t = std::max(worst_t, (T_true.translation() - T_imp.translation()).norm());
    worst_r = std::max(worst_r, RotationAngle(T_true.linear(), T_imp.linear()) * 180 / M_PI);
    const PinholeCamera& K = orig.camera(o.camera).intrinsics;
    const cv::Mat d_orig = ReadDepthImage(orig.path_of(o.depth), K), d_imp = ReadDepthImage(imp.path_of(i.depth), K);
    for (int v = 0; v < d_orig.rows; ++v)
      for (int u = 0; u < d_orig.cols; ++u)
        worst_depth = std::max(worst_depth, std::abs(d_orig.at<uint16_t>(v, u) * orig.depth_scale -
                                                     d_imp.at<uint16_t>(v, u) * imp.depth_scale));
    min_iou = std::min(min_iou, IoU(ReadMaskImage(truth[k], K) > 127, ReadMaskImage(imp.path_of(i.mask), K) > 127));
  }
  // The support plane: the table (z = 0 of the render) is z = -center in the model frame.
  const Eigen::Isometry3d T_obj_table = imp.T_table_obj.inverse();
  const double tilt_deg = std::acos(std::min(1.0, T_obj_table.linear().col(2).z())) * 180 / M_PI;
  const double height_m = T_obj_table.translation().z() + f.center.z();
  std::printf("bop import vs render (%zu frames): pose %.2e mm / %.2e deg, depth %.2e mm, mask IoU min %.4f, "
              "table tilt %.3f deg height %.3f mm\n",
              orig.frames.size(), 1e3 * worst_t, worst_r, 1e3 * worst_depth, min_iou, tilt_deg, 1e3 * height_m);
  EXPECT_LT(worst_t, 1e-6);
  EXPECT_LT(worst_r, 1e-4);
  EXPECT_LT(worst_depth, 1e-9);
  EXPECT_GE(min_iou, 0.98);
  EXPECT_LT(tilt_deg, 0.5);
  EXPECT_LT(std::abs(height_m), 0.002);
  // The symmetries, in metres about the model frame.
  const ObjectSymmetries sym = SymmetriesFromJson(imp.extra.at("symmetries"));
  ASSERT_EQ(sym.discrete.size(), 3u);
  EXPECT_TRUE(sym.discrete[2].linear().isApprox(RotZ(M_PI).linear(), 1e-12));
  EXPECT_EQ(imp.extra.at("object"), "obj_000005");
}

// Back-projection onto the true mesh, and segment -> fuse, against the render's own capture.
TEST(ImportBop, BackProjectionAndFusedCloudAsGoodAsTheRendersOwn) {
  const Fixture& f = F();
  const fs::path imp_dir = f.dir / "imported_fused", orig_dir = f.dir / "render_copy";
  ASSERT_EQ(ImportInto(f.bop, imp_dir).code, 0);
  fs::remove_all(orig_dir);
  fs::copy(f.render, orig_dir, fs::copy_options::recursive);
  const Capture imp = ReadCapture(imp_dir), orig = ReadCapture(orig_dir);
  const double bp_orig = testing::ScoreCloud(BackProject(orig, TruthMasks(orig)), f.mesh, 2).median_m;
  const double bp_imp = testing::ScoreCloud(BackProject(imp, OwnMasks(imp)), f.mesh_model, 2).median_m;
  for (const fs::path& c : {imp_dir, orig_dir}) {
    const Shell s = Graspforge("segment --quiet --capture " + c.string());
    ASSERT_EQ(s.code, 0) << s.out;
    const Shell u = Graspforge("fuse --quiet --capture " + c.string() + " --out " + (c / "cloud.ply").string());
    ASSERT_EQ(u.code, 0) << u.out;
  }
  // The ICP correction of each camera's turntable calibration has nothing to act on in posed frames.
  const Shell icp = Graspforge("fuse --quiet --refine-poses true --capture " + imp_dir.string() + " --out " +
                               (imp_dir / "icp.ply").string());
  EXPECT_EQ(icp.code, 3) << icp.out;
  EXPECT_NE(icp.out.find("capture.json: refine_poses"), std::string::npos) << icp.out;
  // segment's masks of the imported capture (its table from the fitted plane) against the truth.
  const std::vector<fs::path> truth = TruthMasks(orig);
  auto min_segment_iou = [&](const fs::path& dir) {
    double min_iou = 1;
    const Capture seg = ReadCapture(dir);
    for (size_t k = 0; k < seg.frames.size(); ++k) {
      const PinholeCamera& K = seg.camera(seg.frames[k].camera).intrinsics;
      min_iou = std::min(min_iou, IoU(ReadMaskImage(truth[k], K) > 127, ReadMaskImage(seg.path_of(seg.frames[k].mask), K) > 127));
    }
    return min_iou;
  };
  const double min_iou = min_segment_iou(imp_dir), min_iou_orig = min_segment_iou(orig_dir);
  const OrientedCloud c_orig = ReadCloud(orig_dir / "cloud.ply"), c_imp = ReadCloud(imp_dir / "cloud.ply");
  const testing::CloudScores so = testing::ScoreCloud(c_orig, f.mesh, 2), si = testing::ScoreCloud(c_imp, f.mesh_model, 2);
  // Chamfer: the mean of the cloud's distance to the surface and the surface's (underside left out:
  // no view sees it) to the cloud, by brute force on a few thousand points.
  auto chamfer = [](const OrientedCloud& cloud, const TriMesh& mesh) {
    Eigen::MatrixX3d surf;
    SampleSurface(mesh, 3000, 7, &surf, nullptr);
    const double floor_z = mesh.V.col(2).minCoeff() + 0.002;
    auto mean_nearest = [](const Eigen::MatrixX3d& from, const Eigen::MatrixX3d& to, double skip_below_z) {
      double sum = 0;
      size_t n = 0;
      const Eigen::Index stride = std::max<Eigen::Index>(1, from.rows() / 3000);
      for (Eigen::Index i = 0; i < from.rows(); i += stride) {
        if (from(i, 2) < skip_below_z) continue;
        sum += std::sqrt((to.rowwise() - from.row(i)).rowwise().squaredNorm().minCoeff());
        ++n;
      }
      return n ? sum / double(n) : 0.0;
    };
    return 0.5 * (mean_nearest(cloud.points, surf, -1e9) + mean_nearest(surf, cloud.points, floor_z));
  };
  const double ch_orig = chamfer(c_orig, f.mesh), ch_imp = chamfer(c_imp, f.mesh_model);
  std::printf("back-projection median: render %.4f mm, imported %.4f mm; segment IoU min: render %.4f, imported %.4f; fused cloud: render "
              "median %.3f mm coverage %.3f chamfer %.3f mm, imported median %.3f mm coverage %.3f chamfer %.3f mm\n",
              1e3 * bp_orig, 1e3 * bp_imp, min_iou_orig, min_iou, 1e3 * so.median_m, so.coverage, 1e3 * ch_orig, 1e3 * si.median_m,
              si.coverage, 1e3 * ch_imp);
  EXPECT_LE(std::abs(bp_imp - bp_orig), 0.0002);
  EXPECT_GE(min_iou, 0.98);
  EXPECT_LE(si.median_m, so.median_m + 0.0002);
  EXPECT_LE(ch_imp, 1.1 * ch_orig);
}

// Labels from a capture whose frames carry T_cam_obj, with turntable_deg deliberately wrong: the same
// labels as from the turntable capture, which `labels check` confirms; without the poses, the wrong
// angles give labels that check refuses (the test can fail). The posed capture's T_table_obj absorbs
// the wrong angle, so its table is the true one: the manifest carries that table for the runtime's
// table prior (the turntable formula would turn it by 17 degrees), and no table where the formula holds.
TEST(ImportBop, LabelsFromFramePosesAreExactWhateverTheTurntableSays) {
  const fs::path dir = testing::TempRoot() / "bop_labels";
  testing::SyntheticCaptureSpec spec;
  spec.steps = 8;
  const fs::path turntable = dir / "turntable", posed = dir / "posed", wrong = dir / "wrong";
  testing::WriteSyntheticCapture(turntable, spec);
  const fs::path exemplar = dir / "exemplar.json", mesh = turntable / "truth/mesh.ply";
  WriteExemplarFile(exemplar, testing::SyntheticBoxExemplar(spec, Eigen::Vector2d(0.003, -0.01)));
  for (const fs::path& d : {posed, wrong}) {
    fs::remove_all(d);
    fs::copy(turntable, d, fs::copy_options::recursive);
    Capture c = ReadCapture(d);
    for (auto& fr : c.frames) {
      if (d == posed) fr.T_cam_obj = c.T_cam_obj(fr);
      fr.turntable_deg += 17;
    }
    if (d == posed) c.T_table_obj = RotZ(-17 * M_PI / 180) * c.T_table_obj;
    WriteCapture(c);
  }
  auto labels = [&](const fs::path& capture) {
    const fs::path out = capture.string() + "_labels";
    const Shell r = Graspforge("labels --quiet --capture " + capture.string() + " --exemplar " + exemplar.string() +
                               " --mesh " + mesh.string() + " --out " + out.string());
    EXPECT_EQ(r.code, 0) << r.out;
    return out;
  };
  const fs::path a = labels(turntable), b = labels(posed), c = labels(wrong);
  const auto la = ReadLabelManifest(a / "manifest.jsonl"), lb = ReadLabelManifest(b / "manifest.jsonl");
  ASSERT_EQ(la.size(), lb.size());
  double worst = 0;
  for (size_t i = 0; i < la.size(); ++i) {
    worst = std::max(worst, (la[i].T_cam_obj.matrix() - lb[i].T_cam_obj.matrix()).cwiseAbs().maxCoeff());
    worst = std::max(worst, (la[i].T_cam_grasp.matrix() - lb[i].T_cam_grasp.matrix()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12);
  double worst_table = 0;
  for (size_t i = 0; i < la.size(); ++i) {
    EXPECT_FALSE(la[i].T_cam_table.has_value()) << la[i].id;
    ASSERT_TRUE(lb[i].T_cam_table.has_value()) << lb[i].id;
    const Eigen::Matrix4d d = la[i].T_cam_table_or_formula().matrix() - lb[i].T_cam_table_or_formula().matrix();
    worst_table = std::max(worst_table, d.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_table, 1e-12);
  EXPECT_EQ(Graspforge("labels check " + b.string() + " --mesh " + mesh.string()).code, 0);
  EXPECT_NE(Graspforge("labels check " + c.string() + " --mesh " + mesh.string()).code, 0);
}

// export bop of a labels folder, read back by import bop: the poses within 1e-9, depth and masks as
// written, the symmetries carried through labels -> models_info.json -> capture.json.
TEST(ExportBop, RoundTripThroughImport) {
  const fs::path dir = testing::TempRoot() / "bop_export";
  testing::SyntheticCaptureSpec spec;
  spec.steps = 6;
  const fs::path capture = dir / "capture", exemplar = dir / "exemplar.json";
  testing::WriteSyntheticCapture(capture, spec);
  WriteExemplarFile(exemplar, testing::SyntheticBoxExemplar(spec, Eigen::Vector2d(0.003, -0.01)));
  ObjectSymmetries sym;
  sym.discrete.push_back(RotZ(M_PI));
  sym.continuous.push_back({Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, 0.1)});
  {
    Capture c = ReadCapture(capture);
    c.extra["symmetries"] = SymmetriesToJson(sym);
    WriteCapture(c);
  }
  const fs::path labels = dir / "labels", bop = dir / "bop", back = dir / "back";
  ASSERT_EQ(Graspforge("labels --quiet --capture " + capture.string() + " --exemplar " + exemplar.string() + " --mesh " +
                       (capture / "truth/mesh.ply").string() + " --out " + labels.string() + " --augment 1")
                .code,
            0);
  const Shell e = Graspforge("export bop --labels " + labels.string() + " --out " + bop.string() + " --scene 3 --object 7");
  ASSERT_EQ(e.code, 0) << e.out;
  std::printf("%s", e.out.c_str());
  EXPECT_TRUE(fs::is_regular_file(bop / "test/000003/scene_gt.json"));
  EXPECT_TRUE(fs::is_regular_file(bop / "models/obj_000007.ply"));
  const Shell i = Graspforge("import bop --quiet --no-table --in " + bop.string() + " --split test --scene 3 --object 7 --out " +
                             back.string());
  ASSERT_EQ(i.code, 0) << i.out;
  const auto samples = ReadLabelManifest(labels / "manifest.jsonl");
  const Capture c = ReadCapture(back);
  ASSERT_EQ(c.frames.size(), samples.size());
  double worst_pose = 0;
  size_t depth_diff = 0, mask_diff = 0;
  for (size_t k = 0; k < samples.size(); ++k) {
    const LabelSample& s = samples[k];
    worst_pose = std::max(worst_pose, (c.T_cam_obj(c.frames[k]).matrix() - s.T_cam_obj.matrix()).cwiseAbs().maxCoeff());
    const PinholeCamera& K = c.camera(c.frames[k].camera).intrinsics;
    EXPECT_EQ(K.fx, s.intrinsics->fx);
    EXPECT_EQ(K.cx, s.intrinsics->cx);
    const cv::Mat z0 = ReadDepthImage(s.path_of(s.depth), *s.intrinsics), z1 = ReadDepthImage(c.path_of(c.frames[k].depth), K);
    depth_diff += cv::countNonZero(z0 != z1);
    mask_diff += cv::countNonZero((ReadMaskImage(s.path_of(s.mask), K) > 127) != ReadMaskImage(c.path_of(c.frames[k].mask), K));
  }
  std::printf("export bop -> import bop: %zu samples, pose %.2e, depth pixels differing %zu, mask pixels %zu\n",
              samples.size(), worst_pose, depth_diff, mask_diff);
  EXPECT_LT(worst_pose, 1e-9);
  EXPECT_NEAR(c.depth_scale, *samples[0].depth_scale, 1e-15);
  EXPECT_EQ(depth_diff, 0u);
  EXPECT_EQ(mask_diff, 0u);
  const ObjectSymmetries got = SymmetriesFromJson(c.extra.at("symmetries"));
  ASSERT_EQ(got.discrete.size(), 1u);
  ASSERT_EQ(got.continuous.size(), 1u);
  EXPECT_TRUE(got.discrete[0].isApprox(sym.discrete[0], 1e-12));
  EXPECT_TRUE(got.continuous[0].offset_m.isApprox(sym.continuous[0].offset_m, 1e-12));
  EXPECT_TRUE(samples[0].extra.contains("symmetries"));
}

TEST(ImportBop, BadInputExitsThreeNamingFileAndKeyAndWritesNothing) {
  const Fixture& f = F();
  const std::string im = Id6(ImageId(4)), key = std::to_string(ImageId(4));
  auto broken = [&](const std::string& name) {
    const fs::path d = f.dir / ("bad_" + name);
    fs::remove_all(d);
    fs::copy(f.bop, d, fs::copy_options::recursive);
    return d;
  };
  auto edit_json = [](const fs::path& file, const std::function<void(nlohmann::json*)>& fn) {
    nlohmann::json j = ReadJsonFile(file);
    fn(&j);
    std::ofstream(file) << j.dump();
  };
  const std::string scene = "test/" + Id6(kScene) + "/";
  struct Case {
    fs::path in;
    std::string named, key;
  };
  std::vector<Case> cases;
  {
    const fs::path d = broken("missing_depth");
    fs::remove(d / scene / "depth" / (im + ".png"));
    cases.push_back({d, "depth/" + im + ".png", "no such file"});
  }
  {
    const fs::path d = broken("missing_key");
    edit_json(d / scene / "scene_camera.json", [&](nlohmann::json* j) { (*j)[key].erase("cam_K"); });
    cases.push_back({d, "scene_camera.json", "missing key 'cam_K'"});
  }
  {
    const fs::path d = broken("wrong_type");
    edit_json(d / scene / "scene_camera.json", [&](nlohmann::json* j) { (*j)[key]["depth_scale"] = "0.1"; });
    cases.push_back({d, "scene_camera.json", "'depth_scale' must be a positive number"});
  }
  {
    const fs::path d = broken("wrong_shape");
    edit_json(d / scene / "scene_gt.json", [&](nlohmann::json* j) { (*j)[key][1]["cam_t_m2c"] = {1.0, 2.0}; });
    cases.push_back({d, "scene_gt.json", "'cam_t_m2c' is not a list of 3 numbers"});
  }
  {
    // Python's json.dump writes NaN as a bare NaN: not JSON, but named by its key.
    const fs::path d = broken("nan");
    const fs::path file = d / scene / "scene_gt.json";
    edit_json(file, [&](nlohmann::json* j) { (*j)[key][1]["cam_t_m2c"][2] = 123456.5; });
    std::string text = ReadJsonFile(file).dump();
    text.replace(text.find("123456.5"), 8, "NaN");
    std::ofstream(file) << text;
    cases.push_back({d, "scene_gt.json", "image " + key + "[1]: 'cam_t_m2c' entry 2 is NaN, not a finite number"});
  }
  {
    const fs::path d = broken("infinity");
    const fs::path file = d / scene / "scene_camera.json";
    std::string text = ReadJsonFile(file).dump();
    const std::string from = "\"depth_scale\":";
    const size_t at = text.find(from) + from.size();
    text.replace(at, text.find_first_of(",}", at) - at, "-Infinity");
    std::ofstream(file) << text;
    cases.push_back({d, "scene_camera.json", ": 'depth_scale' must be a positive number"});
  }
  {
    const fs::path d = broken("nonrigid");
    edit_json(d / scene / "scene_gt.json", [&](nlohmann::json* j) {
      (*j)[key][1]["cam_R_m2c"][0] = (*j)[key][1]["cam_R_m2c"][0].get<double>() * 1.1;
    });
    cases.push_back({d, "scene_gt.json", "image " + key + "[1]: 'cam_R_m2c' is not a rotation"});
  }
  {
    const fs::path d = broken("mask_size");
    cv::imwrite((d / scene / "mask_visib" / (im + "_000001.png")).string(), cv::Mat(100, 120, CV_8U, cv::Scalar(255)));
    cases.push_back({d, im + "_000001.png", "mask image is 120x100 but its depth image is 640x480"});
  }
  {
    const fs::path d = broken("no_model");
    edit_json(d / "models/models_info.json", [&](nlohmann::json* j) { j->erase(std::to_string(kObject)); });
    cases.push_back({d, "models_info.json", "missing key '5'"});
  }
  {
    const fs::path d = broken("bad_symmetry");
    edit_json(d / "models/models_info.json",
              [&](nlohmann::json* j) { (*j)[std::to_string(kObject)]["symmetries_discrete"][0][1] = 0.5; });
    cases.push_back({d, "models_info.json", "'symmetries_discrete'[0] is not a rotation"});
  }
  for (const auto& c : cases) {
    const fs::path out = c.in.string() + "_out";
    const Shell r = ImportInto(c.in, out);
    testing::ExpectBadInputRefused(r, c.named, c.key, out);
  }
}

}  // namespace
}  // namespace gf
