// graspforge labels: camera-frame GPNet/SRNet training samples of one object, with exact augmentation;
// `labels merge` joins objects into one dataset; `labels check` measures a dataset against the truth.
#include <cstdio>

#include "cli.h"
#include "core/error.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "labels/labels.h"

namespace gf::cli {
namespace {

struct LabelsFlags {
  std::string capture, exemplar, out, mesh, gripper;
  std::string merge_out;
  std::vector<std::string> merge_inputs;
  std::string check_manifest, check_mesh;
  int check_stride = 2;
};

// `labels check`: the figures, and exit 1 when one is outside what exact labels give.
int RunCheck(const LabelsFlags& f, int threads) {
  std::filesystem::path m = f.check_manifest;
  if (std::filesystem::is_directory(m)) m /= "manifest.jsonl";
  if (f.check_stride < 1) throw UsageError("--stride must be >= 1");
  const LabelsCheck r = CheckLabels(m, f.check_mesh, f.check_stride, threads);
  std::printf(
      "labels check: %zu samples (%zu augmented): label error %.3g, surface error median %.3f mm "
      "(p95 %.3f mm, %zu points), tool point %.3g px (%zu samples), mesh vs mask IoU min %.4f, "
      "mesh vs depth median error max %.3f mm, %zu samples over 1.5 mm\n",
      r.samples, r.augmented, r.max_label_error, 1e3 * r.median_surface_error_m, 1e3 * r.p95_surface_error_m,
      r.surface_points, r.max_tool_point_px, r.tool_point_samples, r.min_mask_iou,
      1e3 * r.max_median_depth_error_m, r.failed_samples);
  // The mask IoU is printed, not judged: with segmented masks it measures segmentation (demo dataset:
  // 0.75 .. 0.84 at worst, on edge-on views). Depth against the projected mesh: demo at most 0.82 mm.
  const bool ok = r.max_label_error <= 1e-9 && r.median_surface_error_m <= 0.0015 && r.max_tool_point_px <= 1.0 &&
                  (r.augmented == r.samples || r.tool_point_samples == r.augmented) &&
                  r.max_median_depth_error_m <= 0.0015;
  return ok ? 0 : 1;
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<LabelsFlags>();
  // Not ->required(): `labels merge` and `labels check` take none of them (checked below).
  app->add_option("--capture", f->capture, "capture folder (holding capture.json) [required]");
  app->add_option("--exemplar", f->exemplar, "exemplar.json of the object [required]");
  app->add_option("--out", f->out, "labels folder to write (replaced only when complete) [required]");
  app->add_option("--mesh", f->mesh,
                  "the object's mesh in the object frame (SRNet target, copied beside the manifest); "
                  "default <capture>/../mesh.ply");
  app->add_option("--gripper", f->gripper,
                  "gripper name or YAML file the exemplar was planned for (checked against exemplar.json) "
                  "[default: exemplar.json's]");
  const auto infos = DescribeOptions(LabelsOptions{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--augment", "augment", infos);
  AddOptionFlag(app, common, "--split", "split", infos);
  AddOptionFlag(app, common, "--size", "size", infos);
  AddOptionFlag(app, common, "--mask", "mask", infos);
  DescribeOptionsInHelp(app, infos);

  CLI::App* merge = app->add_subcommand("merge", "join label folders (one object each) into one dataset");
  merge->add_option("--out", f->merge_out, "dataset folder to write")->required();
  merge->add_option("labels", f->merge_inputs, "label folders (or merged datasets)")->required();
  merge->add_option("--threads", common->threads, "worker threads (0 = all cores)");

  CLI::App* check = app->add_subcommand(
      "check", "measure a labels folder or dataset: label algebra, depth on the surface, tool-point pixels");
  check->add_option("manifest", f->check_manifest, "manifest.jsonl or its folder")->required();
  check->add_option("--mesh", f->check_mesh, "true mesh (object frame) instead of the manifest's");
  check->add_option("--stride", f->check_stride, "use every n-th depth pixel")->capture_default_str();
  check->add_option("--threads", common->threads, "worker threads (0 = all cores)");

  return [=]() -> int {
    if (merge->parsed()) {
      std::vector<std::filesystem::path> inputs(f->merge_inputs.begin(), f->merge_inputs.end());
      const MergeResult r = MergeLabels(inputs, f->merge_out, common->threads);
      std::printf("labels merge: %zu objects, %zu samples (train %zu, val %zu, test %zu) -> %s\n",
                  r.objects.size(), r.samples, r.train, r.val, r.test, f->merge_out.c_str());
      return 0;
    }
    if (check->parsed()) return RunCheck(*f, common->threads);
    if (f->capture.empty() || f->exemplar.empty() || f->out.empty())
      throw CLI::ValidationError("labels", "--capture, --exemplar and --out are required");
    LabelsOptions opts;
    ResolveOptions(*common, &opts);
    if (auto why = opts.Check(); !why.empty()) throw UsageError(why);
    if (!f->gripper.empty()) {
      // The labels draw and record the exemplar's own gripper, so the flag can only confirm it.
      const std::string file_gripper = ReadExemplarFile(f->exemplar).gripper;
      const std::string name = AgreeingGripperName(f->gripper, file_gripper, f->exemplar);
      if (file_gripper.empty() && name != GripperModel{}.name)
        throw InputError(f->exemplar, "gripper: names none (labels would use " + GripperModel{}.name +
                                          "); run exemplar with --gripper " + name);
    }
    const LabelsResult r =
        MakeLabels(f->capture, f->exemplar, f->mesh, f->out, opts, common->seed, common->threads,
                   MakeProgressBar(common->quiet), [&](const std::filesystem::path& dir) {
                     WriteResolvedOptions(dir, "labels", OptionsToYaml(opts), *common);
                   });
    std::printf("labels: %s: %zu views, %zu samples (train %zu, val %zu, test %zu), %zu augmentation redraws, "
                "%.1f samples/s -> %s\n",
                r.object.c_str(), r.views, r.samples, r.train, r.val, r.test, r.redraws,
                r.seconds > 0 ? r.samples / r.seconds : 0.0, r.manifest.string().c_str());
    return 0;
  };
}

}  // namespace
GF_REGISTER_COMMAND("labels", "camera-frame training labels (GPNet + SRNet) with exact augmentation", Setup);
}  // namespace gf::cli
