#include "grasps/grasps.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/json_io.h"
#include "core/random.h"
#include "grasps/wrench.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "testing/run_graspforge.h"
#ifdef GF_HAVE_EXEMPLAR
#include "exemplar/exemplar.h"
#endif
#ifdef GF_HAVE_OBJECTS
#include "objects/objects.h"
#endif
#ifdef GF_HAVE_SIM
#include "sim/sim.h"
#include "testing/fast_plan_options.h"
#endif

namespace fs = std::filesystem;

namespace gf {
namespace {

GripperModel Gripper() { return LoadGripper(std::string(GF_SOURCE_DIR) + "/configs/grippers/robotiq_2f85.yaml"); }

// A closed box of extents `size` resting on z = 0, 12 triangles, or as a triangle soup (no shared
// vertices, random winding) when `soup`.
TriMesh Box(const Eigen::Vector3d& size, bool soup = false, uint64_t seed = 1) {
  TriMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << ((i & 1) ? 0.5 : -0.5) * size.x(), ((i & 2) ? 0.5 : -0.5) * size.y(), (i & 4) ? size.z() : 0.0;
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.F.resize(12, 3);
  for (int i = 0; i < 12; ++i) m.F.row(i) << f[i][0], f[i][1], f[i][2];
  if (!soup) return m;
  TriMesh s;
  s.V.resize(36, 3);
  s.F.resize(12, 3);
  Rng rng(seed);
  for (int i = 0; i < 12; ++i) {
    const bool flip = rng.Uniform() < 0.5;
    for (int k = 0; k < 3; ++k) s.V.row(3 * i + k) = m.V.row(m.F(i, flip ? 2 - k : k));
    s.F.row(i) << 3 * i, 3 * i + 1, 3 * i + 2;
  }
  return s;
}

// Small, fast settings for tests.
GraspPlanOptions FastOptions() { return gf::testing::FastPlanOptions(40, 250); }

// Independent of the planner's separating-axis test: exact geometry by other means. A box and a
// triangle intersect iff a triangle vertex lies in the box, a triangle edge crosses the box (slabs),
// or a box edge crosses the triangle. Gaps are point-to-triangle distances from a grid over the pad's
// inner face, edges included.
struct IndependentCheck {
  explicit IndependentCheck(const TriMesh& m) : mesh(m), table_z(m.Bounds().min().z()) {}

