#include "runtime/gpd.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/options.h"
#include "runtime/align.h"
#include "runtime/runtime.h"
#include "testing/meshes.h"
#include "testing/synthetic_view.h"

namespace gf {
namespace {

const Eigen::Vector3d kBoxSize(0.06, 0.04, 0.12);

// A box standing on the table seen from 45 deg elevation, its visible cloud, and its true surface
// (densely sampled) in the camera frame.
struct BoxScene {
  testing::SyntheticView view;
  Eigen::MatrixX3d visible_cam, truth_cam;
  Eigen::Vector3d up_cam;
};

BoxScene MakeBoxScene(double turntable_deg) {
  const TriMesh box = testing::MakeBox(kBoxSize);
  const Eigen::MatrixX3d dense = SampleMeshSurface(box, 150000, 3);
  BoxScene s;
  s.view = testing::RenderSyntheticView(box, dense, 45, turntable_deg, 0.0005, 1);
  s.visible_cam = VisibleCloud(s.view.image);
  s.truth_cam = (s.view.T_cam_obj * dense.transpose()).transpose();
  s.up_cam = s.view.T_cam_table.linear().col(2);
  return s;
}

GripperModel Robotiq() { return LoadGripper(FindGripperFile("robotiq_2f85")); }

// Points of `cloud_cam` (camera frame) inside any of the gripper's boxes at `opening_m`.
int PointsInsideGripper(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam,
                        const GripperModel& gripper, double opening_m) {
  const Eigen::Isometry3d T_grasp_cam = T_cam_grasp.inverse();
  int inside = 0;
  for (const GripperBox& b : GripperBoxes(gripper, opening_m)) {
    const Eigen::Isometry3d T_box_cam = b.T_grasp_box.inverse() * T_grasp_cam;
    for (Eigen::Index i = 0; i < cloud_cam.rows(); ++i) {
      const Eigen::Vector3d q = T_box_cam * Eigen::Vector3d(cloud_cam.row(i).transpose());
      if ((q.cwiseAbs() - b.half_extents_m).maxCoeff() < 0) ++inside;
    }
  }
  return inside;
}

// The lowest corner of the gripper's boxes above the table plane (z = 0 of the object frame).
double LowestGripperHeight(const Eigen::Isometry3d& T_obj_grasp, const GripperModel& gripper, double opening_m) {
  double lowest = 1e9;
  for (const GripperBox& b : GripperBoxes(gripper, opening_m))
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
      lowest = std::min(lowest, (T_obj_grasp * b.T_grasp_box * corner.cwiseProduct(b.half_extents_m)).z());
    }
  return lowest;
}

// Checks a candidate against the whole true box: no point of its surface inside the open gripper, none
// of the gripper below the table, and the box between the jaws: some of it between the pads (their
// extent in x and z), its extent between the fingers (fingertips to palm) along y within the open pads,
// centred, and as wide as the candidate says.
void ExpectHoldsTheTrueBox(const GpdCandidate& c, const BoxScene& s, const GripperModel& gripper) {
  EXPECT_EQ(PointsInsideGripper(c.T_cam_grasp, s.truth_cam, gripper, gripper.stroke_max_m), 0);
  const Eigen::Isometry3d T_obj_grasp = s.view.T_cam_obj.inverse() * c.T_cam_grasp;
  EXPECT_GT(LowestGripperHeight(T_obj_grasp, gripper, gripper.stroke_max_m), 0.0);
  const Eigen::Isometry3d T_grasp_cam = c.T_cam_grasp.inverse();
  const double palm_front_z = -gripper.pad_length_m / 2 - gripper.finger_length_m;
  int between_pads = 0;
  double y_min = 1e9, y_max = -1e9;
  for (Eigen::Index i = 0; i < s.truth_cam.rows(); ++i) {
    const Eigen::Vector3d q = T_grasp_cam * Eigen::Vector3d(s.truth_cam.row(i).transpose());
    if (std::abs(q.x()) > gripper.pad_width_m / 2 || q.z() > gripper.pad_length_m / 2 || q.z() < palm_front_z) continue;
    between_pads += q.z() > -gripper.pad_length_m / 2;
    y_min = std::min(y_min, q.y());
    y_max = std::max(y_max, q.y());
  }
  EXPECT_GT(between_pads, 100);
  EXPECT_GT(y_min, -gripper.stroke_max_m / 2);
  EXPECT_LT(y_max, gripper.stroke_max_m / 2);
  EXPECT_NEAR(0.5 * (y_min + y_max), 0.0, 0.004);
  EXPECT_NEAR(c.width_m, y_max - y_min, 0.006);
  EXPECT_GE(c.points_between, GpdOptions{}.min_points_between);
}

// Oblique views show a face whose normal can be a closing axis: the best candidates close along a
// face normal pair (within 15 deg, never along the box's height, which exceeds the stroke) and hold the
// true box.
TEST(Gpd, BestCandidatesOnABoxAreCollisionFreeAntipodalAndHoldTheBox) {
  const GripperModel gripper = Robotiq();
  for (double turntable : {30.0, 150.0, 240.0}) {
    SCOPED_TRACE("turntable " + std::to_string(turntable));
    const BoxScene s = MakeBoxScene(turntable);
    ASSERT_GT(s.visible_cam.rows(), 1000);
    const GpdResult r = GpdCandidates(s.visible_cam, gripper, GpdOptions{}, 7, s.up_cam);
    EXPECT_EQ(r.sampled, GpdOptions{}.samples);
    EXPECT_EQ(r.hands, r.sampled * GpdOptions{}.hand_orientations);
    EXPECT_GE(r.collision_free, int(r.candidates.size()));
    ASSERT_GE(r.candidates.size(), 3u);
    for (size_t k = 1; k < r.candidates.size(); ++k) EXPECT_GE(r.candidates[k - 1].score, r.candidates[k].score);
    for (const GpdCandidate& c : r.candidates) {
      EXPECT_GE(c.points_between, GpdOptions{}.min_points_between);
      EXPECT_LE(c.width_m + 2 * GpdOptions{}.width_clearance_m, gripper.stroke_max_m);
    }
    // A single view shows one face of an antipodal pair: the best score is about one side's strength.
    EXPECT_GT(r.candidates[0].score, 0.6);
    EXPECT_LE(r.candidates[0].score, 1.0 + 1e-9);
    for (size_t k = 0; k < 3; ++k) {
      SCOPED_TRACE("candidate " + std::to_string(k));
      const GpdCandidate& c = r.candidates[k];
      const Eigen::Matrix3d R_obj_grasp = s.view.T_cam_obj.linear().transpose() * c.T_cam_grasp.linear();
      Eigen::Index axis;
      const double along = R_obj_grasp.col(1).cwiseAbs().maxCoeff(&axis);
      // Within 15 deg up to the noise of the normals (hand orientations are 22.5 deg apart).
      EXPECT_GT(along, std::cos(16 * M_PI / 180));
      EXPECT_NE(axis, 2) << "the box's height exceeds the stroke";
      ExpectHoldsTheTrueBox(c, s, gripper);
    }
  }
}

// From every side, the best candidates avoid the hidden part of the box. Face-on (turntable 0, 90, ...)
// the camera sees no face whose normal is a feasible closing axis with the far jaw in observed space:
// the ranking has no antipodal evidence there, yet the candidates must stay out of the box.
TEST(Gpd, BestCandidatesAvoidTheHiddenBoxFromEverySide) {
  const GripperModel gripper = Robotiq();
  for (double turntable = 0; turntable < 360; turntable += 30) {
    SCOPED_TRACE("turntable " + std::to_string(turntable));
    const BoxScene s = MakeBoxScene(turntable);
    const GpdResult r = GpdCandidates(s.visible_cam, gripper, GpdOptions{}, 7, s.up_cam);
    ASSERT_GE(r.candidates.size(), 5u);
    for (size_t k = 0; k < 5; ++k) {
      SCOPED_TRACE("candidate " + std::to_string(k));
      EXPECT_EQ(PointsInsideGripper(r.candidates[k].T_cam_grasp, s.truth_cam, gripper, gripper.stroke_max_m), 0);
    }
  }
}

TEST(Gpd, DeterministicForASeed) {
  const BoxScene s = MakeBoxScene(30);
  const GripperModel gripper = Robotiq();
  GpdOptions o;
  o.samples = 30;
  const GpdResult a = GpdCandidates(s.visible_cam, gripper, o, 11, s.up_cam);
  const GpdResult b = GpdCandidates(s.visible_cam, gripper, o, 11, s.up_cam);
  const GpdResult other = GpdCandidates(s.visible_cam, gripper, o, 12, s.up_cam);
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  EXPECT_EQ(a.collision_free, b.collision_free);
  for (size_t k = 0; k < a.candidates.size(); ++k) {
    EXPECT_EQ(a.candidates[k].T_cam_grasp.matrix(), b.candidates[k].T_cam_grasp.matrix()) << k;
    EXPECT_EQ(a.candidates[k].score, b.candidates[k].score) << k;
  }
  EXPECT_FALSE(other.candidates.size() == a.candidates.size() &&
               other.candidates[0].T_cam_grasp.matrix() == a.candidates[0].T_cam_grasp.matrix());
}

// `min_points_between` keeps only hands with that many cloud points between the pads.
TEST(Gpd, MinPointsBetweenThePadsFiltersHands) {
  const BoxScene s = MakeBoxScene(30);
  GpdOptions o;
  const size_t all = GpdCandidates(s.visible_cam, Robotiq(), o, 7, s.up_cam).candidates.size();
  o.min_points_between = 400;
  const GpdResult dense = GpdCandidates(s.visible_cam, Robotiq(), o, 7, s.up_cam);
  EXPECT_LT(dense.candidates.size(), all);
  for (const GpdCandidate& c : dense.candidates) EXPECT_GE(c.points_between, 400);
}

// Hands approaching from below the table are rejected when the table normal is known, and no hand
// reaches below the table plane through the cloud's lowest point.
TEST(Gpd, TableNormalRejectsHandsFromBelow) {
  const BoxScene s = MakeBoxScene(30);
  const GripperModel gripper = Robotiq();
  const GpdResult with_table = GpdCandidates(s.visible_cam, gripper, GpdOptions{}, 7, s.up_cam);
  const double lowest = (s.visible_cam * s.up_cam).minCoeff();
  for (const GpdCandidate& c : with_table.candidates) {
    EXPECT_LE(s.up_cam.dot(c.T_cam_grasp.linear().col(2)), std::sin(5 * M_PI / 180) + 1e-9);
    for (const GripperBox& b : GripperBoxes(gripper, gripper.stroke_max_m))
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
        const Eigen::Vector3d p = c.T_cam_grasp * b.T_grasp_box * corner.cwiseProduct(b.half_extents_m);
        EXPECT_GE(s.up_cam.dot(p) - lowest, GpdOptions{}.table_clearance_m - 1e-9);
      }
  }
  // Without the table some hands come from below it or reach under its plane.
  const GpdResult free = GpdCandidates(s.visible_cam, gripper, GpdOptions{}, 7);
  int from_below = 0;
  for (const GpdCandidate& c : free.candidates) from_below += s.up_cam.dot(c.T_cam_grasp.linear().col(2)) > 0.2;
  EXPECT_GT(from_below, 0);
  EXPECT_GT(free.candidates.size(), with_table.candidates.size());
}

