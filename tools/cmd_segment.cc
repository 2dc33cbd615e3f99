// graspforge segment --capture DIR: object masks for every frame of a turntable capture.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "segment/segment.h"

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto capture = std::make_shared<std::string>();
  app->add_option("--capture", *capture, "capture folder (holding capture.json); masks go to <capture>/mask/")
      ->required();
  const auto infos = DescribeOptions(SegmentOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--margin", "margin_m", infos);
  AddOptionFlag(app, common, "--radius", "workspace_radius_m", infos);
  AddOptionFlag(app, common, "--height", "workspace_height_m", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    SegmentOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const SegmentResult r = SegmentCapture(*capture, opts, common->threads, MakeProgressBar(common->quiet));
    for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    const std::filesystem::path dir =
        std::filesystem::is_directory(*capture) ? std::filesystem::path(*capture)
                                                : std::filesystem::path(*capture).parent_path();
    WriteResolvedOptions(dir, "segment", OptionsToYaml(opts), *common);
    std::printf("segment: %zu frames, %zu empty, table plane confirmed in %zu (max correction %.1f mm, %.2f deg), "
                "mean object %.0f px\n",
                r.frames, r.empty_frames, r.fitted_planes, r.max_plane_correction_m * 1000, r.max_plane_tilt_deg,
                r.mean_object_px);
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("segment", "object masks of a turntable capture (table plane RANSAC + working volume)", Setup);
}  // namespace gf::cli
