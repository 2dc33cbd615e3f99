// The second gripper, by config alone (issue 14): configs/grippers/franka_panda.yaml planned with,
// simulated, and carried through every stage that takes --gripper.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_io.h"
#include "grasps/grasps.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "sim/sim.h"
#include "testing/exact_box_capture.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"
#include "testing/fast_plan_options.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

GripperModel Panda() { return LoadGripper(FindGripperFile("franka_panda")); }

GraspPlanOptions FastOptions(int count) { return testing::FastPlanOptions(count, 300); }

// A 5 x 9 x 12 cm, 0.3 kg box: the Panda's planned grasps close within its 80 mm and lift it.
TEST(FrankaPanda, PlannedGraspsOnABoxLiftInPhysics) {
  const GripperModel panda = Panda();
  ASSERT_EQ(panda.name, "franka_panda");
  const TriMesh mesh = testing::MakeBox({0.05, 0.09, 0.12}, 2);
  const GraspPlanResult plan = PlanGrasps(mesh, panda, FastOptions(10), 0, 2);
  ASSERT_GE(plan.grasps.size(), 10u);
  const GraspFile file = ToGraspFile(plan, panda.name, "box");
  EXPECT_EQ(file.gripper, "franka_panda");
  for (const auto& g : file.grasps) EXPECT_LE(g.width_m, panda.stroke_max_m);
  SimObjectOptions so;
  so.mass_kg = 0.3;
  const SimObject object = MakeSimObject(mesh, so);
  const auto trials = SimulateGrasps(object, file.grasps, panda, SimOptions{}, 0, 2);
  size_t ok = 0;
  for (const auto& t : trials) ok += t.success;
  std::printf("franka_panda on the box: %zu of %zu lift; best grasp: width %.1f mm, lifted %.3f m, slip %.1f mm, %s\n",
              ok, trials.size(), 1e3 * trials[0].width_m, trials[0].lifted_m, 1e3 * trials[0].slip_m,
              trials[0].success ? "success" : trials[0].reason.c_str());
  EXPECT_TRUE(trials[0].success) << trials[0].reason;
  EXPECT_GE(trials[0].lifted_m, 0.5 * SimOptions{}.lift_m);
  EXPECT_GE(ok, 9u);
}

// 83 mm every way: within the Robotiq's 85 mm stroke, beyond the Panda's 80 mm. The YAML's stroke is
// what the planner uses.
TEST(FrankaPanda, ObjectWiderThanItsStrokeHasNoGrasp) {
  const TriMesh cube = testing::MakeBox({0.083, 0.083, 0.083});
  EXPECT_THROW(PlanGrasps(cube, Panda(), FastOptions(5), 0, 2), WorkError);
  EXPECT_GE(PlanGrasps(cube, LoadGripper(FindGripperFile("robotiq_2f85")), FastOptions(5), 0, 2).grasps.size(), 1u);
}

// grasps -> sim -> exemplar -> labels -> validate-labels -> evaluate, each with --gripper franka_panda,
// on an exact synthetic capture of a 6 x 16 x 21 cm box; the gripper is recorded at every step, and a
// --gripper that contradicts the files is refused.
TEST(FrankaPanda, EveryStageRunsWithTheGripperFlag) {
  const fs::path dir = testing::TempDir("franka_panda_cli");
  testing::SyntheticCaptureSpec spec;
  spec.steps = 8;
  spec.elevations_deg = {25, 55};
  const fs::path capture = dir / "capture";
  testing::WriteSyntheticCapture(capture, spec);
  const std::string mesh = (capture / "truth/mesh.ply").string();
  const std::string d = dir.string() + "/";
  auto run = [](const std::string& args) {
    const testing::CliResult r = testing::RunGraspforge(args);
    EXPECT_EQ(r.code, 0) << args << "\n" << r.out << r.err;
    std::printf("%s", r.out.c_str());
    return r.code;
  };
  const std::string g = " --gripper franka_panda";
  ASSERT_EQ(run("grasps --quiet" + g + " --mesh " + mesh + " --object box --count 8 --out " + d + "grasps.json"), 0);
  EXPECT_EQ(ReadGraspFile(d + "grasps.json").gripper, "franka_panda");
  ASSERT_EQ(run("sim --quiet" + g + " --mesh " + mesh + " --grasps " + d + "grasps.json --out " + d + "sim.json"), 0);
  const nlohmann::json sim = ReadJsonFile(d + "sim.json");
  EXPECT_EQ(sim.at("settings").at("gripper"), "franka_panda");
  EXPECT_GE(sim.at("summary").at("successes").get<int>(), 6);
  ASSERT_EQ(run("exemplar --quiet" + g + " --grasps " + d + "grasps.json --category box --mesh " + mesh + " --out " + d +
                "exemplar.json"),
            0);
  EXPECT_EQ(ReadExemplarFile(d + "exemplar.json").gripper, "franka_panda");
  ASSERT_EQ(run("labels --quiet" + g + " --capture " + capture.string() + " --exemplar " + d + "exemplar.json --mesh " +
                mesh + " --out " + d + "labels --augment 0"),
            0);
  ASSERT_EQ(run("validate-labels --quiet" + g + " --labels " + d + "labels --out " + d + "validate.json"), 0);
  ASSERT_EQ(run("evaluate --quiet" + g + " --labels " + d + "labels --out " + d +
                "eval --set 'proposals=[naive]' --set 'refines=[none]' --split train --max-samples 4"),
            0);
  const std::string report = ReadJsonFile(d + "eval/report.json").dump();
  EXPECT_NE(report.find("franka_panda"), std::string::npos) << "the report names the gripper it simulated";

  // A --gripper that is not the one the grasps were planned for: exit 3 naming the file, nothing written.
  const testing::CliResult bad = testing::RunGraspforge("exemplar --quiet --gripper robotiq_2f85 --grasps " + d +
                                                        "grasps.json --category box --out " + d + "ex2.json");
  EXPECT_EQ(bad.code, 3) << bad.err;
  EXPECT_NE(bad.err.find("grasps.json"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(d + "ex2.json"));
  const testing::CliResult bad_labels =
      testing::RunGraspforge("labels --quiet --gripper robotiq_2f85 --capture " + capture.string() + " --exemplar " +
                             d + "exemplar.json --mesh " + mesh + " --out " + d + "labels2");
  EXPECT_EQ(bad_labels.code, 3) << bad_labels.err;
  EXPECT_NE(bad_labels.err.find("exemplar.json"), std::string::npos) << bad_labels.err;
  EXPECT_FALSE(fs::exists(d + "labels2"));
}

}  // namespace
}  // namespace gf
