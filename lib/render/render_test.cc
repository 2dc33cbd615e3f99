#include "render/render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/mesh_io.h"
#include "objects/objects.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using testing::TempDir;

// Captures are tens of MB: remove them when the test binary ends.
struct CleanUp : ::testing::Environment {
  void TearDown() override { fs::remove_all(testing::TempRoot()); }
};
const auto* const kCleanUp = ::testing::AddGlobalTestEnvironment(new CleanUp);

// Ray parameter of the first hit of o + t d with an axis-aligned box (slab method); inf if none.
double RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::AlignedBox3d& box) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / d[a];
    double ta = (box.min()[a] - o[a]) * inv, tb = (box.max()[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

// Distance to the surface of a box of half extents h, rounded by r, centred at c.
double RoundedBoxDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& c, const Eigen::Vector3d& h, double r) {
  const Eigen::Vector3d q = (p - c).cwiseAbs() - (h.array() - r).matrix();
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - r;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(Render, DefaultsAndDefaultRigFileAgree) {
  EXPECT_EQ(DefaultRig().Check(), "");
  EXPECT_EQ(RenderOptions{}.Check(), "");
  const Rig from_file = LoadRig(FindRigFile("turntable_3x_d435"));
  EXPECT_EQ(OptionsToYaml(from_file), OptionsToYaml(DefaultRig()));
  EXPECT_EQ(from_file.Cameras().size() * from_file.steps, 216u);
  // Cameras 0.5 m from the look-at point, looking at it.
  for (const auto& cam : from_file.Cameras()) {
    const Eigen::Vector3d target(0, 0, from_file.target_z_m);
    EXPECT_NEAR((cam.T_table_cam.translation() - target).norm(), 0.5, 1e-9);
    const Eigen::Vector3d p_cam = cam.T_table_cam.inverse() * target;
    EXPECT_NEAR(p_cam.x(), 0, 1e-9);
    EXPECT_NEAR(p_cam.y(), 0, 1e-9);
  }
}

TEST(Render, RigFileIsStrict) {
  const fs::path dir = TempDir("rig");
  std::ofstream(dir / "bad.yaml") << "name: x\nwidht: 640\n";
  try {
    LoadRig(dir / "bad.yaml");
    FAIL() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("widht"), std::string::npos) << e.what();
    EXPECT_EQ(e.exit_code(), 3);
  }
  std::ofstream(dir / "bad2.yaml") << "elevations_deg: [10, 20]\n";
  EXPECT_THROW(LoadRig(dir / "bad2.yaml"), InputError);  // azimuths do not match
  EXPECT_THROW(LoadRig(dir / "missing.yaml"), InputError);
}

// Checks every pixel of a frame against the analytic depth of a box on the table plane.
void ExpectAnalyticBoxDepth(const Renderer& r, const FrameImages& img, int camera, double deg,
                            const Eigen::AlignedBox3d& box_obj, const Eigen::Isometry3d& T_table_obj,
                            size_t* object_pixels, double* max_err_true, double* max_err_png) {
  const auto& cam = r.cameras()[camera];
  const Eigen::Isometry3d T_obj_cam = r.T_cam_obj(camera, deg).inverse();
  const Eigen::Isometry3d T_table_cam = RotZ(deg * M_PI / 180) * T_table_obj * T_obj_cam;
  for (int v = 0; v < cam.intrinsics.height; ++v) {
    for (int u = 0; u < cam.intrinsics.width; ++u) {
      const Eigen::Vector3d d_cam((u - cam.intrinsics.cx) / cam.intrinsics.fx,
                                  (v - cam.intrinsics.cy) / cam.intrinsics.fy, 1.0);
      const double t_box = RayBox(T_obj_cam.translation(), T_obj_cam.linear() * d_cam, box_obj);
      const Eigen::Vector3d d_table = T_table_cam.linear() * d_cam;
      const double t_plane = d_table.z() < 0 ? -T_table_cam.translation().z() / d_table.z()
                                              : std::numeric_limits<double>::infinity();
      const double t = std::min(t_box, t_plane);
      const bool on_box = t_box <= t_plane;
      const double z_true = img.depth_true.at<float>(v, u);
      // Pixels whose ray passes within 0.2 mm of a box edge may go either way; skip them.
      const double t_grown = RayBox(T_obj_cam.translation(), T_obj_cam.linear() * d_cam,
                                    Eigen::AlignedBox3d(box_obj.min().array() - 2e-4, box_obj.max().array() + 2e-4));
      const double t_shrunk = RayBox(T_obj_cam.translation(), T_obj_cam.linear() * d_cam,
                                     Eigen::AlignedBox3d(box_obj.min().array() + 2e-4, box_obj.max().array() - 2e-4));
      if (std::isfinite(t_grown) != std::isfinite(t_shrunk)) continue;
      if (!std::isfinite(t)) {
        EXPECT_EQ(z_true, 0.0f);
        continue;
      }
      if (on_box) {
        ++*object_pixels;
        EXPECT_EQ(img.mask_true.at<uint8_t>(v, u), 255) << u << "," << v;
      } else {
        EXPECT_EQ(img.mask_true.at<uint8_t>(v, u), 0) << u << "," << v;
      }
      *max_err_true = std::max(*max_err_true, std::abs(z_true - t));
      const uint16_t d = img.depth.at<uint16_t>(v, u);
      if (d) *max_err_png = std::max(*max_err_png, std::abs(d * 0.001 - t));
    }
  }
}

TEST(Render, NoiselessDepthOfABoxMatchesTheAnalyticDistance) {
  const Eigen::Vector3d size(0.08, 0.12, 0.16);
  const TriMesh box = MakeRoundedBox(size, 0.0, 0.02);
  const Eigen::AlignedBox3d box_obj(Eigen::Vector3d(-0.04, -0.06, 0), Eigen::Vector3d(0.04, 0.06, 0.16));
  RenderOptions opts;
  opts.noise = false;
  const Renderer r(box, DefaultRig(), opts);
  size_t object_pixels = 0;
  double max_err_true = 0, max_err_png = 0;
  for (int camera = 0; camera < 3; ++camera) {
    for (double deg : {0.0, 35.0}) {
      const FrameImages img = r.RenderFrame(camera, deg, 1, 0);
      ExpectAnalyticBoxDepth(r, img, camera, deg, box_obj, Eigen::Isometry3d::Identity(), &object_pixels,
                             &max_err_true, &max_err_png);
    }
  }
  std::printf("noiseless box: %zu object pixels, max |error| exact %.2e mm, PNG %.3f mm\n", object_pixels,
              max_err_true * 1e3, max_err_png * 1e3);
  EXPECT_GT(object_pixels, 6 * 5000u);
  EXPECT_LT(max_err_true, 1e-5);            // float ray casting
  EXPECT_LE(max_err_png, 0.0005 + 1e-5);    // 1 mm quantisation
}

TEST(Render, NoiseOnTheTablePlaneMatchesTheD435Model) {
  const TriMesh box = MakeYcbBox("gelatin");
  const Rig rig = DefaultRig();
  const Renderer r(box, rig, RenderOptions{});
  // Residuals binned by true depth; the model is RMS(z) = z^2 s / (f B).
  struct Bin {
    double sum2 = 0, z = 0;
    size_t n = 0;
  };
  std::map<int, Bin> bins;  // 5 cm bins
  for (int camera = 0; camera < 3; ++camera) {
    for (int step = 0; step < 3; ++step) {
      const FrameImages img = r.RenderFrame(camera, step * 5.0, 7, step);
      for (int v = 0; v < img.depth.rows; ++v) {
        for (int u = 0; u < img.depth.cols; ++u) {
          const uint16_t d = img.depth.at<uint16_t>(v, u);
          if (!d || img.mask_true.at<uint8_t>(v, u)) continue;
          const double z = img.depth_true.at<float>(v, u);
          auto& b = bins[static_cast<int>(z / 0.05)];
          const double e = d * rig.depth_unit_m - z;
          b.sum2 += e * e;
          b.z += z;
          ++b.n;
        }
      }
    }
  }
  int checked = 0;
  for (const auto& [key, b] : bins) {
    if (b.n < 20000) continue;
    const double z = b.z / b.n, rms = std::sqrt(b.sum2 / b.n);
    const double model = z * z * rig.subpixel / (rig.fx * rig.baseline_m);
    // Rounding to 1 mm adds its own variance (unit^2 / 12), which dominates below ~0.35 m.
    const double quantised = std::sqrt(model * model + rig.depth_unit_m * rig.depth_unit_m / 12);
    std::printf("table at %.3f m: residual RMS %.3f mm, D435 model %.3f mm (ratio %.3f; with 1 mm rounding %.3f mm, "
                "ratio %.3f; %zu px)\n",
                z, rms * 1e3, model * 1e3, rms / model, quantised * 1e3, rms / quantised, b.n);
    // Measured rms / quantised: 0.997 .. 1.005 over the 16 bins (seeded, so reproducible); the RMS of a
    // bin of >= 20000 px has a relative standard error of ~1/sqrt(2n) = 0.5%: allowed 2% (4 sigma).
    EXPECT_NEAR(rms / quantised, 1.0, 0.02) << "at " << z << " m";
    if (z > 0.45) {
      // Without the rounding term: measured 1.001 .. 1.046 beyond 0.45 m (the largest at 0.48 m, where
      // rounding still adds 4.6%): allowed 6%.
      EXPECT_NEAR(rms / model, 1.0, 0.06) << "at " << z << " m";
      ++checked;
    }
  }
  EXPECT_GE(checked, 3);
}

TEST(Render, AllFramesBackProjectOntoTheTrueSurface) {
  const std::string name = "cracker";
  const TriMesh mesh = MakeYcbBox(name);
  const fs::path out = TempDir("surface") / "capture";
  const RenderResult result = RenderCapture(mesh, DefaultRig(), RenderOptions{}, out, 3, 0);
  ASSERT_EQ(result.frames, 216u);
  const Capture capture = ReadCapture(out);
  ASSERT_EQ(capture.frames.size(), 216u);
  ASSERT_TRUE(fs::is_regular_file(out / "truth" / "mesh.ply"));
  const auto& masks = capture.extra.at("truth").at("masks");
  const Eigen::Vector3d h = 0.5 * YcbBoxSize(name);
  const Eigen::Vector3d c(0, 0, h.z());
  std::vector<double> dist_obj, dist_table;
  size_t frames_with_object = 0;
  for (size_t i = 0; i < capture.frames.size(); ++i) {
    const auto& f = capture.frames[i];
    const auto& cam = capture.camera(f.camera);
    const cv::Mat depth = ReadDepthImage(capture.path_of(f.depth), cam.intrinsics);
    const cv::Mat mask = ReadMaskImage(capture.path_of(masks[i].get<std::string>()), cam.intrinsics);
    ASSERT_TRUE(fs::is_regular_file(capture.path_of(f.rgb)));
    const Eigen::Isometry3d T_obj_cam = capture.T_cam_obj(f).inverse();
    size_t n = 0;
    for (int v = 0; v < depth.rows; v += 2) {
      for (int u = 0; u < depth.cols; u += 2) {
        const uint16_t d = depth.at<uint16_t>(v, u);
        if (!d) continue;
        const Eigen::Vector3d p_obj = T_obj_cam * cam.intrinsics.Backproject(u, v, d * capture.depth_scale);
        if (mask.at<uint8_t>(v, u)) {
          dist_obj.push_back(std::abs(RoundedBoxDistance(p_obj, c, h, 0.003)));
          ++n;
        } else if ((v * depth.cols + u) % 16 == 0) {
          dist_table.push_back(std::abs(p_obj.z()));
        }
      }
    }
    frames_with_object += n > 500;
  }
  const double median_obj = Median(dist_obj), median_table = Median(dist_table);
  std::printf("216 frames: %zu object points, median distance to the true surface %.3f mm; table %.3f mm; "
              "%.1f%% pixels with depth, %.2f s\n",
              dist_obj.size(), median_obj * 1e3, median_table * 1e3, 100 * result.valid_depth_fraction,
              result.seconds);
  EXPECT_EQ(frames_with_object, 216u);
  EXPECT_LE(median_obj, 0.001);
  EXPECT_LE(median_table, 0.001);
}

TEST(Render, MeshesOffTheTableArePlacedAndTheMoveIsRecorded) {
  // A box floating 5 cm up and 20 cm off the axis: rendered resting on the turntable, with
  // T_table_obj recording the move, so back-projected depth lands on the mesh in its own frame.
  TriMesh mesh = MakeYcbBox("gelatin");
  Eigen::Isometry3d T_file_obj = Eigen::Isometry3d::Identity();
  T_file_obj.translation() = Eigen::Vector3d(0.2, -0.1, 0.05);
  mesh.Transform(T_file_obj);
  RenderOptions opts;
  opts.steps = 3;
  const fs::path out = TempDir("placed") / "capture";
  const RenderResult result = RenderCapture(mesh, DefaultRig(), opts, out, 1, 0);
  EXPECT_TRUE(result.T_table_obj.translation().isApprox(-T_file_obj.translation(), 1e-9));
  const Capture capture = ReadCapture(out);
  EXPECT_TRUE(capture.T_table_obj.isApprox(result.T_table_obj, 1e-12));
  const auto& masks = capture.extra.at("truth").at("masks");
  const Eigen::Vector3d h = 0.5 * YcbBoxSize("gelatin");
  const Eigen::Vector3d c = T_file_obj * Eigen::Vector3d(0, 0, h.z());
  std::vector<double> dist;
  for (size_t i = 0; i < capture.frames.size(); ++i) {
    const auto& f = capture.frames[i];
    const auto& cam = capture.camera(f.camera);
    const cv::Mat depth = ReadDepthImage(capture.path_of(f.depth), cam.intrinsics);
    const cv::Mat mask = ReadMaskImage(capture.path_of(masks[i].get<std::string>()), cam.intrinsics);
    const Eigen::Isometry3d T_obj_cam = capture.T_cam_obj(f).inverse();
    for (int v = 0; v < depth.rows; ++v)
      for (int u = 0; u < depth.cols; ++u)
        if (mask.at<uint8_t>(v, u) && depth.at<uint16_t>(v, u))
          dist.push_back(std::abs(RoundedBoxDistance(
              T_obj_cam * cam.intrinsics.Backproject(u, v, depth.at<uint16_t>(v, u) * 0.001), c, h, 0.003)));
  }
  ASSERT_GT(dist.size(), 9 * 1000u);
  EXPECT_LE(Median(dist), 0.001);
  // Already on the table: left where it is.
  EXPECT_TRUE(PlaceOnTable(MakeMug(), MeshPlacement::kAuto).isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(PlaceOnTable(mesh, MeshPlacement::kNever).translation().any());
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Render, SameSeedGivesIdenticalPngsAtAnyThreadCount) {
  const TriMesh mug = MakeMug();
  RenderOptions opts;
  opts.steps = 4;
  const fs::path dir = TempDir("determinism");
  RenderCapture(mug, DefaultRig(), opts, dir / "t1", 5, 1);
  RenderCapture(mug, DefaultRig(), opts, dir / "t2", 5, 2);
  RenderCapture(mug, DefaultRig(), opts, dir / "seed6", 6, 2);
  size_t files = 0, differing_seed = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "t1")) {
    if (e.path().extension() != ".png") continue;
    const fs::path rel = fs::relative(e.path(), dir / "t1");
    EXPECT_EQ(ReadBytes(e.path()), ReadBytes(dir / "t2" / rel)) << rel;
    differing_seed += ReadBytes(e.path()) != ReadBytes(dir / "seed6" / rel);
    ++files;
  }
  EXPECT_EQ(files, 12u * 3);
  EXPECT_EQ(differing_seed, 12u) << "only the depth images depend on the seed";
}

