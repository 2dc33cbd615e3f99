// `graspforge render`: a synthetic turntable capture of a mesh (DESIGN.md capture layout + truth/).
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "render/render.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto mesh = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  app->add_option("--mesh", *mesh, "mesh file (any format assimp reads; soups and open meshes are fine)")
      ->required();
  app->add_option("--out", *out, "capture folder to write (capture.json, rgb/, depth/, truth/)")->required();
  const auto infos = DescribeOptions(RenderOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--rig", "rig", infos);
  AddOptionFlag(app, common, "--scale", "mesh.scale", infos);
  AddOptionFlag(app, common, "--up", "mesh.up", infos);
  AddOptionFlag(app, common, "--steps", "steps", infos);
  AddOptionFlag(app, common, "--place", "place", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    RenderOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    if (opts.object.empty()) opts.object = fs::path(*mesh).stem().string();
    const Rig rig = LoadRig(FindRigFile(opts.rig));
    MeshLoadReport report;
    const TriMesh mesh_obj = LoadMesh(*mesh, opts.mesh, &report);
    const RenderResult r =
        RenderCapture(mesh_obj, rig, opts, *out, common->seed, common->threads, MakeProgressBar(common->quiet),
                      [&](const fs::path& dir) { WriteResolvedOptions(dir, "render", OptionsToYaml(opts), *common); });
    std::printf("render: %zu frames of %zu triangles in %.2f s (%.1f frames/s), %.1f%% pixels with depth, "
                "%.1f%% object -> %s\n",
                r.frames, r.triangles, r.seconds, r.frames / r.seconds, 100 * r.valid_depth_fraction,
                100 * r.object_pixel_fraction, r.capture_dir.string().c_str());
    return 0;
  };
}

}  // namespace

GF_REGISTER_COMMAND("render", "synthetic RGB-D turntable capture of a mesh (D435-like rig, with truth)", Setup);

}  // namespace gf::cli
