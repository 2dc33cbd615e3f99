#include "testing/bigbird_folder.h"

namespace gf::testing {

Rig BigbirdRgbRig(const Rig& depth_rig) {
  Rig rgb = depth_rig;
  rgb.width = 1280;
  rgb.height = 1024;
  rgb.fx = rgb.fy = 1050;
  rgb.cx = 639.5;
  rgb.cy = 511.5;
  for (double& a : rgb.azimuths_deg) a += 2;
  return rgb;
}

BigbirdFolder WriteBigbirdFolder(const TriMesh& mesh, const Rig& depth_rig, const RenderOptions& options,
                                 const std::filesystem::path& dir, const std::string& name,
                                 const std::string& writer_args, int threads) {
  BigbirdFolder f;
  f.depth_capture = dir / "depth_render";
  f.rgb_capture = dir / "rgb_render";
  f.folder = dir / name;
  RenderCapture(mesh, depth_rig, options, f.depth_capture, 1, threads);
  RenderCapture(mesh, BigbirdRgbRig(depth_rig), options, f.rgb_capture, 1, threads);
  f.writer = RunShell(std::string(GF_SYSTEM_PYTHON3) + " " + GF_SOURCE_DIR + "/scripts/write_bigbird_layout.py" +
                      " --depth-capture " + f.depth_capture.string() + " --rgb-capture " + f.rgb_capture.string() +
                      " --out " + f.folder.string() + " " + writer_args);
  return f;
}

}  // namespace gf::testing
