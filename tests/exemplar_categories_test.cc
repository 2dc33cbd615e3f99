// Category rules carry over to instances they were not written for (issue 15). The rim anchor finds a
// mug's handle wherever it is; on the five YCB boxes of the recipe, and on mugs and shoes of the mug
// and shoe recipes whose planned grasps hold none in the rule's region, the exemplar lies in the region
// the category intends, judged from each object's own geometry (testing::IntendedRegionMiss). The
// full count on every mug, shoe and box of the recipes is `graspforge bench exemplar`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "exemplar/exemplar.h"
#include "grasps/grasps.h"
#include "gripper/gripper.h"
#include "core/json_io.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "objects/objects.h"
#include "testing/exemplar_regions.h"
#include "testing/fast_plan_options.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

constexpr double kDeg = M_PI / 180;
constexpr uint64_t kRecipeSeed = 1;  // the recipes' SEED

struct FamilyResult {
  size_t objects = 0, in_region = 0, chose_seeded = 0;
};

// The exemplars of `recipe`'s objects (all, or the instances listed), planned with the test's fast
// settings, the rule's regions planned where they hold no planned grasp, chosen by the rule.
FamilyResult MeasureFamily(const std::string& recipe, const std::vector<int>& instances = {}) {
  const GripperModel gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  FamilyResult result;
  for (const ObjectSpec& spec : LoadObjectSpecs(fs::path(GF_SOURCE_DIR) / "datasets" / recipe / "objects.yaml")) {
    std::vector<int> which = instances;
    if (which.empty())
      for (int i = 0; i < spec.count; ++i) which.push_back(i);
    for (int i : which) {
      const GeneratedObject o = MakeObject(spec, kRecipeSeed, i);
      const testing::ExemplarOnObject r =
          testing::ChooseExemplarOn(o, gripper, testing::FastPlanOptions(60, 1500), kRecipeSeed, 2);
      ++result.objects;
      result.in_region += r.miss.empty();
      result.chose_seeded += r.chose_seeded;
      std::printf("%-16s %-28s %s%s\n", o.name.c_str(), r.region.c_str(),
                  r.miss.empty() ? "in the intended region" : r.miss.c_str(), r.chose_seeded ? " (target-seeded)" : "");
    }
  }
  std::printf("%s: %zu of %zu exemplars in the intended region\n", recipe.c_str(), result.in_region, result.objects);
  return result;
}

// The anchor alone, on mugs turned every way: it finds the handle and puts the target on the rim's
// wall opposite it, whatever the mug's size.
TEST(ExemplarCategories, RimAnchorFindsTheHandleWhereverItIs) {
  CategoryRule rule = LoadCategoryRule("mug");
  for (double azimuth : {0.0, 75.0, 180.0, 250.0}) {
    MugParams m;
    m.outer_radius_m = azimuth > 100 ? 0.038 : 0.047;
    m.height_m = azimuth > 100 ? 0.09 : 0.11;
    m.handle_azimuth_deg = azimuth;
    ExemplarObject object;
    object.vertices = MakeMug(m).V;
    const std::vector<RuleTarget> targets = ResolveTargets(rule, object);
    ASSERT_EQ(targets.size(), 1u);
    const double found = targets[0].found.at("handle_azimuth_deg").get<double>();
    EXPECT_LT(std::abs(std::remainder(found - azimuth, 360.0)), 3.0) << azimuth;
    const Eigen::Vector3d want(-(m.outer_radius_m - 0.5 * m.wall_m) * std::cos(azimuth * kDeg),
                               -(m.outer_radius_m - 0.5 * m.wall_m) * std::sin(azimuth * kDeg), m.height_m - rule.rim_depth_m);
    EXPECT_LT((targets[0].point_obj - want).norm(), 0.002) << azimuth << ": " << targets[0].point_obj.transpose();
    EXPECT_NEAR(targets[0].approach_obj.z(), -1.0, 1e-12);
  }
  // A cup without a handle has no side opposite it: the rule says so.
  ExemplarObject cup;
  cup.vertices = MakeCylinder(0.04, 0.1, 0.002, 0.004).V;
  EXPECT_THROW(ResolveTargets(rule, cup), WorkError);
  EXPECT_THROW(ResolveTargets(rule, ExemplarObject{}), UsageError);
}