  static bool SegmentHitsBox(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& h) {
    double t0 = 0, t1 = 1;
    const Eigen::Vector3d d = q - p;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(d[i]) < 1e-15) {
        if (std::abs(p[i]) > h[i]) return false;
        continue;
      }
      double a = (-h[i] - p[i]) / d[i], b = (h[i] - p[i]) / d[i];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) return false;
    }
    return true;
  }
  static bool SegmentHitsTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double dp = n.dot(p - a), dq = n.dot(q - a);
    if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq) return false;
    const Eigen::Vector3d x = p + (q - p) * (dp / (dp - dq));
    const double s1 = n.dot((b - a).cross(x - a)), s2 = n.dot((c - b).cross(x - b)), s3 = n.dot((a - c).cross(x - c));
    return (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
  }
  static double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c) {
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d x = p - n.dot(p - a) * n;
    const double s1 = n.dot((b - a).cross(x - a)), s2 = n.dot((c - b).cross(x - b)), s3 = n.dot((a - c).cross(x - c));
    if (s1 >= 0 && s2 >= 0 && s3 >= 0) return std::abs(n.dot(p - a));
    auto seg = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
      const double t = std::clamp((p - u).dot(v - u) / std::max(1e-30, (v - u).squaredNorm()), 0.0, 1.0);
      return (p - (u + t * (v - u))).norm();
    };
    return std::min({seg(a, b), seg(b, c), seg(c, a)});
  }
  bool BoxHitsMesh(const Eigen::Isometry3d& T_obj_box, const Eigen::Vector3d& h) const {
    const Eigen::Isometry3d T_box_obj = T_obj_box.inverse();
    const Eigen::Vector3d hs = h.array() - 1e-6;  // touching within a micrometre is not a collision
    std::vector<Eigen::Vector3d> corners(8);
    for (int i = 0; i < 8; ++i)
      corners[i] = Eigen::Vector3d((i & 1) ? hs.x() : -hs.x(), (i & 2) ? hs.y() : -hs.y(), (i & 4) ? hs.z() : -hs.z());
    const double reach = hs.norm();
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      const Eigen::Vector3d a = T_box_obj * mesh.vertex(mesh.F(f, 0)), b = T_box_obj * mesh.vertex(mesh.F(f, 1)),
                            c = T_box_obj * mesh.vertex(mesh.F(f, 2));
      if (PointTriangleDistance(Eigen::Vector3d::Zero(), a, b, c) > reach) continue;
      if (SegmentHitsBox(a, b, hs) || SegmentHitsBox(b, c, hs) || SegmentHitsBox(c, a, hs)) return true;
      for (int i = 0; i < 8; ++i)
        for (int k = 0; k < 3; ++k)
          if (!(i & (1 << k)) && SegmentHitsTriangle(corners[i], corners[i | (1 << k)], a, b, c)) return true;
    }
    return false;
  }
  double PadGap(const Eigen::Isometry3d& T_obj_box, const Eigen::Vector3d& h, int side) const {
    // The inner face is at -side * h.y in the box frame (the pad at -y closes toward +y).
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d centre = T_obj_box.translation();
    const double reach = h.norm() + 0.002;
    std::vector<Eigen::Index> near;
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
      if (PointTriangleDistance(centre, mesh.vertex(mesh.F(f, 0)), mesh.vertex(mesh.F(f, 1)), mesh.vertex(mesh.F(f, 2))) < reach)
        near.push_back(f);
    for (int i = 0; i <= 10; ++i)
      for (int k = 0; k <= 10; ++k) {
        const Eigen::Vector3d p_box(-h.x() + 2 * h.x() * i / 10, -side * h.y(), -h.z() + 2 * h.z() * k / 10);
        const Eigen::Vector3d p = T_obj_box * p_box;
        for (Eigen::Index f : near)
          best = std::min(best, PointTriangleDistance(p, mesh.vertex(mesh.F(f, 0)), mesh.vertex(mesh.F(f, 1)),
                                                      mesh.vertex(mesh.F(f, 2))));
      }
    return best;
  }
  bool TableFree(const Eigen::Isometry3d& T, const Eigen::Vector3d& half) const {
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d c((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(), (i & 4) ? half.z() : -half.z());
      if ((T * c).z() < table_z - 1e-6) return false;
    }
    return true;
  }
  // "" when the grasp passes, else what failed.
  std::string Check(const GripperModel& g, const Eigen::Isometry3d& T_obj_grasp, double width) const {
    if (!(width >= g.stroke_min_m && width <= g.stroke_max_m)) return "width outside the stroke";
    for (const auto& b : GripperBoxes(g, width)) {
      const Eigen::Isometry3d T = T_obj_grasp * b.T_grasp_box;
      if (BoxHitsMesh(T, b.half_extents_m)) return "collides with the object";
      if (!TableFree(T, b.half_extents_m)) return "collides with the table";
      if (b.part == GripperBox::Part::kPad && !(PadGap(T, b.half_extents_m, b.side) <= 0.001))
        return "a pad is more than 1 mm from the surface";
    }
    return {};
  }
  const TriMesh& mesh;
  double table_z = 0;
};

