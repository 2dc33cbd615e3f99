// graspforge infer: the paper's online system on one segmented RGB-D image: a labels sample, an image
// given as the networks take it (a crop, or a frame whose principal point is centred), or a raw camera
// frame (--raw) whose training crop infer builds as labels does.
#include <cstdio>
#include <fstream>
#include <optional>
#include <opencv2/core.hpp>

#include "cli.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/transform.h"
#include "io/crop.h"  // CropOptions
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "with_mesh_load.h"
#include "io/manifest.h"
#include "runtime/runtime.h"
#include "runtime/sample_inputs.h"  // InferInputsFromSample, InferInputsFromRawFrame

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

struct InferFlags {
  std::string labels, sample, gray, depth, mask, intrinsics, out;
  double depth_scale = 0.001;
  std::string gpnet, srnet, mesh, exemplar, grasps_file, table, robot_cam, gripper = "robotiq_2f85";
  bool raw = false;  ///< the image is a raw camera frame: the networks get the labels' training crop of it
  // With --raw: the label crop's size and margin when given (else the contracts', else the labels
  // defaults); the values outside their flags' ranges say "not given".
  int crop_size = 0;
  double crop_margin = -1;
};

Eigen::Isometry3d ReadTransformFile(const fs::path& file, const std::string& key) {
  const auto j = ReadJsonFile(file);
  return WithJsonErrors(file, [&] { return TransformFromJson(j.is_array() ? j : j.at(key)); });
}

// The sample `id` of `<labels>/manifest.jsonl` (labels may be the folder or the file).
LabelSample FindSample(const fs::path& labels, const std::string& id, fs::path* manifest) {
  *manifest = fs::is_directory(labels) ? labels / "manifest.jsonl" : labels;
  if (fs::is_directory(labels) && !fs::exists(*manifest) && fs::exists(labels / "labels/manifest.jsonl"))
    *manifest = labels / "labels/manifest.jsonl";
  for (auto& s : ReadLabelManifest(*manifest))
    if (s.id == id) return s;
  throw InputError(*manifest, "no sample with id '" + id + "'");
}

void AddInferFlags(CLI::App* app, InferFlags* f) {
  app->add_option("--labels", f->labels, "labels folder or manifest.jsonl (with --sample)");
  app->add_option("--sample", f->sample, "sample id in the manifest");
  app->add_option("--gray", f->gray, "gray (or colour) 8-bit PNG, instead of --labels");
  app->add_option("--depth", f->depth, "16-bit depth PNG");
  app->add_option("--mask", f->mask, "8-bit mask PNG (255 = object)");
  app->add_option("--intrinsics", f->intrinsics, "JSON {fx,fy,cx,cy,width,height} (or with an 'intrinsics' key)");
  app->add_option("--depth-scale", f->depth_scale, "metres per depth unit (with --depth)")->capture_default_str();
  app->add_flag("--raw", f->raw,
                "the image is a raw camera frame (a robot's, or a capture's rgb/depth/mask): GPNet and SRNet "
                "get the crop labels would make of it (the label crop the contracts declare, or --crop-size, "
                "--crop-margin), the geometry the frame itself; grasps are in the frame's camera");
  app->add_option("--crop-size", f->crop_size,
                  "with --raw: the labels' size (px), overriding the contracts' crop (default: theirs, else 224)")
      ->check(CLI::Range(16, 4096));
  app->add_option("--crop-margin", f->crop_margin,
                  "with --raw: the labels' crop_margin, overriding the contracts' crop (default: theirs, else 0.3)")
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--gpnet", f->gpnet, "GPNet contract (weights/gpnet.json)");
  app->add_option("--srnet", f->srnet, "SRNet contract (weights/srnet.json)");
  app->add_option("--mesh", f->mesh, "the object's mesh, object frame (library proposal/refinement)");
  app->add_option("--exemplar", f->exemplar, "exemplar.json of the object (library proposal)");
  app->add_option("--grasps-file", f->grasps_file,
                  "proposal file: JSON {\"grasps\":[{\"T_cam_grasp\":4x4},...]} (first grasp used)");
  app->add_option("--table", f->table, "JSON with T_cam_table (table prior, naive proposal)");
  app->add_option("--robot-cam", f->robot_cam, "JSON with T_robot_cam (adds T_robot_grasp)");
  app->add_option("--gripper", f->gripper, "gripper name or YAML file")->capture_default_str();
  app->add_option("--out", f->out, "output grasp.json")->required();
}

// What the command holds for RunInfer's borrowed pointers.
struct InferResources {
  std::unique_ptr<OnnxNet> gpnet, srnet;
  TriMesh mesh;
};

// The crop --raw makes: the contracts' label crop unless a flag overrides it (said on stderr).
CropOptions RawCrop(const InferFlags& f, const InferResources& res) {
  std::vector<std::string> notes;
  const std::optional<int> size = f.crop_size > 0 ? std::optional<int>(f.crop_size) : std::nullopt;
  const std::optional<double> margin = f.crop_margin >= 0 ? std::optional<double>(f.crop_margin) : std::nullopt;
  const CropOptions crop = RawFrameCrop(res.gpnet ? &res.gpnet->contract() : nullptr,
                                        res.srnet ? &res.srnet->contract() : nullptr, size, margin, &notes);
  for (const auto& n : notes) std::fprintf(stderr, "infer: %s\n", n.c_str());
  return crop;
}