TEST(ExemplarCategories, BoxesTopCentreAcrossTheThinSide) {
  const FamilyResult r = MeasureFamily("ycb-boxes");
  EXPECT_EQ(r.objects, 5u);
  EXPECT_GE(r.in_region, 0.95 * r.objects);
}

// Mugs and shoes of the recipes whose planned grasps hold none in the rule's region (with these fast
// settings; the rim opposite the handle is a few percent of a mug's surface): the exemplar must be
// one planned in the region, and land where the category intends.
TEST(ExemplarCategories, MugRimsOppositeTheHandleWherePlanningMissedThem) {
  const FamilyResult r = MeasureFamily("mugs", {0, 1, 2});
  EXPECT_EQ(r.in_region, r.objects);
  EXPECT_EQ(r.chose_seeded, r.objects);
}

// Shoes: the widest of the recipe (98-103 mm, wider than the stroke: the collar or the toe only), on
// which the earlier shoe (a closed top curling over the mouth) gave no grasp at all. With the padded
// collar the planned grasps reach the collar's region on most shoes, target seeding on the others.
TEST(ExemplarCategories, ShoeCollarsLeftOfTheMouthOnShoesWiderThanTheStroke) {
  const FamilyResult r = MeasureFamily("shoes", {10, 18, 19});
  EXPECT_EQ(r.in_region, r.objects);
}

// Through the binary, as the recipes run it: `grasps --category mug` plans the rim opposite the
// handle where the planned grasps miss it and says so in grasps.json; `exemplar` chooses one of those
// grasps, its figures saying the region and that the grasp lies in it.
TEST(ExemplarCategories, GraspsCategoryPlansTheRuleRegionForTheExemplarStage) {
  const fs::path dir = testing::TempDir("exemplar_categories_cli");
  const ObjectSpec spec = LoadObjectSpecs(fs::path(GF_SOURCE_DIR) / "datasets" / "mugs" / "objects.yaml").at(0);
  const GeneratedObject mug = MakeObject(spec, kRecipeSeed, 0);
  SaveMesh(dir / "mug.ply", mug.mesh);
  const std::string fast =
      " --count 60 --set antipodal_samples=1500 --set approach_samples=30 --set rotations=6 --set anneal.starts=4"
      " --set anneal.steps=40 --set anneal.polish_evaluations=20 --set robust_samples=4 --seed 1 --threads 2 --quiet";
  const std::string mesh = " --mesh " + (dir / "mug.ply").string();
  testing::CliResult r = testing::RunGraspforge("grasps" + mesh + " --category mug --out " +
                                                (dir / "grasps.json").string() + fast);
  ASSERT_EQ(r.code, 0) << r.err;
  r = testing::RunGraspforge("exemplar" + mesh + " --grasps " + (dir / "grasps.json").string() +
                             " --category mug --out " + (dir / "exemplar.json").string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json grasps = ReadJsonFile(dir / "grasps.json"), exemplar = ReadJsonFile(dir / "exemplar.json");
  const nlohmann::json& seeding = grasps.at("target_seeding");
  EXPECT_EQ(seeding.at("targets").at(0).at("planned_in_region"), 0) << seeding.dump();
  ASSERT_GT(seeding.at("seeded").get<int>(), 0) << seeding.dump();
  EXPECT_GE(exemplar.at("index").get<int>(), seeding.at("first_seeded_index").get<int>());
  EXPECT_EQ(exemplar.at("figures").at("region"), "rim opposite the handle");
  EXPECT_TRUE(exemplar.at("figures").at("in_region").get<bool>()) << exemplar.at("figures").dump();
  EXPECT_LE(exemplar.at("figures").at("distance_m").get<double>(), 0.01);
  const GraspFile file = ReadGraspFile(dir / "grasps.json");
  EXPECT_EQ(testing::MugRimMiss(mug, file.grasps.at(exemplar.at("index").get<size_t>()).T_obj_grasp), "");
}

}  // namespace
}  // namespace gf
