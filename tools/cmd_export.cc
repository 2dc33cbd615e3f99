// `graspforge export acronym`: grasps.json + sim.json + the mesh into one ACRONYM grasp file (HDF5),
// the layout ACRONYM's tools and Contact-GraspNet read (lib/interop/acronym.h, docs/formats.md);
// `export bop`: a labels folder as one BOP scene (lib/interop/bop.h).
#include <chrono>
#include <cstdio>
#include <sstream>

#include "cli.h"
#include "core/error.h"
#include "interop/acronym.h"
#include "interop/bop.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct ExportFlags {
  std::string grasps, sim, mesh, out, labels;
  BopExportOptions bop;
};

int RunBop(const ExportFlags& f, const CommonFlags& common) {
  const BopExportSummary s = ExportBop(f.labels, f.out, f.bop, MakeProgressBar(common.quiet));
  std::printf("export bop: %zu images (%zu cameras) of object %d as %s/%06d, %.3f s -> %s\n", s.images, s.cameras,
              f.bop.object, f.bop.split.c_str(), f.bop.scene, s.seconds, f.out.c_str());
  return 0;
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<ExportFlags>();
  app->require_subcommand(1);
  CLI::App* acronym = app->add_subcommand("acronym", "grasps and their physics outcome as an ACRONYM grasp file (HDF5)");
  acronym->add_option("--grasps", f->grasps, "grasps.json (or the grasps a sim.json was run on)")->required();
  acronym->add_option("--sim", f->sim, "sim.json of those grasps, one result per grasp in order")->required();
  acronym->add_option("--mesh", f->mesh, "the object's mesh as sim loaded it")->required();
  acronym->add_option("--out", f->out, "output .h5 file")->required();
  // Flags for the options, as sim takes them (--scale, --up); the rest by --set (see --help).
  const auto infos = DescribeOptions(AcronymExportOptions{});
  AddCommonFlags(acronym, common);
  AddOptionFlag(acronym, common, "--scale", "mesh.scale", infos);
  AddOptionFlag(acronym, common, "--up", "mesh.up", infos);
  AddOptionFlag(acronym, common, "--base-offset-m", "base_offset_m", infos);
  AddOptionFlag(acronym, common, "--object-file", "object_file", infos);
  DescribeOptionsInHelp(acronym, infos);
  CLI::App* bop = app->add_subcommand("bop", "a labels folder as one BOP scene (scene_camera/scene_gt, depth, masks)");
  bop->add_option("--labels", f->labels, "labels folder (manifest.jsonl, images/, mesh.ply)")->required();
  bop->add_option("--out", f->out, "BOP dataset folder to write (replaced only when complete)")->required();
  bop->add_option("--split", f->bop.split, "split folder written")->capture_default_str();
  bop->add_option("--scene", f->bop.scene, "scene id written")->capture_default_str();
  bop->add_option("--object", f->bop.object, "obj_id the object gets")->capture_default_str();
  AddCommonFlags(bop, common);
  return [=]() -> int {
    if (bop->parsed()) return RunBop(*f, *common);
    AcronymExportOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    const auto t0 = std::chrono::steady_clock::now();
    const AcronymExportSummary s = ExportAcronym(f->grasps, f->sim, f->mesh, f->out, opts);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const fs::path out(f->out);
    WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "export", OptionsToYaml(opts),
                         *common);
    std::printf("export acronym: %zu grasps (%zu lift) for gripper %s, base %.4f m behind the pads, %.3f s -> %s\n",
                s.grasps, s.successes, s.gripper_type.c_str(), s.base_offset_m, seconds, f->out.c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("export", "write graspforge results in other tools' formats (acronym, bop)", Setup);
}  // namespace gf::cli
