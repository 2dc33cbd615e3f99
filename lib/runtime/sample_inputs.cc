#include "runtime/sample_inputs.h"

#include <cmath>

#include "core/error.h"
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
    in.T_cam_table = s.T_cam_table_or_formula();
    return in;
  });
}

InferInputs InferInputsFromRawFrame(const fs::path& rgb, const fs::path& depth, const fs::path& mask,
                                    double depth_scale, const PinholeCamera& camera, const CropOptions& crop) {
  if (auto why = camera.Check(); !why.empty()) throw InputError(rgb, "intrinsics: " + why);
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) throw InputError(depth, "depth_scale must be > 0");
  // Read as labels reads a capture's frame, so that the crop is the label's to the bit.
  const CropSource source = ReadCropSource(rgb, depth, mask, camera);
  const TrainingCrop training = MakeTrainingCrop(source, camera, depth_scale, crop, rgb);
  InferInputs in;
  in.image = RgbdImage{source.gray, source.depth, source.mask, depth_scale, camera, rgb.string()};
  NetworkCrop net;
  net.image = RgbdImage{training.gray, training.depth, training.mask, crop.depth_scale, training.view.camera,
                        rgb.string() + " (training crop)"};
  net.R_crop_cam = training.view.R_sample_source;
  in.network_crop = std::move(net);
  try {
    CheckRgbdImage(in.image);
  } catch (const InputError& e) {
    if (e.reason().rfind("empty mask", 0) == 0) throw InputError(mask, e.reason());
    throw;
  }
  return in;
}

}  // namespace gf
