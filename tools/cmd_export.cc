// `graspforge export acronym`: grasps.json + sim.json + the mesh into one ACRONYM grasp file (HDF5),
// the layout ACRONYM's tools and Contact-GraspNet read (lib/interop/acronym.h, docs/formats.md).
#include <chrono>
#include <cstdio>
#include <sstream>

#include "cli.h"
#include "core/error.h"
#include "interop/acronym.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct ExportFlags {
  std::string grasps, sim, mesh, out;
  AcronymExportOptions acronym;
};

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<ExportFlags>();
  app->require_subcommand(1);
  CLI::App* acronym = app->add_subcommand("acronym", "grasps and their physics outcome as an ACRONYM grasp file (HDF5)");
  acronym->add_option("--grasps", f->grasps, "grasps.json (or the grasps a sim.json was run on)")->required();
  acronym->add_option("--sim", f->sim, "sim.json of those grasps, one result per grasp in order")->required();
  acronym->add_option("--mesh", f->mesh, "the object's mesh as sim loaded it")->required();
  acronym->add_option("--out", f->out, "output .h5 file")->required();
  acronym->add_option("--scale", f->acronym.scale, "the mesh's coordinate scale, as given to sim (object/scale)")
      ->capture_default_str();
  acronym->add_option("--up", f->acronym.up, "the mesh's up axis, as given to sim: z or y")->capture_default_str();
  acronym->add_option("--base-offset-m", f->acronym.base_offset_m,
                      "hand base to pads' centre along the approach axis (m) [default: the gripper's published "
                      "value; 0.1034 for franka_panda]");
  acronym->add_option("--object-file", f->acronym.object_file,
                      "object/file as written (the mesh path below ACRONYM's mesh root) [default: --mesh]");
  AddCommonFlags(acronym, common);
  return [=]() -> int {
    if (auto why = f->acronym.Check(); !why.empty()) throw UsageError(why);
    const auto t0 = std::chrono::steady_clock::now();
    const AcronymExportSummary s = ExportAcronym(f->grasps, f->sim, f->mesh, f->out, f->acronym);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const fs::path out(f->out);
    std::ostringstream yaml;
    yaml << "format: acronym\nbase_offset_m: " << s.base_offset_m << "\nscale: " << f->acronym.scale
         << "\nup: " << f->acronym.up << "\nobject_file: \"" << f->acronym.object_file << "\"\n";
    WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "export", yaml.str(), *common);
    std::printf("export acronym: %zu grasps (%zu lift) for gripper %s, base %.4f m behind the pads, %.3f s -> %s\n",
                s.grasps, s.successes, s.gripper_type.c_str(), s.base_offset_m, seconds, f->out.c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("export", "write graspforge results in other tools' formats (acronym)", Setup);
}  // namespace gf::cli
