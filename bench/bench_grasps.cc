// Grasp planning benchmarks (lib/grasps): candidate evaluation rate on one core on a 25k-triangle
// mesh, and the time to 200 distinct force-closure grasps on a box on 2 cores.
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "bench.h"
#include "grasps/grasps.h"

namespace gf::bench {
namespace {

// A closed can (radius r, height h) with `around` x `along` quads on the side and fan caps.
TriMesh Can(double r, double h, int around, int along) {
  TriMesh m;
  const int nv = around * (along + 1) + 2;
  m.V.resize(nv, 3);
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * M_PI * i / around;
      m.V.row(j * around + i) << r * std::cos(a), r * std::sin(a), h * j / along;
    }
  const int bottom = nv - 2, top = nv - 1;
  m.V.row(bottom) << 0, 0, 0;
  m.V.row(top) << 0, 0, h;
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      const int a = j * around + i, b = j * around + (i + 1) % around, c = a + around, d = b + around;
      f.push_back({a, b, d});
      f.push_back({a, d, c});
    }
  for (int i = 0; i < around; ++i) {
    f.push_back({bottom, (i + 1) % around, i});
    f.push_back({top, along * around + i, along * around + (i + 1) % around});
  }
  m.F.resize(f.size(), 3);
  for (size_t k = 0; k < f.size(); ++k) m.F.row(k) = f[k].transpose();
  return m;
}

// A closed box on z = 0 with each face gridded at about `cell` (m).
TriMesh GridBox(const Eigen::Vector3d& size, double cell) {
  TriMesh m;
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  for (int axis = 0; axis < 3; ++axis)
    for (int sgn : {-1, 1}) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      const int nu = std::max(1, int(std::ceil(size[u] / cell))), nw = std::max(1, int(std::ceil(size[w] / cell)));
      const int base = int(v.size());
      for (int j = 0; j <= nw; ++j)
        for (int i = 0; i <= nu; ++i) {
          Eigen::Vector3d p;
          p[axis] = 0.5 * sgn * size[axis];
          p[u] = size[u] * (double(i) / nu - 0.5);
          p[w] = size[w] * (double(j) / nw - 0.5);
          p.z() += 0.5 * size.z();
          v.push_back(p);
        }
      for (int j = 0; j < nw; ++j)
        for (int i = 0; i < nu; ++i) {
          const int a = base + j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
          if (sgn > 0) {
            f.push_back({a, b, d});
            f.push_back({a, d, c});
          } else {
            f.push_back({a, d, b});
            f.push_back({a, c, d});
          }
        }
    }
  m.V.resize(v.size(), 3);
  for (size_t i = 0; i < v.size(); ++i) m.V.row(i) = v[i].transpose();
  m.F.resize(f.size(), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(i) = f[i].transpose();
  return m;
}

bool Run(const BenchContext& c) {
  bool ok = true;
  GripperModel gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  {
    const TriMesh can = c.quick ? Can(0.03, 0.10, 64, 24) : Can(0.03, 0.10, 128, 96);
    GraspPlanOptions o;
    o.count = 50;
    if (c.quick) {
      o.antipodal_samples = 100;
      o.anneal.starts = 2;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const GraspPlanResult plan = PlanGrasps(can, gripper, o, 0, 1);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    ReportFigure("can mesh triangles", double(can.num_faces()), "faces");
    ReportFigure("candidates evaluated (1 thread)", double(plan.candidates), "poses");
    ReportFigure("candidates per CPU second (shared machine)", plan.candidates / cpu, "1/s");
    ok &= ReportFigure("candidates per second, 1 core", plan.candidates / s, "1/s", ">=", 2000);
  }
  {
    const TriMesh box = GridBox({0.06, 0.10, 0.15}, 0.004);
    GraspPlanOptions o;
    o.count = c.quick ? 50 : 200;
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const GraspPlanResult plan = PlanGrasps(box, gripper, o, 0, 2);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    ReportFigure("candidates evaluated (2 threads)", double(plan.candidates), "poses");
    ReportFigure("CPU seconds / 2 (shared machine)", cpu / 2, "s");
    size_t fc = 0;
    for (const auto& g : plan.grasps) fc += g.quality.force_closure ? 1 : 0;
    ReportFigure("box mesh triangles", double(box.num_faces()), "faces");
    ok &= ReportFigure("distinct force-closure grasps on the box", double(fc), "grasps", ">=", double(o.count));
    ok &= ReportFigure(std::string("seconds to ") + std::to_string(o.count) + " grasps, 2 threads", s, "s", "<=", 5.0);
  }
  return ok;
}

}  // namespace
GF_REGISTER_BENCH("grasps", "grasp candidates per second, distinct force-closure grasps on a box", Run);
}  // namespace gf::bench
