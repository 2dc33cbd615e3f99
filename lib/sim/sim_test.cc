#include "sim/sim.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "sim/test_shapes.h"

namespace gf {
namespace {

GripperModel Gripper() { return LoadGripper(std::string(GF_SOURCE_DIR) + "/configs/grippers/robotiq_2f85.yaml"); }

/// Top-down grasp (approach -z of the world) closing along world x, centred at (x, y, z).
Eigen::Isometry3d TopDown(double x, double y, double z, bool close_along_x = true) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d approach(0, 0, -1);
  const Eigen::Vector3d closing = close_along_x ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 1, 0);
  T.linear().col(0) = closing.cross(approach);
  T.linear().col(1) = closing;
  T.linear().col(2) = approach;
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

TEST(Sim, DefaultOptionsAreValid) {
  EXPECT_EQ(SimOptions{}.Check(), "");
  SimOptions bad;
  bad.object.collision = "mesh";
  EXPECT_NE(bad.Check(), "");
}

TEST(Sim, Explore) {
  const GripperModel g = Gripper();
  SimObjectOptions oo;
  oo.mass_kg = 0.41;
  const Eigen::Vector3d size(0.060, 0.158, 0.210);
  const SimObject box = MakeSimObject(sim_test::MakeBox(size), oo);
  std::printf("collision %s parts %zu convexity %.3f mass %.3f\n", box.collision.c_str(), box.convex_parts.size(),
              box.convexity, box.mass.mass_kg);
  std::vector<GraspRecord> grasps(3);
  grasps[0].T_obj_grasp = TopDown(0, 0, size.z() - 0.025);
  grasps[1].T_obj_grasp = TopDown(0, size.y() / 2 + 0.05, size.z() - 0.025);
  grasps[2].T_obj_grasp = TopDown(0, 0, size.z() - 0.025, false);
  SimOptions so;
  const auto t0 = std::chrono::steady_clock::now();
  const auto res = SimulateGrasps(box, grasps, g, so, 1, 1);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& r : res)
    std::printf("success %d lifted %.4f slip %.4f width %.4f reason %s\n", r.success, r.lifted_m, r.slip_m, r.width_m,
                r.reason.c_str());
  std::printf("%.1f ms for %zu\n", ms, res.size());

  const auto t1 = std::chrono::steady_clock::now();
  const SimObject cup = MakeSimObject(sim_test::MakeCup(), oo);
  const double ms1 = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  std::printf("cup: collision %s parts %zu convexity %.3f faces %ld  %.1f ms\n", cup.collision.c_str(),
              cup.convex_parts.size(), cup.convexity, long(cup.mesh.num_faces()), ms1);
  std::vector<GraspRecord> cg(2);
  cg[0].T_obj_grasp = TopDown(0.045 - 0.0025, 0, 0.1 - 0.015);
  cg[1].T_obj_grasp = TopDown(0, 0, 0.1 - 0.015);
  const auto t2 = std::chrono::steady_clock::now();
  const auto cres = SimulateGrasps(cup, cg, g, so, 1, 1);
  const double ms2 = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t2).count();
  for (const auto& r : cres)
    std::printf("success %d lifted %.4f slip %.4f width %.4f reason %s\n", r.success, r.lifted_m, r.slip_m, r.width_m,
                r.reason.c_str());
  std::printf("%.1f ms for %zu\n", ms2, cres.size());
}

}  // namespace
}  // namespace gf