void ExpectValidGrasps(const TriMesh& mesh, const GraspPlanResult& plan, const std::string& what) {
  IndependentCheck check(mesh);
  const GripperModel g = Gripper();
  size_t positive = 0;
  for (size_t i = 0; i < plan.grasps.size(); ++i) {
    const auto& c = plan.grasps[i];
    EXPECT_EQ(check.Check(g, c.T_obj_grasp, c.width_m), "") << what << " grasp " << i;
    positive += c.quality.epsilon > 0 ? 1 : 0;
  }
  EXPECT_GE(positive, 0.9 * plan.grasps.size()) << what;
}

TEST(GraspOptions, DefaultsAreValid) {
  EXPECT_EQ(GraspPlanOptions{}.Check(), "");
  GraspPlanOptions o;
  EXPECT_THROW(ApplyOptionOverrides({{"collision", "ray"}}, &o), UsageError);
  o = GraspPlanOptions{};
  o.contact_tolerance_m = 0.01;
  EXPECT_NE(o.Check(), "");
  EXPECT_EQ(CategoryRule{}.Check(), "");
}

TEST(Wrench, AntipodalPairIsForceClosureAndSameSideIsNot) {
  const Eigen::Vector3d c(0, 0, 0);
  auto a = SoftFingerWrenches({-0.02, 0, 0}, {1, 0, 0}, c, 0.05, 1.0, 8, 0.005);
  auto b = SoftFingerWrenches({0.02, 0, 0}, {-1, 0, 0}, c, 0.05, 1.0, 8, 0.005);
  a.insert(a.end(), b.begin(), b.end());
  const WrenchQuality q = EvaluateWrenches(a);
  EXPECT_EQ(q.rank, 6);
  EXPECT_TRUE(q.force_closure);
  EXPECT_GT(q.epsilon, 0.01);
  EXPECT_GT(q.volume, 0);
  // Both contacts push the same way: the origin is outside the hull.
  auto d = SoftFingerWrenches({-0.02, 0, 0}, {1, 0, 0}, c, 0.05, 1.0, 8, 0.005);
  auto e = SoftFingerWrenches({-0.02, 0.01, 0}, {1, 0, 0}, c, 0.05, 1.0, 8, 0.005);
  d.insert(d.end(), e.begin(), e.end());
  EXPECT_FALSE(EvaluateWrenches(d).force_closure);
  // Low friction across a slanted pair: no closure either.
  auto f = SoftFingerWrenches({-0.02, 0, 0}, Eigen::Vector3d(1, 0, 1).normalized(), c, 0.05, 0.1, 8, 0.005);
  auto h = SoftFingerWrenches({0.02, 0, 0}, Eigen::Vector3d(-1, 0, 1).normalized(), c, 0.05, 0.1, 8, 0.005);
  f.insert(f.end(), h.begin(), h.end());
  EXPECT_FALSE(EvaluateWrenches(f).force_closure);
}

TEST(Evaluator, TopDownOnBoxFindsFacesWithinTolerance) {
  const TriMesh box = Box({0.05, 0.12, 0.10});
  const GripperModel g = Gripper();
  GraspPlanOptions o;
  GraspEvaluator ev(box, g, o);
  // Off-centre along the closing axis by 7 mm: the frame is re-centred between the contacts.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;  // y closing along x of the box, z down
  T.translation() = Eigen::Vector3d(0.007, 0, 0.08);
  const GraspCandidate c = ev.Evaluate(T);
  ASSERT_TRUE(c.ok()) << c.failure;
  EXPECT_NEAR(c.width_m, 0.05, 0.0007);  // bisection 0.2 mm + clearance 0.1 mm per pad
  EXPECT_NEAR(c.T_obj_grasp.translation().x(), 0.0, 0.0003);
  for (const auto& p : c.contacts) {
    EXPECT_NEAR(std::abs(p.point.x()), 0.025, 1e-6);
    EXPECT_NEAR(std::abs(p.normal.x()), 1.0, 1e-9);
    EXPECT_GT(p.normal.x() * p.point.x(), 0);  // facing the pad (outward)
  }
  EXPECT_TRUE(c.quality.force_closure);
  // Too deep: the palm hits the top face.
  T.translation() = Eigen::Vector3d(0, 0, 0.03);
  EXPECT_EQ(ev.Evaluate(T).failure, "open_collision");
  // From below: the table.
  Eigen::Isometry3d U = T;
  U.linear() << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  U.translation() = Eigen::Vector3d(0, 0, 0.01);
  EXPECT_EQ(ev.Evaluate(U).failure, "table_collision");
  // The Bullet GJK mode agrees.
  o.collision = GraspCollision::kGjk;
  GraspEvaluator gjk(box, g, o);
  T.translation() = Eigen::Vector3d(0.007, 0, 0.08);
  const GraspCandidate c2 = gjk.Evaluate(T);
  ASSERT_TRUE(c2.ok()) << c2.failure;
  EXPECT_NEAR(c2.width_m, c.width_m, 0.0006);
}

