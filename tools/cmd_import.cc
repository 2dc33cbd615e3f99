// `graspforge import bigbird`: one BigBIRD / YCB berkeley_rgbd object folder into the capture layout
// (lib/interop/bigbird.h); `import bop`: one object of a BOP scene, a pose per frame
// (lib/interop/bop.h). docs/formats.md.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "interop/bigbird.h"
#include "interop/bop.h"

namespace gf::cli {
namespace {

struct ImportFlags {
  std::string in, out;
  BigbirdImportOptions bigbird;
  BopImportOptions bop;
  bool no_filter = false;
};

int RunBop(const ImportFlags& f, const CommonFlags& common) {
  const BopImportSummary s = ImportBop(f.in, f.out, f.bop, common.threads, MakeProgressBar(common.quiet));
  std::printf("import bop: %zu of %zu images show object %d, %zu cameras, %zu symmetries, table %s (%.0f%% of "
              "the background), %.0f frames/s -> %s\n",
              s.frames, s.images, f.bop.object, s.cameras, s.symmetries, s.table_fitted ? "fitted" : "not found",
              100 * s.table_inliers, s.seconds > 0 ? s.frames / s.seconds : 0.0, f.out.c_str());
  if (s.depth_clipped)
    std::printf("import bop: %zu depth readings beyond 16 bits at the finest depth_scale dropped\n", s.depth_clipped);
  return 0;
}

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
  bb->add_option("--rgb-decode-scale", f->bigbird.rgb_decode_scale,
                 "decode the RGB JPEGs at 1/n size for the colour (1, 2, 4, 8; the masks stay full size)")
      ->capture_default_str();
  AddCommonFlags(bb, common);
  CLI::App* bop = app->add_subcommand("bop", "one object of a BOP scene as a capture with a pose per frame");
  bop->add_option("--in", f->in, "the dataset folder (models/models_info.json, <split>/<scene>/...)")->required();
  bop->add_option("--split", f->bop.split, "split folder (test, val, train_pbr, ...)")->capture_default_str();
  bop->add_option("--scene", f->bop.scene, "scene id (folder <split>/{scene:06d})")->required();
  bop->add_option("--object", f->bop.object, "obj_id of the object (its first instance in each image)")->required();
  bop->add_option("--out", f->out, "capture folder to write (replaced only when complete)")->required();
  bop->add_flag("--no-table", [f](int64_t) { f->bop.fit_table = false; },
                "do not fit the support plane (T_table_obj stays the identity; segment then needs none)");
  bop->add_option("--table-inlier-m", f->bop.table_inlier_m, "RANSAC inlier distance of the support-plane fit (m)")
      ->capture_default_str();
  AddCommonFlags(bop, common);
  return [=]() -> int {
    if (bop->parsed()) return RunBop(*f, *common);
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
GF_REGISTER_COMMAND("import", "read other datasets' captures into the capture layout (bigbird, bop)", Setup);
}  // namespace gf::cli
