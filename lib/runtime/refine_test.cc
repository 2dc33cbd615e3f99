// Refinement by snapping, with known answers: a box whose faces the true grasp closes on, seen whole
// (a reconstruction) and from one camera (a visible cloud).
#include "core/error.h"
#include "runtime/refine.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/transform.h"
#include "runtime/align.h"
#include "runtime/runtime.h"
#include "testing/meshes.h"
#include "testing/synthetic_view.h"

namespace gf {
namespace {

using testing::RenderSyntheticView;
using testing::SyntheticView;

const Eigen::Vector3d kBox(0.06, 0.04, 0.12);

GripperModel Gripper() { return LoadGripper(FindGripperFile("robotiq_2f85")); }

// Top-down across the box's 4 cm side (tool y = obj y, z = -obj z), the grasp point on the top face,
// or `deeper_m` further in (the planner's exemplars on the demo boxes reach 12.7 mm deeper).
Eigen::Isometry3d TopGrasp(const GripperModel& g, double deeper_m = 0) {
  Eigen::Isometry3d T_obj_tool = Eigen::Isometry3d::Identity();
  T_obj_tool.linear() << -1, 0, 0, 0, 1, 0, 0, 0, -1;
  T_obj_tool.translation() = Eigen::Vector3d(0, 0, kBox.z() - deeper_m) - T_obj_tool.linear() * g.grasp_point_m;
  return T_obj_tool;
}

Eigen::MatrixX3d Transformed(const Eigen::Isometry3d& T, const Eigen::MatrixX3d& p) {
  return ((T.linear() * p.transpose()).colwise() + T.translation()).transpose();
}

double DistanceToCloud(const Eigen::Vector3d& p, const Eigen::MatrixX3d& cloud) {
  return std::sqrt((cloud.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff());
}

struct Scene {
  TriMesh mesh = testing::MakeBox(kBox);
  Eigen::MatrixX3d dense = SampleMeshSurface(mesh, 150000, 3);
};

const Scene& TheScene() {
  static const Scene s;
  return s;
}

TEST(Snap, DefaultOptionsAreValidAndTheGripperHasAGraspPoint) {
  EXPECT_EQ(SnapOptions{}.Check(), "");
  EXPECT_EQ(SnapOptions{}.method, SnapMethod::kCenter);
  const GripperModel g = Gripper();
  EXPECT_LT(g.grasp_point_m.z(), 0);  // behind the pads' centre: the pads reach over the surface
  EXPECT_LE(std::abs(g.grasp_point_m.z()), g.pad_length_m / 2);
  GripperModel bad = g;
  bad.grasp_point_m.y() = 0.01;
  EXPECT_NE(bad.Check(), "");
  SnapOptions o;
  EXPECT_THROW(ApplyOptionOverrides({{"method", "centre"}}, &o), UsageError);
}

TEST(Snap, CorrectGraspIsLeftWhereItIs) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  for (const std::string method : {"center", "nearest"}) {
    SnapOptions o;
    o.method = *ParseEnum(kSnapMethodNames, method);
    // The paper's nearest-point snap moves a deeper grasp's grasp point up onto the top face.
    const std::vector<double> depths = method == "center" ? std::vector<double>{0.0, 0.0127} : std::vector<double>{0.0};
    for (const double turntable : {20.0, 90.0, 200.0})
    for (const double deeper : depths) {
      const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 45, turntable, 0.0005, 1);
      const Eigen::Isometry3d T_cam_grasp = v.T_cam_obj * TopGrasp(g, deeper);
      // The whole object (a reconstruction) and the visible cloud.
      const SnapResult whole = SnapGrasp(T_cam_grasp, Transformed(v.T_cam_obj, s.dense.topRows(20000)), g, o);
      const SnapResult seen = SnapGrasp(T_cam_grasp, VisibleCloud(v.image), g, o, Eigen::Vector3d::Zero());
      for (const SnapResult* r : {&whole, &seen}) {
        // The paper's snap lands on a cloud point: up to the cloud's spacing (1.2 mm) off along the surface.
        const Eigen::Vector3d d_tool = T_cam_grasp.linear().transpose() * (r->T_cam_grasp.translation() - T_cam_grasp.translation());
        EXPECT_LE(std::abs(d_tool.z()), 0.001) << method << " " << turntable << " " << r->how;
        EXPECT_LE(d_tool.norm(), method == "center" ? 0.001 : 0.002) << method << " " << turntable << " " << r->how;
        EXPECT_LE(RotationAngle(r->T_cam_grasp.linear(), T_cam_grasp.linear()), 1e-12);
      }
      if (method == "center") {
        EXPECT_EQ(whole.how, "center");
      }
    }
  }
}

// A camera level with the box's side sees only the face toward it: the far face the other pad closes
// on is hidden. Centring between the visible extremes pulled the grasp half the box's width toward the
// camera, a pad into the box; the grasp must stay.
TEST(Snap, HiddenFarSideDoesNotPullTheGraspOffTheObject) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 5, 90, 0.0005, 2);  // sees the -y face only
  const Eigen::MatrixX3d visible = VisibleCloud(v.image);
  const Eigen::Isometry3d T_cam_grasp = v.T_cam_obj * TopGrasp(g);
  const SnapResult r = SnapGrasp(T_cam_grasp, visible, g, SnapOptions{}, Eigen::Vector3d::Zero(), &v.image);
  EXPECT_EQ(r.how, "center depth");
  EXPECT_LE((r.T_cam_grasp.translation() - T_cam_grasp.translation()).norm(), 0.0015);
  // Seen from 45 deg the far side is hidden too, but the top face's far edge stands over it, and the
  // camera saw no object just beyond that edge: a grasp 12 mm off across the box is centred again.
  const SyntheticView oblique = RenderSyntheticView(s.mesh, s.dense, 45, 90, 0.0005, 4);
  const Eigen::Isometry3d T_oblique = oblique.T_cam_obj * TopGrasp(g);
  const SnapResult e = SnapGrasp(T_oblique * Eigen::Translation3d(0, 0.012, 0), VisibleCloud(oblique.image), g,
                                 SnapOptions{}, Eigen::Vector3d::Zero(), &oblique.image);
  EXPECT_EQ(e.how, "center");
  EXPECT_LE((e.T_cam_grasp.translation() - T_oblique.translation()).norm(), 0.0015);
  // Without the image to confirm it, the edge is no side: the grasp stays off (depth only).
  const SnapResult u = SnapGrasp(T_oblique * Eigen::Translation3d(0, 0.012, 0), VisibleCloud(oblique.image), g,
                                 SnapOptions{}, Eigen::Vector3d::Zero());
  EXPECT_EQ(u.how, "center depth");
  // Both contacts seen (from above): a grasp 12 mm off along the closing axis is centred again.
  const SyntheticView above = RenderSyntheticView(s.mesh, s.dense, 80, 90, 0.0005, 3);
  const Eigen::Isometry3d T_true = above.T_cam_obj * TopGrasp(g);
  const SnapResult c = SnapGrasp(T_true * Eigen::Translation3d(0, 0.012, 0),
                                 Transformed(above.T_cam_obj, s.dense.topRows(20000)), g, SnapOptions{});
  EXPECT_EQ(c.how, "center");
  EXPECT_LE((c.T_cam_grasp.translation() - T_true.translation()).norm(), 0.0015);
}

