// Synthetic turntable views with known truth, for the runtime's tests and benchmarks: a mesh seen by a
// 640x480 camera 0.5 m from the turntable axis, rendered by z-buffering a dense surface sample, with a
// table disc behind it (depth readings outside the mask) and Gaussian depth noise, in millimetres.
#pragma once

#include <Eigen/Geometry>

#include "core/mesh.h"
#include "runtime/weights.h"

namespace gf::testing {

struct SyntheticView {
  RgbdImage image;
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cam_table = Eigen::Isometry3d::Identity();
  double visible_fraction = 0;  ///< fraction of `dense_obj` points seen
};

/// The view from elevation `elevation_deg` at turntable angle `turntable_deg` of the surface sampled
/// densely by `dense_obj` (object frame, e.g. SampleMeshSurface(mesh, 150000, seed)).
SyntheticView RenderSyntheticView(const TriMesh& mesh, const Eigen::MatrixX3d& dense_obj, double elevation_deg,
                                  double turntable_deg, double noise_m, uint64_t seed);

}  // namespace gf::testing