// On a short box, hands from above stop with the fingertips just above the table instead of being
// rejected: no hand comes closer to the table than `table_clearance_m`, and the deepest ones stop
// within a push step of it. The shadow is off: it reaches under the table plane behind the box and
// would stop some hands there too.
TEST(Gpd, HandsFromAboveStopAtTheTable) {
  const Eigen::Vector3d size(0.06, 0.04, 0.03);
  const TriMesh box = testing::MakeBox(size);
  const testing::SyntheticView v = testing::RenderSyntheticView(box, SampleMeshSurface(box, 100000, 3), 45, 30, 0.0005, 1);
  const GripperModel gripper = Robotiq();
  GpdOptions o;
  o.shadow_length_m = 0;
  const GpdResult r = GpdCandidates(VisibleCloud(v.image), gripper, o, 7, v.T_cam_table.linear().col(2));
  int from_above = 0;
  double deepest = 1e9;
  for (const GpdCandidate& c : r.candidates) {
    const Eigen::Isometry3d T_obj_grasp = v.T_cam_obj.inverse() * c.T_cam_grasp;
    if (T_obj_grasp.linear()(2, 2) > -0.995) continue;  // within 6 deg of straight down
    ++from_above;
    const double lowest = LowestGripperHeight(T_obj_grasp, gripper, gripper.stroke_max_m);
    EXPECT_GT(lowest, o.table_clearance_m - 0.002);
    deepest = std::min(deepest, lowest);
  }
  EXPECT_GT(from_above, 0);
  EXPECT_LT(deepest, o.table_clearance_m + o.push_step_m);
}

