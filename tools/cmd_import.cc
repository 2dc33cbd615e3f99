// `graspforge import bigbird`: one BigBIRD / YCB berkeley_rgbd object folder into the capture layout
// (lib/interop/bigbird.h, docs/formats.md).
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "interop/bigbird.h"

namespace gf::cli {
namespace {

struct ImportFlags {
  std::string in, out;
  BigbirdImportOptions bigbird;
  bool no_filter = false;
};

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<ImportFlags>();
  app->require_subcommand(1);
  CLI::App* bb = app->add_subcommand("bigbird", "a BigBIRD / YCB berkeley_rgbd object folder as a capture");
  bb->add_option("--in", f->in, "the object folder (calibration.h5, NP<i>_<a>.h5/.jpg, masks/, poses/)")->required();
  bb->add_option("--out", f->out, "capture folder to write (replaced only when complete)")->required();
  bb->add_option("--cameras", f->bigbird.cameras, "sensors, e.g. NP1 NP3 [default: all with depth files]")
      ->delimiter(',');
  bb->add_option("--angles", f->bigbird.angles, "turntable angles (deg, as in the file names) [default: all]")
      ->delimiter(',');
  bb->add_option("--depth-scale-factor", f->bigbird.depth_scale_factor,
                 "metres per raw unit and NPi_ir_depth_scale (YCB's script: 1e-4)")
      ->capture_default_str();
  bb->add_flag("--ignore-depth-scale-key", f->bigbird.ignore_depth_scale_key,
               "treat NPi_ir_depth_scale as 1 (raw/1000 or raw/10000 loaders, with --depth-scale-factor)");
  bb->add_option("--depth-bias-key", f->bigbird.depth_bias_key,
                 "calibration key subtracted from raw depth when present, {i} the sensor number "
                 "(NP{i}_ir_depth_bias or NP{i}_depth_bias) [default: none, as the official scripts]");
  bb->add_option("--discontinuity-raw", f->bigbird.discontinuity_raw,
                 "YCB's depth-discontinuity filter threshold in raw units (0 = off)")
      ->capture_default_str();
  bb->add_option("--discontinuity-window", f->bigbird.discontinuity_window, "that filter's window")
      ->capture_default_str();
  bb->add_option("--mask-fill-window", f->bigbird.fill_window,
                 "masks at pixels without depth: the square whose nearest and farthest readings must both land "
                 "on the RGB mask (0 = none)")
      ->capture_default_str();
  AddCommonFlags(bb, common);
  return [=]() -> int {
    const BigbirdImportSummary s = ImportBigbird(f->in, f->out, f->bigbird, common->threads);
    std::string cams;
    for (const auto& c : s.cameras) cams += (cams.empty() ? "" : ",") + c;
    std::printf("import bigbird: %zu frames (%s x %zu angles), axis misfit %.3f mm / %.3f deg, %.0f frames/s -> %s\n",
                s.frames, cams.c_str(), s.angles, 1e3 * s.axis_misfit_m, s.axis_misfit_deg,
                s.seconds > 0 ? s.frames / s.seconds : 0.0, f->out.c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("import", "read other datasets' captures into the capture layout (bigbird)", Setup);
}  // namespace gf::cli
