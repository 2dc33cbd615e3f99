// A BigBIRD / YCB berkeley_rgbd object folder with known truth, for the importer's tests and benchmark:
// a mesh rendered twice on one turntable, by the depth cameras of `rig` and by RGB cameras like
// BigBIRD's (1280x1024, 2 deg further round the axis, so a different camera), then written in BigBIRD's
// layout by scripts/write_bigbird_layout.py (Debian's h5py and PIL).
#pragma once

#include <filesystem>
#include <string>

#include "core/mesh.h"
#include "render/render.h"
#include "testing/run_graspforge.h"

namespace gf::testing {

struct BigbirdFolder {
  std::filesystem::path depth_capture;  ///< the depth cameras' render (truth: poses, depth, masks)
  std::filesystem::path rgb_capture;    ///< the RGB cameras' render
  std::filesystem::path folder;         ///< the BigBIRD object folder
  CliResult writer;                     ///< write_bigbird_layout.py's exit code and output
};

/// BigBIRD's RGB cameras for a depth rig: 1280x1024, f = 1050 px, each 2 deg further round the axis.
Rig BigbirdRgbRig(const Rig& depth_rig);

/// Renders `mesh` (noise as `options`) under `dir`/depth_render and `dir`/rgb_render and writes
/// `dir`/`name`. `writer_args`: further arguments of the script (--sensors, --depth-scales, --board).
BigbirdFolder WriteBigbirdFolder(const TriMesh& mesh, const Rig& depth_rig, const RenderOptions& options,
                                 const std::filesystem::path& dir, const std::string& name,
                                 const std::string& writer_args = "", int threads = 2);

}  // namespace gf::testing