// From a low camera the closing region can hold one face only, seen obliquely: in the depth noise it is
// a band 4-5 mm thick, and a few of its noisy normals (or its rim's, blended toward the palm) face the
// other pad. Taken for two contacts, it centred a correct grasp 20 mm off across the box (26 mm into a
// collision on the protocol's potted meat, 5 deg camera, 1.4 mm noise: the Carmine's at 0.7 m).
TEST(Snap, ANoisyFaceIsOneContactNotTwo) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  for (const double elevation : {5.0, 15.0})
    for (double turntable = 0; turntable < 360; turntable += 10) {
      const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, elevation, turntable, 0.0014, 7);
      const Eigen::Isometry3d T_cam_grasp = v.T_cam_obj * TopGrasp(g);
      const SnapResult r = SnapGrasp(T_cam_grasp, VisibleCloud(v.image), g, SnapOptions{}, Eigen::Vector3d::Zero(), &v.image);
      if (r.how != "center") continue;
      // Along the closing axis; the depth step may move it along the approach.
      const Eigen::Vector3d d_tool = T_cam_grasp.linear().transpose() * (r.T_cam_grasp.translation() - T_cam_grasp.translation());
      EXPECT_LE(std::abs(d_tool.y()), 0.0015) << elevation << " deg, turntable " << turntable << ", width " << r.width_m;
    }
  // In the same noise, two contacts the camera did see (the near face and the top face's far edge, from
  // 45 deg) still centre a grasp 12 mm off. (From 70 deg of turntable the far edge is not confirmed in
  // this noise, with or without the rule above: the grasp then stays where it was put.)
  for (const double turntable : {90.0, 110.0, 250.0, 270.0, 290.0}) {
    const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 45, turntable, 0.0014, 8);
    const Eigen::Isometry3d T_true = v.T_cam_obj * TopGrasp(g);
    const SnapResult r = SnapGrasp(T_true * Eigen::Translation3d(0, 0.012, 0), VisibleCloud(v.image), g, SnapOptions{},
                                   Eigen::Vector3d::Zero(), &v.image);
    const Eigen::Vector3d d_tool = T_true.linear().transpose() * (r.T_cam_grasp.translation() - T_true.translation());
    EXPECT_EQ(r.how, "center") << turntable;
    EXPECT_LE(std::abs(d_tool.y()), 0.002) << turntable;
  }
}

