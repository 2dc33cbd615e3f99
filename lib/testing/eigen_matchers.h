// gMock matchers with tolerances for Eigen types, so that tests compare poses in one line and a
// failure says by how much: EXPECT_THAT(T_cam_obj, IsNearTransform(T_true, 0.001, 1e-3)).
#pragma once

#include <gmock/gmock.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/transform.h"

namespace gf::testing {

/// Matches a rigid transform whose translation lies within `tol_t` (m, Euclidean) of `expected`'s and
/// whose rotation lies within `tol_r` (rad, the angle of R_expectedᵀ·R) of `expected`'s.
MATCHER_P3(IsNearTransform, expected, tol_t, tol_r,
           "is within " + ::testing::PrintToString(tol_t) + " m and " + ::testing::PrintToString(tol_r) +
               " rad of the expected transform") {
  const Eigen::Isometry3d& T = arg;
  const Eigen::Isometry3d& E = expected;
  const double dt = (T.translation() - E.translation()).norm();
  const double dr = RotationAngle(T.linear(), E.linear());
  *result_listener << "translation off by " << dt << " m, rotation by " << dr << " rad";
  return dt <= tol_t && dr <= tol_r;
}

}  // namespace gf::testing
