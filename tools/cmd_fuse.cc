// graspforge fuse --capture DIR --out cloud.ply: one oriented cloud from a segmented capture.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "fuse/fuse.h"

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto capture = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  app->add_option("--capture", *capture, "segmented capture folder (capture.json with frames[].mask)")->required();
  app->add_option("--out", *out, "output cloud (binary PLY with normals, object frame)")->required();
  const auto infos = DescribeOptions(FuseOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--voxel", "voxel_m", infos);
  AddOptionFlag(app, common, "--truncation", "truncation_m", infos);
  AddOptionFlag(app, common, "--refine-poses", "refine_poses", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    FuseOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const Capture c = ReadCapture(*capture);
    const FuseResult r = FuseCapture(c, opts, common->threads, MakeProgressBar(common->quiet));
    std::filesystem::path dir = std::filesystem::path(*out).parent_path();
    if (dir.empty()) dir = ".";
    // The options first: the cloud is the recipe's file target, so it appears last.
    WriteResolvedOptions(dir, "fuse", OptionsToYaml(opts), *common);
    WriteCloud(*out, r.cloud);
    std::printf("fuse: %zu views (%zu empty), %zu depth readings -> %lld points (%zu outliers removed), grid %dx%dx%d",
                r.views_used, r.views_empty, r.depth_points, static_cast<long long>(r.cloud.size()),
                r.outliers_removed, r.grid.x(), r.grid.y(), r.grid.z());
    if (r.refined)
      std::printf(", ICP residual %.2f -> %.2f mm", r.icp_rmse_before_m * 1000, r.icp_rmse_after_m * 1000);
    std::printf("\n");
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("fuse", "fuse a segmented capture into one oriented point cloud (TSDF)", Setup);
}  // namespace gf::cli