// A lone visible sheet (its far side hidden) with the shadow off: a hand closing across the sheet
// would put its far pad behind the surface, where the object may be; the inward-contact test rejects
// every hand whose closing axis lies within 60 deg of the sheet's normal, and only it does.
TEST(Gpd, InwardContactsRejectHandsWithAPadBehindTheSurface) {
  Eigen::MatrixX3d sheet(31 * 31, 3);
  for (int i = 0; i < 31; ++i)
    for (int j = 0; j < 31; ++j) sheet.row(31 * i + j) << -0.03 + 0.002 * i, -0.03 + 0.002 * j, 0.5;
  GpdOptions o;
  o.shadow_length_m = 0;
  o.samples = 200;
  auto min_angle_to_normal = [&](const GpdOptions& options) {
    double min_deg = 90;
    for (const GpdCandidate& c : GpdCandidates(sheet, Robotiq(), options, 3).candidates)
      min_deg = std::min(min_deg, std::acos(std::abs(c.T_cam_grasp.linear()(2, 1))) * 180 / M_PI);
    return min_deg;
  };
  EXPECT_GE(min_angle_to_normal(o), 60.0 - 1e-6);
  o.min_contact_alignment = -1;
  EXPECT_LT(min_angle_to_normal(o), 30.0);
}

