// graspforge evaluate: proposals x refinements over a labels manifest, errors against the labels.
#include <cstdio>

#include "cli.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "evaluate/evaluate.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto labels = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  auto gpnet = std::make_shared<std::string>(), srnet = std::make_shared<std::string>();
  auto mesh = std::make_shared<std::string>(), exemplar = std::make_shared<std::string>();
  auto gripper = std::make_shared<std::string>("robotiq_2f85");
  app->add_option("--labels", *labels, "labels folder or manifest.jsonl")->required();
  app->add_option("--out", *out, "output folder (report.json, report.md, table3.png)")->required();
  app->add_option("--gpnet", *gpnet, "GPNet contract (gpnet.json)");
  app->add_option("--srnet", *srnet, "SRNet contract (srnet.json)");
  app->add_option("--mesh", *mesh, "the object's mesh (library proposal/refinement)");
  app->add_option("--exemplar", *exemplar, "exemplar.json (library proposal)");
  app->add_option("--gripper", *gripper, "gripper name or YAML file")->capture_default_str();
  const auto infos = DescribeOptions(EvaluateOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--split", "split", infos);
  AddOptionFlag(app, common, "--max-samples", "max_samples", infos);
  AddOptionFlag(app, common, "--max-per-object", "max_per_object", infos);
  AddOptionFlag(app, common, "--mass", "sim.object.mass_kg", infos);
  DescribeOptionsInHelp(app, infos);
  return [=]() -> int {
    EvaluateOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    fs::path manifest = *labels;
    if (fs::is_directory(manifest))
      manifest = fs::exists(manifest / "manifest.jsonl") ? manifest / "manifest.jsonl" : manifest / "labels/manifest.jsonl";
    InferInputs shared;
    shared.seed = common->seed;
    shared.gripper = LoadGripper(FindGripperFile(*gripper));
    std::unique_ptr<OnnxNet> g, s;
    if (!gpnet->empty()) g = std::make_unique<OnnxNet>(*gpnet);
    if (!srnet->empty()) s = std::make_unique<OnnxNet>(*srnet);
    shared.gpnet = g.get();
    shared.srnet = s.get();
    TriMesh m;
    if (!mesh->empty()) {
      m = LoadMesh(*mesh);
      shared.library_mesh = &m;
    }
    if (!exemplar->empty()) shared.T_obj_exemplar = ReadExemplarFile(*exemplar).grasp.T_obj_grasp;
    const EvaluateResult r = EvaluateManifest(manifest, shared, opts, MakeProgressBar(common->quiet), common->threads,
                                              fs::path(*out) / "report.json");
    StagingDir staging(*out);
    WriteJsonFile(staging.path() / "report.json", r.report);
    WriteFileAtomic(staging.path() / "report.md", r.markdown);
    if (!r.chart_png.empty()) WriteFileAtomic(staging.path() / "table3.png", r.chart_png);
    WriteResolvedOptions(staging.path(), "evaluate", OptionsToYaml(opts), *common);
    staging.Commit();
    std::printf("evaluate: %d samples x %zu proposals x %zu refinements -> %s/report.md\n", r.samples,
                opts.proposals.size(), opts.refines.size(), out->c_str());
    for (const auto& [key, v] : r.report["summary"].items())
      if (v.contains("physics"))
        std::printf("  %-28s median t error %6.1f mm, grasp success %5.1f%%\n", key.c_str(),
                    v.value("median_t_err_m", 0.0) * 1000, 100 * v["physics"].value("success_rate", 0.0));
    return 0;
  };
}

}  // namespace

GF_REGISTER_COMMAND("evaluate", "compare proposals x refinements on a labels manifest (errors, times, grasp success in physics)", Setup);

}  // namespace gf::cli
