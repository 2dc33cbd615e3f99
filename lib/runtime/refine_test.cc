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
      if (method == "center") EXPECT_EQ(whole.how, "center");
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

TEST(Infer, NaNNaiveHeightNamesItself) {
  InferOptions o;
  EXPECT_EQ(o.Check(), "");
  o.naive_height_m = NAN;
  EXPECT_NE(o.Check().find("naive_height_m"), std::string::npos) << o.Check();
}

}  // namespace
}  // namespace gf