// srnet refinements snap onto the visible cloud and the reconstruction's hidden points together. A
// reconstruction a little too large or misplaced put points beyond a face the camera saw, and centring
// on them moved correct grasps by centimetres; measured contacts must win, and the reconstruction may
// only stand in for a side the camera did not see.
TEST(Snap, AReconstructionOnlyStandsInForASideTheCameraDidNotSee) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  // Both sides observed (from 45 deg: the near face, and the top face's far edge over the hidden one).
  const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 45, 90, 0.0005, 6);
  const Eigen::MatrixX3d visible = VisibleCloud(v.image);
  const Eigen::Isometry3d T_true = v.T_cam_obj * TopGrasp(g);
  // A reconstruction 20% too wide across the closing axis and 12 mm off along it.
  Eigen::Affine3d A_obj_bad = Eigen::Affine3d::Identity();
  A_obj_bad.translate(Eigen::Vector3d(0, 0.012, 0)).scale(Eigen::Vector3d(1, 1.2, 1));
  const Eigen::MatrixX3d bad_cam = Transformed(v.T_cam_obj, (A_obj_bad * s.dense.topRows(20000).transpose()).transpose());
  const SnapResult first = SnapGraspMeasuredFirst(T_true, visible, bad_cam, g, SnapOptions{}, &v.image);
  EXPECT_EQ(first.how, "center");
  EXPECT_LE((first.T_cam_grasp.translation() - T_true.translation()).norm(), 0.0015);
  // The two clouds as one, as before: the grasp follows the reconstruction's far face.
  Eigen::MatrixX3d both(bad_cam.rows() + visible.rows(), 3);
  both << bad_cam, visible;
  const SnapResult merged = SnapGrasp(T_true, both, g, SnapOptions{}, std::nullopt, &v.image);
  EXPECT_GE((merged.T_cam_grasp.translation() - T_true.translation()).norm(), 0.005);
  // A reconstruction 36% too tall: its top face 43 mm above the measured one, where the palm would
  // touch it, must not pull the grasp back (a retraction of 44 mm on the demo gelatin box).
  Eigen::Affine3d A_obj_tall = Eigen::Affine3d::Identity();
  A_obj_tall.scale(Eigen::Vector3d(1, 1, 1.36));
  const Eigen::MatrixX3d tall_cam = Transformed(v.T_cam_obj, (A_obj_tall * s.dense.topRows(20000).transpose()).transpose());
  const SnapResult depth_first = SnapGraspMeasuredFirst(T_true, visible, tall_cam, g, SnapOptions{}, &v.image);
  EXPECT_LE((depth_first.T_cam_grasp.translation() - T_true.translation()).norm(), 0.0015);
  Eigen::MatrixX3d both_tall(tall_cam.rows() + visible.rows(), 3);
  both_tall << tall_cam, visible;
  const SnapResult merged_tall = SnapGrasp(T_true, both_tall, g, SnapOptions{}, std::nullopt, &v.image);
  EXPECT_GE((merged_tall.T_cam_grasp.translation() - T_true.translation()).norm(), 0.005);

  // Level with the box the camera sees the -y face only; a correct reconstruction supplies the far
  // face, and a grasp 8 mm off across the box is centred again (the visible cloud alone cannot).
  const SyntheticView level = RenderSyntheticView(s.mesh, s.dense, 5, 90, 0.0005, 7);
  const Eigen::MatrixX3d seen = VisibleCloud(level.image);
  const Eigen::Isometry3d T_level = level.T_cam_obj * TopGrasp(g);
  const Eigen::Isometry3d T_off = T_level * Eigen::Translation3d(0, 0.008, 0);
  const Eigen::MatrixX3d recon_cam = Transformed(level.T_cam_obj, s.dense.topRows(20000));
  const SnapResult alone = SnapGrasp(T_off, seen, g, SnapOptions{}, Eigen::Vector3d::Zero(), &level.image);
  EXPECT_EQ(alone.how, "center depth");
  const SnapResult helped = SnapGraspMeasuredFirst(T_off, seen, recon_cam, g, SnapOptions{}, &level.image);
  EXPECT_EQ(helped.how, "center");
  EXPECT_LE((helped.T_cam_grasp.translation() - T_level.translation()).norm(), 0.0015);
}