TEST(Gpd, AntipodalScoreKnownAnswers) {
  // Two contacts 4 cm apart, one on each side, and a point in the middle (not a contact).
  Eigen::MatrixX3d p(3, 3), n(3, 3);
  p << 0, -0.02, 0, 0, 0.02, 0, 0, 0, 0;
  n << 0, -1, 0, 0, 1, 0, 0, 0, 1;
  auto score = [&]() { return AntipodalScore(FindContactSides(p, n, -0.02, 0.02, 0.003), 20); };
  const ContactSides both = FindContactSides(p, n, -0.02, 0.02, 0.003);
  EXPECT_EQ(both.count[0], 1);
  EXPECT_EQ(both.count[1], 1);
  EXPECT_NEAR(both.alignment[0], 1.0, 1e-12);
  EXPECT_NEAR(score(), 2.0, 1e-12);
  // Only one side's surface faces its pad (the other side seen edge-on): one side's strength.
  n.row(0) << 0, 0, 1;
  EXPECT_NEAR(score(), 1.0, 1e-12);
  // A normal 10 deg off the closing axis inside a 20 deg cone; 30 deg off is outside it.
  const double a10 = 10 * M_PI / 180, a30 = 30 * M_PI / 180;
  n.row(1) << std::sin(a10), std::cos(a10), 0;
  const double want = (std::cos(a10) - std::cos(20 * M_PI / 180)) / (1 - std::cos(20 * M_PI / 180));
  EXPECT_NEAR(score(), want, 1e-12);
  n.row(1) << std::sin(a30), std::cos(a30), 0;
  EXPECT_NEAR(score(), 0.0, 1e-12);
  // A surface facing the other pad: this pad would be behind it (alignment -1), no strength.
  n.row(1) << 0, -1, 0;
  EXPECT_NEAR(FindContactSides(p, n, -0.02, 0.02, 0.003).alignment[1], -1.0, 1e-12);
  EXPECT_NEAR(score(), 0.0, 1e-12);
  // Contacts are the points within the band of each extreme: a wider band takes the middle point too.
  n.row(1) << 0, 1, 0;
  EXPECT_EQ(FindContactSides(p, n, -0.02, 0.02, 0.025).count[0], 2);
  EXPECT_EQ(FindContactSides(p, n, -0.02, 0.02, 0.025).count[1], 2);
}

