// Ferrari-Canny epsilon and the grasp wrench space volume (GraspIt's two metrics) from qhull.
#include "grasps/wrench.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <limits>
#include <cmath>
#include <cstdio>
#include <mutex>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace gf {
namespace {

// qhull reports precision problems on its error stream; they are handled here (retry with joggle),
// so its text goes nowhere.
FILE* NullStream() {
  static FILE* f = std::fopen("/dev/null", "w");
  return f;
}

bool RunHull(const std::vector<double>& points, int n, const char* flags, double* epsilon, double* volume) {
  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, NullStream());
  std::vector<double> copy = points;  // qhull may scale its input
  const int exitcode = qh_new_qhull(qh, 6, n, copy.data(), False, const_cast<char*>(flags), nullptr,
                                    NullStream());
  bool ok = exitcode == 0;
  if (ok) {
    double min_dist = std::numeric_limits<double>::infinity();
    facetT* facet;
    FORALLfacets {
      // Outward normal n, hyperplane n.x + offset = 0: the origin's distance inside is -offset.
      min_dist = std::min(min_dist, -facet->offset);
    }
    if (volume) {
      qh_getarea(qh, qh->facet_list);
      *volume = qh->totvol;
    }
    *epsilon = std::max(0.0, min_dist);
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  return ok;
}

}  // namespace

bool ConvexHull3(const Eigen::MatrixX3d& V, std::vector<Eigen::Vector4d>* planes, std::vector<Eigen::Vector3d>* vertices) {
  planes->clear();
  vertices->clear();
  if (V.rows() < 4) return false;
  std::vector<double> pts(3 * V.rows());
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) pts[3 * i + k] = V(i, k);
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, NullStream());
  const int exitcode = qh_new_qhull(qh, 3, int(V.rows()), pts.data(), False, const_cast<char*>("qhull Qt"), nullptr,
                                    NullStream());
  if (exitcode == 0) {
    facetT* facet;
    FORALLfacets {
      planes->emplace_back(facet->normal[0], facet->normal[1], facet->normal[2], facet->offset);
    }
    vertexT* vertex;
    FORALLvertices {
      vertices->emplace_back(vertex->point[0], vertex->point[1], vertex->point[2]);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  return exitcode == 0 && !planes->empty();
}

WrenchQuality EvaluateWrenches(const std::vector<Wrench>& wrenches, bool with_volume) {
  WrenchQuality q;
  const int n = static_cast<int>(wrenches.size());
  if (n < 7) return q;
  Eigen::Matrix<double, 6, Eigen::Dynamic> G(6, n);
  for (int i = 0; i < n; ++i) G.col(i) = wrenches[i];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(G);
  const auto& s = svd.singularValues();
  q.rank = 0;
  for (int i = 0; i < s.size(); ++i)
    if (s(i) > 1e-9 * std::max(1.0, s(0))) ++q.rank;
  // A rank-deficient wrench set spans no 6-D volume: no force closure, and qhull would fail on it.
  if (q.rank < 6) return q;
  std::vector<double> pts(6 * n);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 6; ++k) pts[6 * i + k] = G(k, i);
  double eps = 0, vol = 0;
  double* volume = with_volume ? &vol : nullptr;
  if (!RunHull(pts, n, "qhull Q0 Qt", &eps, volume) && !RunHull(pts, n, "qhull QJ", &eps, volume)) return q;
  q.epsilon = eps;
  q.volume = vol;
  q.force_closure = eps > 1e-9;
  return q;
}

std::vector<Wrench> SoftFingerWrenches(const Eigen::Vector3d& p, const Eigen::Vector3d& inward_normal,
                                       const Eigen::Vector3d& center, double radius_m, double mu,
                                       int cone_edges, double torsion_m) {
  std::vector<Wrench> w;
  const Eigen::Vector3d n = inward_normal.normalized();
  Eigen::Vector3d t1 = n.unitOrthogonal();
  Eigen::Vector3d t2 = n.cross(t1);
  const Eigen::Vector3d r = p - center;
  const double inv_r = 1.0 / radius_m;
  for (int j = 0; j < cone_edges; ++j) {
    const double a = 2.0 * M_PI * j / cone_edges;
    const Eigen::Vector3d f = n + mu * (std::cos(a) * t1 + std::sin(a) * t2);
    Wrench x;
    x << f, r.cross(f) * inv_r;
    w.push_back(x);
  }
  // Soft finger: the contact patch also resists spin about the normal, up to torsion_m * mu * f_n.
  for (double sgn : {-1.0, 1.0}) {
    Wrench x;
    x << n, (r.cross(n) + sgn * torsion_m * mu * n) * inv_r;
    w.push_back(x);
  }
  return w;
}

}  // namespace gf
