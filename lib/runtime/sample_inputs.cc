#include "runtime/sample_inputs.h"

#include <cmath>
#include <cstdio>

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

namespace {
std::string CropText(const CropOptions& c) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "size %d, crop_margin %g, depth_scale %g, depth_discontinuity_m %g", c.size, c.margin,
                c.depth_scale, c.depth_discontinuity_m);
  return buf;
}
}  // namespace

CropOptions RawFrameCrop(const NetContract* gpnet, const NetContract* srnet, std::optional<int> size,
                         std::optional<double> margin, std::vector<std::string>* notes) {
  const NetContract* declared = nullptr;
  for (const NetContract* c : {gpnet, srnet}) {
    if (!c || !c->crop) continue;
    if (declared) {
      CropOptions a = *declared->crop, b = *c->crop;
      if (size) a.size = b.size = *size;
      if (margin) a.margin = b.margin = *margin;
      if (a.size != b.size || a.margin != b.margin || a.depth_scale != b.depth_scale ||
          a.depth_discontinuity_m != b.depth_discontinuity_m)
        throw UsageError("the networks were trained on different label crops (" + declared->contract_file.string() +
                         ": " + CropText(*declared->crop) + "; " + c->contract_file.string() + ": " +
                         CropText(*c->crop) + "), and --raw makes one crop for both");
      continue;
    }
    declared = c;
  }
  CropOptions crop = declared ? *declared->crop : CropOptions{};
  if (size) {
    if (declared && *size != crop.size)
      notes->push_back("--crop-size " + std::to_string(*size) + " overrides the size " + std::to_string(crop.size) +
                       " of the label crop " + declared->contract_file.string() + " was trained on");
    crop.size = *size;
  }
  if (margin) {
    if (declared && *margin != crop.margin) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "--crop-margin %g overrides the crop_margin %g", *margin, crop.margin);
      notes->push_back(std::string(buf) + " of the label crop " + declared->contract_file.string() + " was trained on");
    }
    crop.margin = *margin;
  }
  return crop;
}

}  // namespace gf