// What of a reconstruction the camera could not have seen, or saw. A label crop holds no depth outside the
// object's mask: a point beside or above the silhouette lies where the camera saw no object and must
// not pass as hidden (it did: only the depth test was applied).
TEST(Snap, HiddenPointsAreWhereTheCameraSawNeitherEmptySpaceNorAnotherThing) {
  const Scene& s = TheScene();
  SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 45, 30, 0.0005, 8);
  v.image.depth.setTo(0, v.image.mask < 128);  // as in a label crop
  const Eigen::MatrixX3d recon_cam = Transformed(v.T_cam_obj, s.dense.topRows(20000));
  const Eigen::MatrixX3d hidden = HiddenPoints(recon_cam, v.image, 0.006, 2);
  // A correct reconstruction loses nothing: its points lie on or behind what the camera measured.
  EXPECT_EQ(hidden.rows(), 20000);
  // 2 cm in front of the face the camera saw, toward the camera: empty space.
  const Eigen::Vector3d on_face_cam = VisibleCloud(v.image).row(0).transpose();
  const Eigen::MatrixX3d in_front = (on_face_cam * (1 - 0.02 / on_face_cam.norm())).transpose();
  EXPECT_EQ(HiddenPoints(in_front, v.image, 0.006, 2).rows(), 0);
  // 3 cm above the top face's centre: outside the mask, where the camera saw no object.
  const Eigen::Vector3d above_cam = v.T_cam_obj * Eigen::Vector3d(0, 0, kBox.z() + 0.03);
  const Eigen::MatrixX3d above = above_cam.transpose();
  EXPECT_EQ(HiddenPoints(above, v.image, 0.006, 2).rows(), 0);
  EXPECT_EQ(HiddenPoints(above, v.image, 0.006, 1000).rows(), 1);  // within the margin: no depth, kept
  // The box's centre lies behind the face the camera saw: hidden.
  const Eigen::MatrixX3d centre = (v.T_cam_obj * Eigen::Vector3d(0, 0, kBox.z() / 2)).transpose();
  EXPECT_EQ(HiddenPoints(centre, v.image, 0.006, 2).rows(), 1);
}

TEST(Snap, GraspPointEndsOnTheSurface) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 45, 30, 0.0005, 4);
  const Eigen::MatrixX3d visible = VisibleCloud(v.image);
  const Eigen::Isometry3d T_true = v.T_cam_obj * TopGrasp(g);
  // 15 mm short of the surface along the approach, 6 mm off across it.
  const Eigen::Isometry3d T_off = T_true * Eigen::Translation3d(0.006, 0, -0.015);
  SnapOptions nearest;
  nearest.method = SnapMethod::kNearest;
  const SnapResult n = SnapGrasp(T_off, visible, g, nearest);
  EXPECT_EQ(n.how, "nearest");
  EXPECT_LE(DistanceToCloud(n.T_cam_grasp * g.grasp_point_m, visible), 1e-9);
  EXPECT_LE(RotationAngle(n.T_cam_grasp.linear(), T_off.linear()), 1e-12);
  const SnapResult c = SnapGrasp(T_off, visible, g, SnapOptions{}, Eigen::Vector3d::Zero());
  EXPECT_LE(DistanceToCloud(c.T_cam_grasp * g.grasp_point_m, visible), 0.0015);
  // The depth error is gone; the sideways offset along the pads' width stays (nothing to centre on).
  EXPECT_LE(std::abs((T_true.inverse() * c.T_cam_grasp).translation().z()), 0.0015);
  // Far from the object (nothing between the jaws): the paper's nearest-point snap.
  Eigen::Isometry3d far = T_true;
  far.translation() = v.T_cam_obj * Eigen::Vector3d(0, 0, 0.35);
  const SnapResult f = SnapGrasp(far, visible, g, SnapOptions{}, Eigen::Vector3d::Zero());
  EXPECT_EQ(f.how, "nearest");
  EXPECT_LE(DistanceToCloud(f.T_cam_grasp * g.grasp_point_m, visible), 1e-9);
}

