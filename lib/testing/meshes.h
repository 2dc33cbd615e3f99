// Small closed meshes with known geometry for tests and benchmarks, so that a stage's tests do not
// depend on the objects stage: an axis-aligned box, a revolved cup (closed bottom, open cavity) and an
// asymmetric "L" object.
#pragma once

#include <Eigen/Core>

#include "core/mesh.h"

namespace gf::testing {

/// A closed box of `size` (m; x, y, z) resting on z = 0, centred on the z axis, outward-facing
/// triangles; each face split into a `divisions` x `divisions` grid (1: 8 vertices, 12 triangles).
TriMesh MakeBox(const Eigen::Vector3d& size, int divisions = 1);

/// A cup: outer radius R, height H, wall and bottom thickness (m), revolved with `segments` around z.
TriMesh MakeCup(double R = 0.045, double H = 0.10, double wall = 0.005, double bottom = 0.008,
                int segments = 48);

/// An asymmetric object standing on z = 0: an 8 x 5 x 12 cm box with a 3 x 3 x 5 cm block on its +x side.
TriMesh LObjectMesh();

}  // namespace gf::testing
