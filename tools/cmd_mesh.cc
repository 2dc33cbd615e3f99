// graspforge mesh --cloud cloud.ply --out mesh.ply: a watertight model and its mass properties.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "core/json_io.h"
#include "io/mesh_io.h"
#include "mesh/mesh.h"

namespace gf::cli {
namespace {

// The object's name travels capture -> mesh.json -> grasps.json -> exemplar -> labels: the capture that
// was fused lies beside the cloud in the one-folder-per-object layout (O/capture/, O/cloud.ply).
std::string ObjectOfCloud(const std::filesystem::path& cloud) {
  const std::filesystem::path capture_json = cloud.parent_path() / "capture" / "capture.json";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(capture_json, ec)) return "";
  const nlohmann::json j = ReadJsonFile(capture_json);
  return j.is_object() && j.contains("object") && j["object"].is_string() ? j["object"].get<std::string>() : "";
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto cloud = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto object = std::make_shared<std::string>();
  app->add_option("--cloud", *cloud, "oriented cloud from graspforge fuse (PLY with normals)")->required();
  app->add_option("--out", *out, "output mesh (binary PLY); mesh.json is written beside it")->required();
  app->add_option("--object", *object,
                  "object name recorded in mesh.json (default: the `object` of capture/capture.json beside the "
                  "cloud, if any)");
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
    std::filesystem::path dir = out_path.parent_path();
    if (dir.empty()) dir = ".";
    // mesh.json and the options first: mesh.ply is the recipe's file target, so it appears last and a
    // killed run never leaves a fresh mesh.ply beside a missing or stale mesh.json.
    nlohmann::json mesh_json = MeshResultToJson(r);
    const std::string name = !object->empty() ? *object : ObjectOfCloud(*cloud);
    if (!name.empty()) mesh_json["object"] = name;
    WriteJsonFile(json_path, mesh_json);
    WriteResolvedOptions(dir, "mesh", OptionsToYaml(opts), *common);
    SaveMesh(out_path, r.mesh);
    std::printf("mesh: %lld faces, %s, volume %.1f cm^3, area %.1f cm^2, mass %.3f kg%s\n",
                static_cast<long long>(r.mesh.num_faces()), "watertight",
                r.mass.volume_m3 * 1e6, r.area_m2 * 1e4, r.mass.mass_kg, r.alpha_wrapped ? " (alpha wrapped)" : "");
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("mesh", "watertight mesh + mass properties from a fused cloud (marching cubes, CGAL repair)", Setup);
}  // namespace gf::cli