TEST(Snap, OrientKeepsAGoodGraspAndTurnsABadOneToTheFaces) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 45, 30, 0.0005, 5);
  const Eigen::MatrixX3d recon = Transformed(v.T_cam_obj, s.dense.topRows(8000));
  const Eigen::MatrixX3d normals = EstimateNormals(recon);
  const Eigen::MatrixX3d visible = VisibleCloud(v.image);
  const Eigen::Isometry3d T_true = v.T_cam_obj * TopGrasp(g);
  const SnapResult kept = SnapGraspOriented(T_true, recon, normals, visible, g, SnapOptions{});
  EXPECT_EQ(kept.how, "orient kept");
  EXPECT_LE((kept.T_cam_grasp.translation() - T_true.translation()).norm(), 0.0015);
  EXPECT_LE(RotationAngle(kept.T_cam_grasp.linear(), T_true.linear()), 1e-12);
  // Turned 45 deg about the approach axis: the jaws close on the box's corners; orient turns them back.
  const Eigen::Isometry3d T_yawed = T_true * Eigen::AngleAxisd(45 * M_PI / 180, Eigen::Vector3d::UnitZ());
  const SnapResult r = SnapGraspOriented(T_yawed, recon, normals, visible, g, SnapOptions{});
  EXPECT_EQ(r.how, "orient");
  EXPECT_GT(r.antipodal, 0.9);
  // The closing axis ends normal to a pair of faces (x or y of the box, either way).
  const Eigen::Vector3d y_obj = (v.T_cam_obj.inverse() * r.T_cam_grasp).linear().col(1);
  EXPECT_GE(std::max(std::abs(y_obj.x()), std::abs(y_obj.y())), std::cos(8 * M_PI / 180)) << y_obj.transpose();
}

// The protocol's failure of srnet+orient (docs/runtime.md): seen from near the table, the camera sees
// the box from one side only, and a reconstruction aligned a quarter turn off says the box is 4 cm deep
// along its 6 cm side. From a proposal turned 45 deg off the faces, orient then turns the jaws to close
// across that 6 cm side with 5 cm between them: into the hidden part of the box. With the depth image
// (`orient_seen_empty`) a rotation may not put more of the gripper where the camera saw no room than
// the snapped grasp has there, and the jaws close across the 4 cm side, a grasp of the true box.
TEST(Snap, OrientDoesNotTurnAJawIntoSpaceOnlyTheReconstructionVouchesFor) {
  const Scene& s = TheScene();
  const GripperModel g = Gripper();
  for (const double turntable : {0.0, 90.0, 270.0}) {
    SCOPED_TRACE(turntable);
    const SyntheticView v = RenderSyntheticView(s.mesh, s.dense, 5, turntable, 0.0005, 7);
    const Eigen::MatrixX3d visible = VisibleCloud(v.image);
    const Eigen::Isometry3d T_obj_misaligned(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
    const Eigen::MatrixX3d predicted = Transformed(v.T_cam_obj * T_obj_misaligned, s.dense.topRows(8000));
    Eigen::MatrixX3d recon(predicted.rows() + visible.rows(), 3);  // as the runtime's: predicted, then measured
    recon << predicted, visible;
    const Eigen::MatrixX3d normals = EstimateNormals(recon);
    const Eigen::Isometry3d T_proposal =
        v.T_cam_obj * TopGrasp(g) * Eigen::AngleAxisd(45 * M_PI / 180, Eigen::Vector3d::UnitZ());
    SnapOptions off;
    off.orient_seen_empty = false;
    const SnapResult unchecked = SnapGraspOriented(T_proposal, recon, normals, visible, g, off, true, &v.image);
    const SnapResult checked = SnapGraspOriented(T_proposal, recon, normals, visible, g, SnapOptions{}, true, &v.image);
    const SnapResult no_image = SnapGraspOriented(T_proposal, recon, normals, visible, g, SnapOptions{}, true);
    const auto y_obj = [&](const SnapResult& r) { return (v.T_cam_obj.inverse() * r.T_cam_grasp).linear().col(1).eval(); };
    ASSERT_EQ(unchecked.how, "orient");
    EXPECT_GE(std::abs(y_obj(unchecked).x()), 0.95) << y_obj(unchecked).transpose();  // into the box
    EXPECT_LT(unchecked.width_m, kBox.x() - 0.005);  // jaws inside the true 6 cm side
    EXPECT_TRUE(no_image.T_cam_grasp.isApprox(unchecked.T_cam_grasp, 1e-12));  // nothing to check against
    ASSERT_EQ(checked.how, "orient");
    EXPECT_GE(std::abs(y_obj(checked).y()), 0.95) << y_obj(checked).transpose();  // across the 4 cm side
  }
}

TEST(Infer, NaNNaiveHeightNamesItself) {
  InferOptions o;
  EXPECT_EQ(o.Check(), "");
  o.naive_height_m = NAN;
  EXPECT_NE(o.Check().find("naive_height_m"), std::string::npos) << o.Check();
}

}  // namespace
}  // namespace gf
