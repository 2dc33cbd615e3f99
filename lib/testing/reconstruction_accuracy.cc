#include "testing/reconstruction_accuracy.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"
#include "core/statistics.h"
#include "fuse/fuse.h"
#include "mesh/mesh.h"

namespace fs = std::filesystem;

namespace gf::testing {

std::vector<double> MaskIoUs(const Capture& c) {
  const fs::path json = c.dir / "capture.json";
  if (!c.extra.contains("truth") || !c.extra["truth"].contains("masks"))
    throw InputError(json, "no truth masks (not a synthetic capture)");
  const auto& truth = c.extra["truth"]["masks"];
  if (truth.size() != c.frames.size()) throw InputError(json, "truth masks and frames differ in count");
  std::vector<double> ious;
  for (size_t i = 0; i < c.frames.size(); ++i) {
    const auto& f = c.frames[i];
    if (f.mask.empty()) throw InputError(json, "frame without mask");
    const auto& cam = c.camera(f.camera).intrinsics;
    const cv::Mat m = ReadMaskImage(c.path_of(f.mask), cam);
    const cv::Mat t = ReadMaskImage(c.path_of(truth[i].get<std::string>()), cam);
    size_t inter = 0, uni = 0;
    for (int v = 0; v < m.rows; ++v)
      for (int u = 0; u < m.cols; ++u) {
        const bool a = m.at<uint8_t>(v, u) != 0, b = t.at<uint8_t>(v, u) != 0;
        inter += a && b;
        uni += a || b;
      }
    ious.push_back(uni == 0 ? 1.0 : static_cast<double>(inter) / static_cast<double>(uni));
  }
  return ious;
}

namespace {
// Surface samples without the underside: what looks down (normal 30 deg or more below horizontal)
// within 3 mm of the lowest point, i.e. the bottom face and the lower half of a bottom fillet. The
// turntable hides the first and the second lies inside the table's depth-noise band, so neither the
// cloud nor the flat base can be held to it.
Eigen::MatrixX3d SidesAndTop(const TriMesh& mesh, size_t count, uint64_t seed) {
  Eigen::MatrixX3d p, n;
  SampleSurface(mesh, count, seed, &p, &n);
  const double z0 = mesh.Bounds().min().z();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    if (!(n(i, 2) < -0.5 && p(i, 2) < z0 + 0.003)) keep.push_back(i);
  Eigen::MatrixX3d out(static_cast<Eigen::Index>(keep.size()), 3);
  for (size_t k = 0; k < keep.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = p.row(keep[k]);
  return out;
}
double Mean(const std::vector<double>& v) {
  return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
}  // namespace

CloudScores ScoreCloud(const OrientedCloud& cloud, const TriMesh& truth, int threads) {
  CloudScores s;
  const std::vector<double> d = DistancesToMesh(truth, cloud.points, threads);
  s.median_m = Quantile(d, 0.5);
  s.p95_m = Quantile(d, 0.95);
  const Eigen::MatrixX3d samples = SidesAndTop(truth, 100000, 11);
  const std::vector<double> back = NearestPointDistances(samples, cloud.points, threads);
  s.coverage = static_cast<double>(std::count_if(back.begin(), back.end(), [](double x) { return x <= 0.003; })) /
               static_cast<double>(std::max<size_t>(1, back.size()));
  return s;
}

MeshScores ScoreMesh(const TriMesh& mesh, const TriMesh& truth, int threads) {
  MeshScores s;
  const MeshTopology t = CheckMeshTopology(mesh, false);
  s.watertight = t.watertight();
  s.manifold = t.manifold;
  const std::vector<double> a = DistancesToMesh(truth, SidesAndTop(mesh, 100000, 12), threads);
  const std::vector<double> b = DistancesToMesh(mesh, SidesAndTop(truth, 100000, 13), threads);
  s.chamfer_m = 0.5 * (Mean(a) + Mean(b));
  const double v_true = truth.SignedVolume();
  s.volume_error = std::abs(mesh.SignedVolume() - v_true) / std::abs(v_true);
  try {
    s.com_error_m = (ComputeMassProperties(mesh, 1000).center_of_mass -
                     ComputeMassProperties(truth, 1000).center_of_mass).norm();
  } catch (const ValueError&) {
    s.com_error_m = std::numeric_limits<double>::infinity();
  }
  return s;
}

}  // namespace gf::testing