TEST(Plan, TriangleSoupInCentimetresYUp) {
  // A 4 x 9 x 7 cm box as a soup with random winding, written in centimetres with y up.
  TriMesh soup = Box({4, 9, 7}, true, 7);
  for (Eigen::Index i = 0; i < soup.num_vertices(); ++i) {
    const double y = soup.V(i, 1), z = soup.V(i, 2);
    soup.V(i, 1) = z;  // file's y = up
    soup.V(i, 2) = -y;
  }
  const fs::path dir = fs::path(GF_BINARY_DIR) / "grasps_test_tmp";
  fs::create_directories(dir);
  SaveMesh(dir / "soup.stl", soup);
  MeshLoadOptions load;
  load.scale = 0.01;
  load.up = UpAxis::kY;
  const TriMesh mesh = LoadMesh(dir / "soup.stl", load);
  EXPECT_NEAR(mesh.Bounds().sizes().x(), 0.04, 1e-6);
  EXPECT_NEAR(mesh.Bounds().sizes().z(), 0.07, 1e-6);
  const GraspPlanResult plan = PlanGrasps(mesh, Gripper(), FastOptions(), 3, 2);
  ASSERT_GE(plan.grasps.size(), 20u);
  ExpectValidGrasps(mesh, plan, "soup");
}

TEST(Plan, DeterministicForAnyThreadCount) {
  const TriMesh box = Box({0.06, 0.10, 0.08});
  GraspPlanOptions o = FastOptions();
  o.count = 15;
  const auto a = PlanGrasps(box, Gripper(), o, 11, 1);
  const auto b = PlanGrasps(box, Gripper(), o, 11, 2);
  const auto j1 = nlohmann::json(GraspToJson(ToGraspRecord(a.grasps.front()))).dump();
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  for (size_t i = 0; i < a.grasps.size(); ++i)
    EXPECT_EQ(nlohmann::json(GraspToJson(ToGraspRecord(a.grasps[i]))).dump(),
              nlohmann::json(GraspToJson(ToGraspRecord(b.grasps[i]))).dump());
  const auto c = PlanGrasps(box, Gripper(), o, 12, 2);
  EXPECT_NE(j1, nlohmann::json(GraspToJson(ToGraspRecord(c.grasps.front()))).dump());
}

TEST(Plan, NoGraspSaysWhy) {
  try {
    PlanGrasps(Box({0.12, 0.12, 0.12}), Gripper(), FastOptions(), 0, 2);
    FAIL() << "a 120 mm cube cannot be grasped with an 85 mm stroke";
  } catch (const WorkError& e) {
    EXPECT_NE(std::string(e.what()).find("wider than the gripper"), std::string::npos) << e.what();
  }
  try {
    PlanGrasps(Box({0.0008, 0.0008, 0.0008}), Gripper(), FastOptions(), 0, 2);
    FAIL() << "a 0.8 mm cube is too small";
  } catch (const WorkError& e) {
    EXPECT_NE(std::string(e.what()).find("too small"), std::string::npos) << e.what();
  }
}