// The image and what is known about it: a labels sample (image, table, true pose, label), or the PNGs
// and intrinsics given one by one.
InferInputs ReadImageInputs(const InferFlags& f, const InferResources& res) {
  if (!f.labels.empty()) {
    if (f.sample.empty()) throw UsageError("--labels needs --sample ID");
    if (f.raw) throw UsageError("--raw is for a camera frame (--gray, --depth, --mask, --intrinsics): labels samples are crops already");
    fs::path manifest;
    const LabelSample sample = FindSample(f.labels, f.sample, &manifest);
    return InferInputsFromSample(sample, manifest);
  }
  if (f.gray.empty() || f.depth.empty() || f.mask.empty() || f.intrinsics.empty())
    throw UsageError("give --labels DIR --sample ID, or --gray, --depth, --mask and --intrinsics");
  const auto j = ReadJsonFile(f.intrinsics);
  const PinholeCamera cam = WithJsonErrors(f.intrinsics, [&] { return CameraFromJson(j.contains("intrinsics") ? j.at("intrinsics") : j); });
  if (f.raw) return InferInputsFromRawFrame(f.gray, f.depth, f.mask, f.depth_scale, cam, RawCrop(f, res));
  InferInputs in;
  in.image = LoadRgbdImage(f.gray, f.depth, f.mask, f.depth_scale, cam);
  return in;
}

std::vector<Eigen::Isometry3d> ReadProposalGrasps(const fs::path& file) {
  const auto j = ReadJsonFile(file);
  std::vector<Eigen::Isometry3d> grasps_cam;
  WithJsonErrors(file, [&] {
    for (const auto& g : j.at("grasps")) grasps_cam.push_back(TransformFromJson(g.at("T_cam_grasp")));
    return 0;
  });
  if (grasps_cam.empty()) throw InputError(file, "no grasps");
  return grasps_cam;
}

// The networks, loaded first: their contracts say which crop a raw frame needs.
void LoadNetworks(const InferFlags& f, InferResources* res) {
  if (!f.gpnet.empty()) res->gpnet = std::make_unique<OnnxNet>(f.gpnet);
  if (!f.srnet.empty()) res->srnet = std::make_unique<OnnxNet>(f.srnet);
}

// The optional inputs given by flags, added to `in`; `res` keeps what `in` points to.
void AddFlagInputs(const InferFlags& f, const MeshLoadOptions& mesh_load, InferInputs* in, InferResources* res) {
  if (!f.table.empty()) in->T_cam_table = ReadTransformFile(f.table, "T_cam_table");
  if (!f.robot_cam.empty()) in->T_robot_cam = ReadTransformFile(f.robot_cam, "T_robot_cam");
  in->gpnet = res->gpnet.get();
  in->srnet = res->srnet.get();
  if (!f.mesh.empty()) {
    res->mesh = LoadMesh(f.mesh, mesh_load);
    in->library_mesh = &res->mesh;
  }
  if (!f.exemplar.empty()) in->T_obj_exemplar = ReadExemplarFile(f.exemplar).grasp.T_obj_grasp;
  if (!f.grasps_file.empty()) in->file_grasps_cam = ReadProposalGrasps(f.grasps_file);
}

void PrintSummary(const InferOptions& opts, const InferResult& r, const fs::path& out) {
  double total = 0;
  for (const auto& [name, ms] : r.stage_ms)
    if (name == "total") total = ms;
  std::printf("infer: %s + %s, grasp at (%.3f, %.3f, %.3f) m in the camera, moved %.1f mm, %.0f ms -> %s\n",
              NameOf(kProposalNames, opts.proposal), NameOf(kRefineNames, opts.refine), r.T_cam_grasp.translation().x(),
              r.T_cam_grasp.translation().y(), r.T_cam_grasp.translation().z(),
              r.snap ? r.snap->moved_m * 1000 : 0.0, total, out.string().c_str());
}

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto f = std::make_shared<InferFlags>();
  AddInferFlags(app, f.get());
  const auto infos = DescribeOptions(WithMeshLoad<InferOptions>{});
  AddCommonFlags(app, common);
  AddOptionFlag(app, common, "--mesh-scale", "mesh.scale", infos);
  AddOptionFlag(app, common, "--mesh-up", "mesh.up", infos);
  AddOptionFlag(app, common, "--proposal", "proposal", infos);
  AddOptionFlag(app, common, "--refine", "refine", infos);
  AddOptionFlag(app, common, "--align", "align.init", infos);
  DescribeOptionsInHelp(app, infos);
  return [f, common]() -> int {
    WithMeshLoad<InferOptions> resolved;
    ResolveOptions(*common, &resolved);
    if (common->threads > 0) cv::setNumThreads(common->threads);  // OpenCV DNN's worker threads
    if (auto why = resolved.Check(); !why.empty()) throw UsageError(why);
    const InferOptions& opts = resolved.stage;
    const GripperModel gripper = LoadGripper(FindGripperFile(f->gripper));
    InferResources resources;
    LoadNetworks(*f, &resources);
    InferInputs in = ReadImageInputs(*f, resources);
    in.seed = common->seed;
    in.gripper = gripper;
    AddFlagInputs(*f, resolved.mesh, &in, &resources);
    const InferResult r = RunInfer(in, opts);
    const fs::path out(f->out);
    WriteJsonFile(out, r.ToJson(opts, in));
    WriteResolvedOptions(out.parent_path().empty() ? fs::path(".") : out.parent_path(), "infer", OptionsToYaml(resolved), *common);
    PrintSummary(opts, r, out);
    return 0;
  };
}

}  // namespace

GF_REGISTER_COMMAND("infer", "run GPNet/SRNet (ONNX), alignment and snapping on one segmented RGB-D image", Setup);

}  // namespace gf::cli
