// Accuracy figures of segment / fuse / mesh against a synthetic capture's truth (truth/ masks and
// mesh), shared by the reconstruction test (tests/) and `graspforge bench fuse`.
#pragma once

#include <vector>

#include "core/mesh.h"
#include "core/statistics.h"
#include "io/cloud_io.h"
#include "io/capture.h"

namespace gf::testing {

/// IoU of each frame's mask against the truth mask listed in capture.json's "truth"."masks".
/// @throws InputError when the capture has no masks or no truth masks.
std::vector<double> MaskIoUs(const Capture& capture);

struct CloudScores {
  double median_m = 0;    ///< cloud points' distance to the true surface
  double p95_m = 0;
  double coverage = 0;    ///< fraction of the true surface (underside excluded, see reconstruction_accuracy.cc) within 3 mm of the cloud
};
CloudScores ScoreCloud(const OrientedCloud& cloud, const TriMesh& truth, int threads = 0);

struct MeshScores {
  double chamfer_m = 0;        ///< symmetric mean distance, undersides excluded
  double volume_error = 0;     ///< |V - V_true| / V_true
  double com_error_m = 0;      ///< centre of mass distance (uniform density)
  bool watertight = false;
  bool manifold = false;
};
MeshScores ScoreMesh(const TriMesh& mesh, const TriMesh& truth, int threads = 0);

/// The tests' name for gf::Quantile (core/statistics.h): the sample of rank floor(q * n).
inline double Percentile(std::vector<double> values, double q) { return Quantile(std::move(values), q); }

}  // namespace gf::testing