#ifdef GF_HAVE_OBJECTS
#ifdef GF_HAVE_EXEMPLAR
// The exemplar stage's box rule on planned grasps of the YCB boxes (lib/exemplar).
TEST(Plan, YcbBoxesTopDownExemplarOnTheAxisAcrossTheThinSide) {
  for (const std::string& name : YcbBoxNames()) {
    const TriMesh mesh = MakeYcbBox(name);
    GraspPlanOptions o = FastOptions();
    o.count = 30;
    o.antipodal_samples = 150;
    const GraspPlanResult plan = PlanGrasps(mesh, Gripper(), o, 0, 2);
    ExpectValidGrasps(mesh, plan, name);
    const GraspFile file = ToGraspFile(plan, "robotiq_2f85", name);
    const ExemplarChoice ch = ChooseExemplar(file.grasps, LoadCategoryRule("box"), ExemplarObjectFromGraspFile(file));
    const auto& T = file.grasps[ch.index].T_obj_grasp;
    const Eigen::Vector3d size = YcbBoxSize(name);
    // The top face's central axis is the z axis (the box is centred on it).
    EXPECT_LT(T.translation().head<2>().norm(), 0.005) << name;
    EXPECT_LT(T.translation().z(), size.z()) << name << ": the tool point lies between the pads, below the top";
    EXPECT_GT(T.translation().z(), 0.0) << name;
    EXPECT_GT(-T.linear().col(2).z(), std::cos(15 * M_PI / 180)) << name;
    // Closing across the thinner horizontal side (x for the YCB boxes).
    EXPECT_GT(std::abs(T.linear().col(1).x()), std::cos(15 * M_PI / 180)) << name;
    EXPECT_NEAR(file.grasps[ch.index].width_m, size.x(), 0.001) << name;
  }
}
#endif

TEST(Plan, MugWiderThanTheStrokeIsGraspedByRimOrHandle) {
  MugParams p;
  const TriMesh mesh = MakeMug(p);
  ASSERT_GT(2 * p.outer_radius_m, Gripper().stroke_max_m);
  GraspPlanOptions o = FastOptions();
  o.antipodal_samples = 600;
  const GraspPlanResult plan = PlanGrasps(mesh, Gripper(), o, 0, 2);
  ASSERT_GE(plan.grasps.size(), 5u);
  ExpectValidGrasps(mesh, plan, "mug");
  // Rim: the pads straddle the wall (one contact inside the cavity, one outside) from above. Handle:
  // both contacts on the handle. Body chords (both outside, off the diameter) are the only other kind.
  auto on_rim = [&](const GraspCandidate& g) {
    const double r0 = g.contacts[0].point.head<2>().norm(), r1 = g.contacts[1].point.head<2>().norm();
    const double mid = p.outer_radius_m - 0.5 * p.wall_m;
    return (r0 - mid) * (r1 - mid) < 0 && g.T_obj_grasp.linear().col(2).z() < -0.2 &&
           std::min(r0, r1) > p.outer_radius_m - p.wall_m - 0.008;
  };
  auto on_handle = [&](const GraspCandidate& g) {
    return g.contacts[0].point.x() > p.outer_radius_m + 0.001 && g.contacts[1].point.x() > p.outer_radius_m + 0.001;
  };
  size_t rim = 0, handle = 0;
  for (const auto& g : plan.grasps) {
    rim += on_rim(g);
    handle += on_handle(g);
  }
  std::printf("mug: %zu grasps, %zu on the rim, %zu on the handle\n", plan.grasps.size(), rim, handle);
  EXPECT_GE(rim + handle, plan.grasps.size() / 2);
#ifdef GF_HAVE_EXEMPLAR
  // The mug category picks one of them.
  const GraspFile file = ToGraspFile(plan, "robotiq_2f85", "mug");
  ExemplarObject object = ExemplarObjectFromGraspFile(file);
  object.vertices = mesh.V;  // the rule finds the rim and the handle on the mesh
  const ExemplarChoice ch = ChooseExemplar(file.grasps, LoadCategoryRule("mug"), object);
  EXPECT_FALSE(ch.fallback);
  EXPECT_TRUE(on_rim(plan.grasps[ch.index]) || on_handle(plan.grasps[ch.index]));
#endif
}
#endif

