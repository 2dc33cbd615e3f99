#include "testing/meshes.h"

#include <cmath>
#include <utility>
#include <vector>

namespace gf::testing {
namespace {

// Appends the 8 corners and 12 triangles of the box [lo, hi].
void AddBox(TriMesh* m, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Index base = m->V.rows();
  m->V.conservativeResize(base + 8, 3);
  for (int i = 0; i < 8; ++i)
    m->V.row(base + i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()), (i & 4 ? hi.z() : lo.z());
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  const Eigen::Index f0 = m->F.rows();
  m->F.conservativeResize(f0 + 12, 3);
  for (int k = 0; k < 6; ++k) {
    m->F.row(f0 + 2 * k) << base + q[k][0], base + q[k][1], base + q[k][2];
    m->F.row(f0 + 2 * k + 1) << base + q[k][0], base + q[k][2], base + q[k][3];
  }
}

}  // namespace

TriMesh MakeBox(const Eigen::Vector3d& size, int divisions) {
  TriMesh m;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  const int n = divisions;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int base = int(V.size());
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[axis] = 0.5 * sign;
          p[u] = -0.5 + double(i) / n;
          p[v] = -0.5 + double(j) / n;
          V.push_back(p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int a = base + i * (n + 1) + j, b = a + (n + 1), c = b + 1, d = a + 1;
          if (sign > 0) {
            F.emplace_back(a, b, c);
            F.emplace_back(a, c, d);
          } else {
            F.emplace_back(a, c, b);
            F.emplace_back(a, d, c);
          }
        }
    }
  // Weld the shared edge vertices so that the mesh is closed.
  std::vector<int> remap(V.size());
  std::vector<Eigen::Vector3d> U;
  for (size_t i = 0; i < V.size(); ++i) {
    int found = -1;
    for (size_t k = 0; k < U.size(); ++k)
      if ((U[k] - V[i]).norm() < 1e-9) found = int(k);
    if (found < 0) {
      found = int(U.size());
      U.push_back(V[i]);
    }
    remap[i] = found;
  }
  m.V.resize(U.size(), 3);
  for (size_t i = 0; i < U.size(); ++i)
    m.V.row(i) = (U[i].cwiseProduct(size) + Eigen::Vector3d(0, 0, 0.5 * size.z())).transpose();
  m.F.resize(F.size(), 3);
  for (size_t f = 0; f < F.size(); ++f) m.F.row(f) << remap[F[f][0]], remap[F[f][1]], remap[F[f][2]];
  if (m.SignedVolume() < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

TriMesh MakeCup(double R, double H, double wall, double bottom, int segments) {
  // Profile from the axis at the bottom, out, up, over the rim, down the inside, back to the axis.
  const std::vector<std::pair<double, double>> profile = {
      {0, 0}, {0.5 * R, 0}, {R, 0}, {R, 0.25 * H}, {R, 0.5 * H}, {R, 0.75 * H}, {R, H}, {R - wall, H},
      {R - wall, 0.75 * H}, {R - wall, 0.5 * H}, {R - wall, 0.25 * H}, {R - wall, bottom},
      {0.5 * (R - wall), bottom}, {0, bottom}};
  std::vector<Eigen::Vector3d> V;
  std::vector<std::vector<int>> ring(profile.size());
  for (size_t p = 0; p < profile.size(); ++p) {
    const auto [r, z] = profile[p];
    if (r == 0) {
      ring[p].assign(segments, int(V.size()));
      V.emplace_back(0, 0, z);
      continue;
    }
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      ring[p].push_back(int(V.size()));
      V.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  std::vector<Eigen::Vector3i> F;
  for (size_t p = 0; p + 1 < profile.size(); ++p)
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      const int a = ring[p][s], b = ring[p][s1], c = ring[p + 1][s1], d = ring[p + 1][s];
      if (a != b) F.emplace_back(a, b, c);
      if (c != d) F.emplace_back(a, c, d);
    }
  TriMesh m;
  m.V.resize(V.size(), 3);
  for (size_t i = 0; i < V.size(); ++i) m.V.row(i) = V[i].transpose();
  m.F.resize(F.size(), 3);
  for (size_t f = 0; f < F.size(); ++f) m.F.row(f) = F[f].transpose();
  if (m.SignedVolume() < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

// An asymmetric object standing on z = 0: a box with a smaller block on one side (an "L").
TriMesh LObjectMesh() {
  TriMesh m;
  AddBox(&m, {-0.04, -0.025, 0}, {0.04, 0.025, 0.12});
  AddBox(&m, {0.04, -0.015, 0}, {0.07, 0.015, 0.05});
  return m;
}

}  // namespace gf::testing
