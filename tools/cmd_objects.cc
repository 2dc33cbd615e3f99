// `graspforge objects`: procedural object meshes from a spec file, one <name>.ply + <name>.json each.
#include <atomic>
#include <cstdio>
#include <mutex>

#include "cli.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "io/mesh_io.h"
#include "objects/objects.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto out = std::make_shared<std::string>();
  app->add_option("--out", *out, "output folder (<name>.ply and <name>.json per object)")->required();
  const auto infos = DescribeOptions(ObjectsOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--spec", "spec", infos);
  auto only = std::make_shared<std::vector<std::string>>();
  app->add_option("--only", *only, "only these spec names (comma-separated or repeated)")->delimiter(',');
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    ObjectsOptions opts;
    ResolveOptions(*common, &opts);
    if (!only->empty()) opts.only = *only;
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const fs::path spec_file = FindObjectSpecFile(opts.spec);
    std::vector<ObjectSpec> specs = LoadObjectSpecs(spec_file);
    if (!opts.only.empty()) {
      std::vector<ObjectSpec> kept;
      for (const auto& name : opts.only) {
        auto it = std::find_if(specs.begin(), specs.end(), [&](const ObjectSpec& s) { return s.name == name; });
        if (it == specs.end()) throw UsageError("--only: no object '" + name + "' in " + spec_file.string());
        kept.push_back(*it);
      }
      specs = kept;
    }
    struct Item {
      const ObjectSpec* spec;
      int index;
    };
    std::vector<Item> items;
    for (const auto& s : specs)
      for (int i = 0; i < s.count; ++i) items.push_back({&s, i});
    const fs::path out_dir(*out);
    fs::create_directories(out_dir);
    auto progress = MakeProgressBar(common->quiet);
    std::atomic<size_t> done{0};
    std::atomic<size_t> faces{0};
    ParallelFor(items.size(), common->threads, [&](size_t k) {
      GeneratedObject o;
      try {
        o = MakeObject(*items[k].spec, common->seed, items[k].index);
      } catch (const ValueError& e) {
        throw InputError(spec_file, items[k].spec->name + ": " + e.what());
      }
      const MeshCheck check = CheckMesh(o.mesh);
      if (!check.closed || !check.oriented || check.volume_m3 <= 0)
        throw WorkError(o.name + ": generated mesh is not watertight (" + std::to_string(check.boundary_edges) +
                        " boundary, " + std::to_string(check.non_manifold_edges) + " non-manifold edges)");
      SaveMesh(out_dir / (o.name + ".ply"), o.mesh);
      nlohmann::json j;
      j["name"] = o.name;
      j["family"] = o.family;
      j["category"] = o.category;
      j["mass_kg"] = o.mass_kg;
      j["size_m"] = {o.size_m.x(), o.size_m.y(), o.size_m.z()};
      j["volume_m3"] = o.volume_m3;
      j["parameters"] = o.parameters;
      j["mesh"] = o.name + ".ply";
      j["faces"] = o.mesh.num_faces();
      j["watertight"] = true;
      WriteJsonFile(out_dir / (o.name + ".json"), j);
      faces += o.mesh.num_faces();
      Report(progress, ++done, items.size(), "objects");
    });
    WriteResolvedOptions(out_dir, "objects", OptionsToYaml(opts), *common);
    std::printf("objects: %zu meshes (%zu triangles) from %s in %s\n", items.size(), faces.load(),
                spec_file.string().c_str(), out_dir.string().c_str());
    return 0;
  };
}

}  // namespace

GF_REGISTER_COMMAND("objects", "procedural watertight object meshes (YCB boxes, boxes, cans, mugs, shoes)", Setup);

}  // namespace gf::cli