#ifdef GF_HAVE_OBJECTS
// A shoe wider than the stroke (the datasets/shoes family's widest, 103 mm) can only be grasped on its
// collar or toe. With the collar a padded wall whose inner face is the mouth's edge, the pads close
// across it from above, one in the mouth: force-closure grasps there. (The earlier shoe, a closed top
// with the mouth cut in it, curled 6-12 mm over the inside: on its widest instances the planner found
// none at all, true mesh or reconstruction.)
TEST(Plan, ShoeWiderThanTheStrokeIsGraspedOnItsPaddedCollar) {
  ShoeParams p;
  p.width_m = 0.103;
  p.length_m = 0.257;
  p.heel_height_m = 0.108;
  p.toe_height_m = 0.060;
  p.mouth_length_m = 0.103;
  p.mouth_width_m = 0.059;
  const TriMesh mesh = MakeShoe(p);
  ASSERT_GT(p.width_m, Gripper().stroke_max_m);
  GraspPlanOptions o = FastOptions();
  o.antipodal_samples = 600;
  const GraspPlanResult plan = PlanGrasps(mesh, Gripper(), o, 0, 2);
  ExpectValidGrasps(mesh, plan, "shoe");
  const double mouth_cx = -0.5 * p.length_m + 2 * p.wall_m + 0.003 + 0.5 * p.mouth_length_m;  // as MakeShoe
  // One contact on the mouth's edge, the other on the upper's outside, on one side, beside the mouth.
  auto on_collar = [&](const GraspCandidate& g) {
    const double y0 = std::abs(g.contacts[0].point.y()), y1 = std::abs(g.contacts[1].point.y());
    const bool one_side = g.contacts[0].point.y() * g.contacts[1].point.y() > 0;
    return one_side && std::abs(g.T_obj_grasp.translation().x() - mouth_cx) < 0.5 * p.mouth_length_m &&
           std::min(y0, y1) < 0.5 * p.mouth_width_m + 0.004 && std::max(y0, y1) > 0.5 * p.width_m - 0.008;
  };
  size_t collar = 0;
  for (const auto& g : plan.grasps) collar += on_collar(g) && g.quality.force_closure;
  std::printf("wide shoe: %zu grasps, %zu force-closure on the collar\n", plan.grasps.size(), collar);
  EXPECT_GE(collar, 5u);
}
#endif

#if defined(GF_HAVE_SIM) && defined(GF_HAVE_OBJECTS)
TEST(Plan, TopFiftyLiftInSimulation) {
  const TriMesh mesh = MakeYcbBox("potted_meat");
  GraspPlanOptions o = FastOptions();
  o.count = 50;
  o.antipodal_samples = 400;
  const GraspPlanResult plan = PlanGrasps(mesh, Gripper(), o, 0, 2);
  ASSERT_GE(plan.grasps.size(), 50u);
  const GraspFile file = ToGraspFile(plan, "robotiq_2f85", "potted_meat");
  SimObjectOptions so;
  so.mass_kg = YcbBoxMassKg("potted_meat");
  const SimObject object = MakeSimObject(mesh, so);
  const auto trials = SimulateGrasps(object, file.grasps, Gripper(), SimOptions{}, 0, 2);
  size_t ok = 0;
  for (const auto& t : trials) ok += t.success;
  EXPECT_GE(ok, 45u) << ok << " of 50 lifted";
}
#endif

}  // namespace
}  // namespace gf
