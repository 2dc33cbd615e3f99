// The rotation error against a label counts a grasp and its half turn about the approach axis as one
// grasp, in infer's grasp.json (InferResult::ToJson) as in evaluate's report.
#include <gtest/gtest.h>

#include <cmath>

#include "core/grasp_frame.h"
#include "core/transform.h"
#include "runtime/runtime.h"

namespace gf {
namespace {

Eigen::Isometry3d Label() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.01, -0.02, 0.5);
  return T;
}

TEST(GraspRotationDistance, HalfTurnAboutApproachIsTheSameGrasp) {
  const Eigen::Matrix3d R = Label().linear();
  EXPECT_NEAR(GraspRotationDistance(R, R * RotZ(M_PI).linear()), 0, 1e-9);
  EXPECT_NEAR(GraspRotationDistance(R * RotZ(M_PI).linear(), R), 0, 1e-9);
  // About the closing axis a half turn is a different grasp (approach reversed).
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR(GraspRotationDistance(R, R * Ry), M_PI, 1e-6);  // acos is coarse near pi
  // Small turns count as they are, from either of the two equivalent poses.
  EXPECT_NEAR(GraspRotationDistance(R, R * RotZ(0.1).linear()), 0.1, 1e-9);
  EXPECT_NEAR(GraspRotationDistance(R, R * RotZ(M_PI + 0.1).linear()), 0.1, 1e-9);
}

TEST(InferResultToJson, RotationErrorIgnoresTheHalfTurnAsEvaluateDoes) {
  InferInputs in;
  in.T_cam_grasp_label = Label();
  InferResult r;
  r.T_cam_grasp = Label() * RotZ(M_PI);                   // the label, turned half way about z
  r.T_cam_proposal = Label() * RotZ(M_PI + 5 * M_PI / 180);  // 5 degrees off that
  const nlohmann::json j = r.ToJson(InferOptions{}, in);
  EXPECT_NEAR(j["error_vs_label"]["refined"]["r_deg"].get<double>(), 0, 1e-6);
  EXPECT_NEAR(j["error_vs_label"]["proposal"]["r_deg"].get<double>(), 5, 1e-6);
  EXPECT_NEAR(j["error_vs_label"]["refined"]["t_m"].get<double>(), 0, 1e-12);
}

}  // namespace
}  // namespace gf
