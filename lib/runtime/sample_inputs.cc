#include "runtime/sample_inputs.h"

#include <cmath>

#include "core/json_io.h"
#include "core/transform.h"

namespace fs = std::filesystem;

namespace gf {

InferInputs InferInputsFromSample(const LabelSample& s, const fs::path& manifest) {
  return WithJsonErrors(manifest, [&] {
    RequireImages(s);
    InferInputs in;
    in.image = LoadRgbdImage(s.path_of(s.gray), s.path_of(s.depth), s.path_of(s.mask), *s.depth_scale, *s.intrinsics);
    in.image.source = manifest.string() + ":" + s.id;
    in.T_cam_obj_true = s.T_cam_obj;
    in.T_cam_grasp_label = s.T_cam_grasp;
    // The rig: T_cam_obj = T_cam_table * Rz(turntable) (T_table_obj is the identity for labels).
    in.T_cam_table = s.T_cam_obj * RotZ(-s.turntable_or_zero() * M_PI / 180);
    return in;
  });
}

}  // namespace gf
