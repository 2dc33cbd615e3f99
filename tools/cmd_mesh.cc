// graspforge mesh --cloud cloud.ply --out mesh.ply: a watertight model and its mass properties.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "core/json_io.h"
#include "io/mesh_io.h"
#include "mesh/mesh.h"

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto cloud = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  app->add_option("--cloud", *cloud, "oriented cloud from graspforge fuse (PLY with normals)")->required();
  app->add_option("--out", *out, "output mesh (binary PLY); mesh.json is written beside it")->required();
  const auto infos = DescribeOptions(MeshOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--voxel", "voxel_m", infos);
  AddOptionFlag(app, common, "--faces", "faces", infos);
  AddOptionFlag(app, common, "--mass", "mass_kg", infos);
  AddOptionFlag(app, common, "--density", "density_kg_m3", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    MeshOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const OrientedCloud c = ReadCloud(*cloud);
    const MeshResult r = BuildMesh(c, opts, common->threads, MakeProgressBar(common->quiet), *cloud);
    if (!r.topology.watertight())
      throw WorkError("mesh: the result is not watertight (closed " + std::to_string(r.topology.closed) +
                      ", manifold " + std::to_string(r.topology.manifold) + ", self-intersecting " +
                      std::to_string(r.topology.self_intersecting) + ")");
    const std::filesystem::path out_path(*out);
    std::filesystem::path json_path = out_path;
    json_path.replace_extension(".json");
    SaveMesh(out_path, r.mesh);
    WriteJsonFile(json_path, MeshResultToJson(r));
    std::filesystem::path dir = out_path.parent_path();
    if (dir.empty()) dir = ".";
    WriteResolvedOptions(dir, "mesh", OptionsToYaml(opts), *common);
    std::printf("mesh: %lld faces, %s, volume %.1f cm^3, area %.1f cm^2, mass %.3f kg%s\n",
                static_cast<long long>(r.mesh.num_faces()), "watertight",
                r.mass.volume_m3 * 1e6, r.area_m2 * 1e4, r.mass.mass_kg, r.alpha_wrapped ? " (alpha wrapped)" : "");
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("mesh", "watertight mesh + mass properties from a fused cloud (marching cubes, CGAL repair)", Setup);
}  // namespace gf::cli