TEST(Render, BadMeshesExit3WithTheFileAndTheReason) {
  ASSERT_TRUE(fs::is_regular_file(testing::GraspforgeBinary())) << "build the graspforge binary";
  const fs::path dir = TempDir("bad");
  std::ofstream(dir / "empty.obj");
  std::ofstream(dir / "nan.obj") << "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(dir / "inf.obj") << "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(dir / "degenerate.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n";
  std::ofstream(dir / "text.stl") << "this is not a mesh at all\n";
  {
    std::ofstream ply(dir / "truncated.ply", std::ios::binary);
    ply << "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\n"
           "property float z\nelement face 50\nproperty list uchar int vertex_indices\nend_header\n";
    const float xyz[6] = {0, 0, 0, 1, 0, 0};
    ply.write(reinterpret_cast<const char*>(xyz), sizeof xyz);
  }
  for (const char* name : {"empty.obj", "nan.obj", "inf.obj", "degenerate.obj", "text.stl", "truncated.ply",
                           "missing.obj"}) {
    const fs::path out = dir / (std::string(name) + ".capture");
    const testing::CliResult r =
        testing::RunGraspforge("render --quiet --steps 1 --mesh " + (dir / name).string() + " --out " + out.string());
    const int rc = r.code;
    const std::string output = r.out + r.err;
    EXPECT_EQ(rc, 3) << name << ": " << output;
    EXPECT_NE(output.find(name), std::string::npos) << "message names the file: " << output;
    EXPECT_FALSE(fs::exists(out)) << name << ": no output on failure";
    std::printf("%-15s exit %d: %s", name, rc, output.c_str());
  }
}

TEST(Render, CentimetreYUpTriangleSoupRendersLikeTheBox) {
  // A 6 x 8 x 12 cm box (12 cm tall along the file's +y), one separate triangle per face corner
  // (no shared vertices), one face missing: not watertight. On disk in centimetres.
  const Eigen::Vector3d lo(-3, 0, -4), hi(3, 12, 4);
  std::vector<Eigen::Vector3d> corners;
  for (int i = 0; i < 8; ++i) corners.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  const fs::path dir = TempDir("soup");
  {
    std::ofstream obj(dir / "soup.obj");
    int n = 0;
    for (int q = 0; q < 6; ++q) {
      for (int tri = 0; tri < 2; ++tri) {
        if (q == 0 && tri == 1) continue;  // a hole in the bottom (y = 0) face, seen by nobody
        const int idx[3] = {quads[q][0], quads[q][1 + tri], quads[q][2 + tri]};
        for (int k : idx) obj << "v " << corners[k].x() << " " << corners[k].y() << " " << corners[k].z() << "\n";
        // Alternate winding: a soup with inconsistent orientation.
        if (tri == 0) obj << "f " << n + 1 << " " << n + 2 << " " << n + 3 << "\n";
        else obj << "f " << n + 1 << " " << n + 3 << " " << n + 2 << "\n";
        n += 3;
      }
    }
  }
  MeshLoadOptions load;
  load.scale = 0.01;
  load.up = UpAxis::kY;
  const TriMesh soup = LoadMesh(dir / "soup.obj", load);
  const Eigen::AlignedBox3d bounds = soup.Bounds();
  EXPECT_NEAR(bounds.sizes().z(), 0.12, 1e-9);
  EXPECT_NEAR(bounds.min().z(), 0.0, 1e-9);
  RenderOptions opts;
  opts.noise = false;
  const Renderer r(soup, DefaultRig(), opts, PlaceOnTable(soup, MeshPlacement::kAuto));
  size_t object_pixels = 0;
  double max_err_true = 0, max_err_png = 0;
  for (int camera = 0; camera < 3; ++camera) {
    const FrameImages img = r.RenderFrame(camera, 20.0, 1, 4);
    ExpectAnalyticBoxDepth(r, img, camera, 20.0, bounds, PlaceOnTable(soup, MeshPlacement::kAuto), &object_pixels, &max_err_true,
                           &max_err_png);
  }
  std::printf("cm y-up soup: %zu object pixels, max |error| %.2e mm\n", object_pixels, max_err_true * 1e3);
  EXPECT_GT(object_pixels, 3 * 2000u);
  EXPECT_LT(max_err_true, 1e-5);
  // The CLI takes the same file with --scale/--up.
  const testing::CliResult cli = testing::RunGraspforge("render --quiet --steps 2 --scale 0.01 --up y --mesh " +
                                                         (dir / "soup.obj").string() + " --out " + (dir / "capture").string());
  EXPECT_EQ(cli.code, 0) << cli.out << cli.err;
  const Capture soup_capture = ReadCapture(dir / "capture");
  EXPECT_EQ(soup_capture.frames.size(), 6u);
  EXPECT_EQ(soup_capture.extra.value("object", ""), "soup");
  EXPECT_TRUE(fs::is_regular_file(dir / "capture" / "render.options.yaml"));
}

}  // namespace
}  // namespace gf
