// Every <stage>.options.yaml regenerates its stage's output (issue 12): fed back with --config, the
// file alone (no --scale, --up) gives the same bytes. The mesh here is in centimetres with y up, so a
// file that forgot how the mesh was read would re-read it 100 times too large and lying on its side.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/mesh.h"
#include "io/mesh_io.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

// A 5 x 9 x 12 cm box (z up, metres) written as a centimetre, y-up file: LoadMesh with scale 0.01 and
// up y gives the box back.
fs::path WriteCentimetreYUpBox(const fs::path& dir) {
  TriMesh box = testing::MakeBox({0.05, 0.09, 0.12}, 2);
  Eigen::Isometry3d T_y_z = Eigen::Isometry3d::Identity();
  T_y_z.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  box.Transform(T_y_z);
  box.V *= 100.0;
  const fs::path file = dir / "box_cm_yup.ply";
  SaveMesh(file, box);
  return file;
}

// The planner settings of testing::FastPlanOptions(4, 300), as --set flags.
const char* kFastPlan =
    " --count 4 --set antipodal_samples=300 --set approach_samples=30 --set rotations=6 --set anneal.starts=4"
    " --set anneal.steps=40 --set anneal.polish_evaluations=20 --set robust_samples=4";

testing::CliResult Ok(const std::string& args) {
  testing::CliResult r = testing::RunGraspforge(args + " --quiet --threads 2");
  EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
  return r;
}

TEST(OptionsRegenerate, GraspsSimAndExemplarFromTheirOptionsFilesAlone) {
  const fs::path dir = testing::TempDir("options_regenerate");
  const std::string mesh = WriteCentimetreYUpBox(dir).string();
  // Both runs write to the same folder (paths inside outputs are relative to it); the first is then
  // moved aside, and the second reads only its options files.
  const fs::path run = dir / "run", first = dir / "first";
  fs::create_directories(run);
  const std::string read_as = " --mesh " + mesh + " --scale 0.01 --up y";
  const std::string grasps = " --grasps " + (run / "grasps.json").string();
  Ok("grasps" + read_as + kFastPlan + " --object box --out " + (run / "grasps.json").string());
  Ok("sim" + read_as + grasps + " --out " + (run / "sim.json").string());
  Ok("exemplar" + read_as + grasps + " --category box --out " + (run / "exemplar.json").string());
  fs::rename(run, first);
  fs::create_directories(run);
  auto config = [&](const char* stage) { return " --config " + (first / (std::string(stage) + ".options.yaml")).string(); };
  Ok("grasps --mesh " + mesh + config("grasps") + " --object box --out " + (run / "grasps.json").string());
  Ok("sim --mesh " + mesh + grasps + config("sim") + " --out " + (run / "sim.json").string());
  Ok("exemplar --mesh " + mesh + grasps + " --category box" + config("exemplar") + " --out " +
     (run / "exemplar.json").string());
  for (const char* file : {"grasps.json", "grasps.options.yaml", "sim.json", "exemplar.json"})
    EXPECT_EQ(testing::FileBytes(first / file), testing::FileBytes(run / file)) << file;

  // The files must say how the mesh was read: without that, the same commands read another object.
  for (const char* stage : {"grasps", "sim", "exemplar"}) {
    const std::string yaml = testing::FileBytes(first / (std::string(stage) + ".options.yaml"));
    EXPECT_NE(yaml.find("scale: 0.01"), std::string::npos) << stage << ":\n" << yaml;
    EXPECT_NE(yaml.find("up: y"), std::string::npos) << stage << ":\n" << yaml;
  }
  const testing::CliResult as_metres = testing::RunGraspforge("sim --mesh " + mesh + grasps + " --quiet --out " +
                                                              (run / "as_metres.json").string());
  EXPECT_NE(testing::FileBytes(first / "sim.json"), testing::FileBytes(run / "as_metres.json")) << as_metres.err;
}

}  // namespace
}  // namespace gf
