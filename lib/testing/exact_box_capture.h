// A small analytic turntable capture of a box (exact depth, masks and truth mesh), for the tests and
// the benchmark of lib/labels: it needs no renderer, so labels can be checked against known truth.
// The truth mesh is MakeBox(spec.size_m) (testing/meshes.h).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "io/grasp_file.h"

namespace gf::testing {

struct SyntheticCaptureSpec {
  std::string object = "box";
  Eigen::Vector3d size_m{0.06, 0.16, 0.21};  ///< box extents; it rests on z = 0 centred on the axis
  std::vector<double> elevations_deg{15, 40, 65};  ///< one camera each, looking at the box centre
  double distance_m = 0.6;
  int steps = 24;  ///< turntable steps over 360 deg
  int width = 320, height = 240;
  double fx = 300;
  /// The cameras look at the box centre plus this (table frame, m): nonzero puts the box off the
  /// optical axis, as a robot's camera sees it.
  Eigen::Vector3d look_at_offset_m = Eigen::Vector3d::Zero();
};

/// A top-down exemplar across the box's thin (x) side, 15 mm below its top, its tool point moved by
/// `offset_xy_m` in the top face (tests use an off-axis point so that errors do not cancel).
ExemplarFile SyntheticBoxExemplar(const SyntheticCaptureSpec& spec,
                                  const Eigen::Vector2d& offset_xy_m = Eigen::Vector2d::Zero());

/// Writes `<dir>/capture.json`, rgb/, depth/, mask/ and truth/{mask/,mesh.ply}. The object is
/// textured with a 1 cm checker so that image warps can be checked.
void WriteSyntheticCapture(const std::filesystem::path& dir, const SyntheticCaptureSpec& spec);

}  // namespace gf::testing
