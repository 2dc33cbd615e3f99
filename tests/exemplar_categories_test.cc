// Category rules carry over to instances they were not written for (issue 15). The rim anchor finds a
// mug's handle wherever it is; on the five YCB boxes of the recipe the exemplar chosen from each box's
// planned grasps lies in the region the box category intends, judged from the box's own geometry.
// (The same measurement on the mug and shoe families of datasets/mugs and datasets/shoes does not
// reach 95% yet: their planned grasps rarely cover the rule's target. Measured figures: the closing
// note of issue 15.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "exemplar/exemplar.h"
#include "grasps/grasps.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "objects/objects.h"
#include "testing/fast_plan_options.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

constexpr double kDeg = M_PI / 180;
constexpr uint64_t kRecipeSeed = 1;  // the recipes' SEED

double ApproachFromAboveDeg(const Eigen::Isometry3d& T_obj_grasp) {
  return std::acos(std::clamp(-T_obj_grasp.linear().col(2).z(), -1.0, 1.0)) / kDeg;
}

// A box from above, across its thinner side, near the vertical axis through the top's centre.
std::string BoxMiss(const GeneratedObject& o, const Eigen::Isometry3d& T_obj_grasp) {
  const Eigen::AlignedBox3d b = o.mesh.Bounds();
  const Eigen::Vector3d thin = b.sizes().x() <= b.sizes().y() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  if (ApproachFromAboveDeg(T_obj_grasp) > 15) return "not from above";
  if (std::acos(std::min(1.0, std::abs(T_obj_grasp.linear().col(1).dot(thin)))) / kDeg > 15) return "not across the thin side";
  if ((T_obj_grasp.translation().head<2>() - b.center().head<2>()).norm() > 0.01) return "off the top's centre";
  return "";
}

struct FamilyResult {
  size_t objects = 0, in_region = 0;
};

FamilyResult MeasureFamily(const std::string& recipe, std::string (*miss)(const GeneratedObject&, const Eigen::Isometry3d&)) {
  const GripperModel gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  FamilyResult result;
  for (const ObjectSpec& spec : LoadObjectSpecs(fs::path(GF_SOURCE_DIR) / "datasets" / recipe / "objects.yaml")) {
    const CategoryRule rule = LoadCategoryRule(spec.category);
    for (int i = 0; i < spec.count; ++i) {
      const GeneratedObject o = MakeObject(spec, kRecipeSeed, i);
      const GraspPlanResult plan = PlanGrasps(o.mesh, gripper, testing::FastPlanOptions(60, 1500), kRecipeSeed, 2);
      const GraspFile file = ToGraspFile(plan, gripper.name, o.name);
      ExemplarObject object = ExemplarObjectFromGraspFile(file);
      object.vertices = o.mesh.V;
      const ExemplarChoice choice = ChooseExemplar(file.grasps, rule, object);
      const std::string why = choice.fallback ? "fell back to max_quality" : miss(o, file.grasps[choice.index].T_obj_grasp);
      ++result.objects;
      result.in_region += why.empty();
      std::printf("%-16s %-28s %s\n", o.name.c_str(), choice.details.value("region", std::string("-")).c_str(),
                  why.empty() ? "in the intended region" : why.c_str());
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
  const FamilyResult r = MeasureFamily("ycb-boxes", BoxMiss);
  EXPECT_EQ(r.objects, 5u);
  EXPECT_GE(r.in_region, 0.95 * r.objects);
}

}  // namespace
}  // namespace gf