// The WorkError thrown by `run`, or an empty message when it throws none.
template <class F>
std::string WorkErrorOf(F run) {
  try {
    run();
  } catch (const WorkError& e) {
    return e.what();
  }
  return "";
}

TEST(Gpd, TooFewPointsOrNoCandidateIsAWorkError) {
  const GripperModel gripper = Robotiq();
  const std::string empty = WorkErrorOf([&] { GpdCandidates(Eigen::MatrixX3d(0, 3), gripper, GpdOptions{}, 1); });
  EXPECT_NE(empty.find("has 0 points, fewer than 10"), std::string::npos) << empty;
  Eigen::MatrixX3d five(5, 3);
  for (int i = 0; i < 5; ++i) five.row(i) << 0.001 * i, -0.002 * i, 0.5 + 0.001 * i * i;
  const std::string few = WorkErrorOf([&] { GpdCandidates(five, gripper, GpdOptions{}, 1); });
  EXPECT_NE(few.find("has 5 points"), std::string::npos) << few;
  // Fingertips asked to reach farther past the sample than the fingers are long: no hand survives.
  const BoxScene s = MakeBoxScene(30);
  GpdOptions deep;
  deep.min_depth_m = gripper.pad_length_m + gripper.finger_length_m + 0.001;
  const std::string none = WorkErrorOf([&] { GpdCandidates(s.visible_cam, gripper, deep, 1, s.up_cam); });
  EXPECT_NE(none.find("no collision-free hand"), std::string::npos) << none;
  deep.min_depth_m = 0.02;
  EXPECT_NO_THROW(GpdCandidates(s.visible_cam, gripper, deep, 1, s.up_cam));
}

TEST(Gpd, DefaultOptionsAreValidAndBadValuesRejected) {
  EXPECT_EQ(GpdOptions{}.Check(), "");
  auto bad = [](auto edit) {
    GpdOptions o;
    edit(&o);
    return o.Check();
  };
  EXPECT_NE(bad([](GpdOptions* o) { o->samples = 0; }), "");
  EXPECT_NE(bad([](GpdOptions* o) { o->neighbour_radius_m = 0; }), "");
  EXPECT_NE(bad([](GpdOptions* o) { o->hand_orientations = 0; }), "");
  EXPECT_NE(bad([](GpdOptions* o) { o->push_step_m = -0.001; }), "");
  EXPECT_NE(bad([](GpdOptions* o) { o->friction_cone_deg = 90; }), "");
  EXPECT_NE(bad([](GpdOptions* o) { o->min_points_between = 0; }), "");
  EXPECT_NE(bad([](GpdOptions* o) { o->max_upward_approach_deg = 91; }), "");
  // Every field is serialised once, and YAML sets it strictly.
  const auto info = DescribeOptions(GpdOptions{});
  EXPECT_EQ(info.size(), 16u);
  GpdOptions from_yaml;
  ReadOptionsYamlText("samples: 40\nshadow_length_m: 0\nfriction_cone_deg: 15\n", "test", &from_yaml);
  EXPECT_EQ(from_yaml.samples, 40);
  EXPECT_EQ(from_yaml.shadow_length_m, 0.0);
  EXPECT_EQ(from_yaml.friction_cone_deg, 15.0);
  EXPECT_ANY_THROW(ReadOptionsYamlText("sample: 40\n", "test", &from_yaml));
  GpdOptions o;
  o.push_step_m = 0;
  const BoxScene s = MakeBoxScene(30);
  EXPECT_THROW(GpdCandidates(s.visible_cam, Robotiq(), o, 1), UsageError);
}

}  // namespace
}  // namespace gf
