#include "core/mesh_topology.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace gf {

EdgeTopology CountEdges(const TriMesh& mesh) {
  EdgeTopology t;
  const Eigen::Index nf = mesh.num_faces(), nv = mesh.num_vertices();
  auto key = [](int a, int b) { return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b); };
  std::unordered_map<uint64_t, int> undirected, directed;
  undirected.reserve(static_cast<size_t>(3 * nf));
  directed.reserve(static_cast<size_t>(3 * nf));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      if (a == b || a < 0 || b < 0 || a >= nv || b >= nv) t.directed_once = false;
      if (++directed[key(a, b)] > 1) t.directed_once = false;
      ++undirected[key(std::min(a, b), std::max(a, b))];
    }
  t.edges = undirected.size();
  for (const auto& [e, n] : undirected) {
    if (n == 1) ++t.boundary_edges;
    if (n > 2) ++t.non_manifold_edges;
  }
  return t;
}

size_t CountComponents(const TriMesh& mesh) {
  const Eigen::Index nf = mesh.num_faces(), nv = mesh.num_vertices();
  std::vector<int> parent(static_cast<size_t>(nv));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<size_t>(x)] != x)
      x = parent[static_cast<size_t>(x)] = parent[static_cast<size_t>(parent[static_cast<size_t>(x)])];
    return x;
  };
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 1; k < 3; ++k) {
      const int a = find(mesh.F(f, 0)), b = find(mesh.F(f, k));
      if (a != b) parent[static_cast<size_t>(a)] = b;
    }
  std::vector<char> root(static_cast<size_t>(nv), 0);
  for (Eigen::Index f = 0; f < nf; ++f) root[static_cast<size_t>(find(mesh.F(f, 0)))] = 1;
  return static_cast<size_t>(std::count(root.begin(), root.end(), 1));
}

}  // namespace gf
