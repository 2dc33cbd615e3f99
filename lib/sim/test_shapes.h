// Small closed meshes for the simulator's tests and benchmark, so they do not depend on the objects
// stage: an axis-aligned box and a revolved cup (closed bottom, open cavity).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <utility>
#include <vector>

#include "core/mesh.h"

namespace gf::sim_test {

/// A box of `size` (x, y, z) resting on z = 0, centred on the z axis; each face split into a grid.
inline TriMesh MakeBox(const Eigen::Vector3d& size, int divisions = 4) {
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

/// A cup: outer radius R, height H, wall and bottom thickness, revolved with `segments` around z.
inline TriMesh MakeCup(double R = 0.045, double H = 0.10, double wall = 0.005, double bottom = 0.008,
                       int segments = 48) {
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

}  // namespace gf::sim_test
