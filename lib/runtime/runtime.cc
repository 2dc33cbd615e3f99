#include "runtime/runtime.h"

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/grasp_frame.h"
#include "core/random.h"
#include "core/transform.h"
#include "runtime/registration.h"

namespace gf {

void InferOptions::Serialize(OptionsVisitor* v) {
  v->VisitEnum("proposal", &proposal, "grasp proposal: gpnet, naive, library, file or gpd (GPD candidates, geometric ranking)",
               kProposalNames);
  v->VisitEnum("refine", &refine, "refinement: none, visible, srnet, library or srnet+orient", kRefineNames);
  v->Visit("srnet_points", &srnet_points, "unit-sphere points through SRNet's mapping MLP", AtLeast(10));
  v->Visit("pregrasp_m", &pregrasp_m, "pre-grasp distance back along the approach axis (m)", AtLeast(0));
  v->Visit("naive_height_m", &naive_height_m, "Naive proposal: height above the table (m)", Finite());
  v->Visit("naive_offset_m", &naive_offset_m, "Naive proposal: uniform offset in the table plane (m)", AtLeast(0));
  v->Visit("library_points", &library_points, "points sampled on the library mesh", AtLeast(10));
  v->VisitEnum("library_pose", &library_pose,
               "library mesh placed by the true pose when known (truth) or always registered (registered)",
               kLibraryPoseNames);
  v->Visit("visible_stride", &visible_stride, "pixel stride of the visible cloud", AtLeast(1));
  v->Visit("srnet_with_visible", &srnet_with_visible, "srnet refinements snap onto the aligned reconstruction together with the visible cloud");
  v->Visit("carve_mask_margin_px", &carve_mask_margin_px,
           "srnet_with_visible: reconstruction points on pixels this far outside the object's mask are dropped (px)", AtLeast(0));
  v->Visit("gpnet_recentre_depth", &gpnet_recentre_depth,
           "GPNet with an absolute depth input: move the object to the training mean depth and the proposal back");
  v->Visit("align", &align, "alignment of object-frame clouds to the visible cloud");
  v->Visit("snap", &snap, "snapping refinement");
  v->Visit("gpd", &gpd, "proposal gpd: GPD's geometric candidate stage");
}

std::string InferOptions::Check() const { return CheckOptionRanges(*this); }

Eigen::MatrixX3d SampleMeshSurface(const TriMesh& mesh, int n, uint64_t seed) {
  return SampleMeshSurfaceWithNormals(mesh, n, seed).points;
}

Eigen::Isometry3d PoseFromLabel12(const Eigen::VectorXf& y, const std::string& source) {
  if (y.size() != 12 || !y.allFinite()) throw NetworkOutputError(source, "the GPNet output is not a finite 12-vector");
  Eigen::Matrix3d R;
  R << y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11];
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R);
  if (!(svd.singularValues()(0) > 1e-6)) throw NetworkOutputError(source, "the GPNet rotation block is degenerate");
  return NearestRigid(R, Eigen::Vector3d(y[0], y[1], y[2]));
}

// Label crops hold no depth outside the mask: without the mask test every reconstruction point beside
// or above the object's silhouette passed as hidden, and a reconstruction a little too large pulled
// grasps off boxes (docs/runtime.md).
Eigen::MatrixX3d HiddenPoints(const Eigen::MatrixX3d& cloud_cam, const RgbdImage& image, double margin_m,
                              int mask_margin_px) {
  cv::Mat near_object = image.mask >= 128;
  if (mask_margin_px > 0)
    cv::dilate(near_object, near_object,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * mask_margin_px + 1, 2 * mask_margin_px + 1)));
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < cloud_cam.rows(); ++i) {
    const Eigen::Vector3d p = cloud_cam.row(i).transpose();
    if (!(p.z() > 0)) continue;
    const auto px = image.camera.Pixel(p);
    if (!px) {
      keep.push_back(i);
      continue;
    }
    if (!near_object.at<uint8_t>(px->y(), px->x())) continue;
    const uint16_t d = image.depth.at<uint16_t>(px->y(), px->x());
    if (d == 0 || p.z() >= d * image.depth_scale - margin_m) keep.push_back(i);
  }
  Eigen::MatrixX3d out(Eigen::Index(keep.size()), 3);
  for (size_t k = 0; k < keep.size(); ++k) out.row(Eigen::Index(k)) = cloud_cam.row(keep[k]);
  return out;
}

namespace {

Eigen::MatrixX3d Transformed(const Eigen::Isometry3d& T, const Eigen::MatrixX3d& p) {
  return ((T.linear() * p.transpose()).colwise() + T.translation()).transpose();
}

class StageTimer {
 public:
  explicit StageTimer(std::vector<std::pair<std::string, double>>* out) : out_(out) {}
  template <class Fn>
  auto operator()(const std::string& name, Fn&& fn) -> decltype(fn()) {
    const auto t0 = std::chrono::steady_clock::now();
    struct Done {
      std::vector<std::pair<std::string, double>>* out;
      std::string name;
      std::chrono::steady_clock::time_point t0;
      ~Done() {
        out->emplace_back(name, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }
    } done{out_, name, t0};
    return fn();
  }

 private:
  std::vector<std::pair<std::string, double>>* out_;
};

}  // namespace

namespace {

// One RunInfer: its inputs, and the clouds its stages share, each computed once when first needed.
class InferRun {
 public:
  InferRun(const InferInputs& in, const InferOptions& o, InferResult* r) : in(in), o(o), time(&r->stage_ms), r_(r) {
    visible = time("visible_cloud", [&] { return VisibleCloud(in.image, o.visible_stride); });
    if (in.T_cam_table) table = TablePrior{*in.T_cam_table};
  }

  // The library mesh sampled (object frame) and placed in the camera: by the true pose when asked for
  // and known, else registered to the visible cloud.
  void NeedLibrary() {
    if (T_cam_obj_library) return;
    if (!in.library_mesh) throw UsageError("proposal/refine 'library' needs the object's mesh (--mesh)");
    library_obj = time("library_sample", [&] { return SampleMeshSurface(*in.library_mesh, o.library_points, in.seed); });
    if (in.T_cam_obj_true && o.library_pose == LibraryPose::kTruth) {
      T_cam_obj_library = *in.T_cam_obj_true;
    } else {
      r_->library_alignment = time("library_align", [&] { return AlignToVisible(library_obj, visible, o.align, table, &in.image); });
      T_cam_obj_library = r_->library_alignment->T_cam_obj;
    }
  }

  // SRNet's reconstruction placed in the camera (registered to the visible cloud when in the object frame).
  const Eigen::MatrixX3d& SrnetCloudCam() {
    if (srnet_cam_) return *srnet_cam_;
    if (!in.srnet) throw UsageError(std::string("refine ") + NameOf(kRefineNames, o.refine) + " needs SRNet weights (--srnet)");
    const auto& c = in.srnet->contract();
    const Eigen::VectorXf theta = time("srnet_encoder", [&] { return in.srnet->Run(NetworkImage()); });
    const Eigen::MatrixX3d sphere = UnitSpherePoints(o.srnet_points, in.seed);
    const Eigen::MatrixX3d recon = time("srnet_mlp", [&] { return EvaluateHof(theta, c.mlp_layers, sphere, c.mlp_activation); });
    if (!recon.allFinite()) throw NetworkOutputError(in.image.source, "the SRNet reconstruction is not finite");
    if (c.output_frame == "cam") {
      srnet_cam_ = in.network_crop ? Transformed(CamFromCrop(), recon) : recon;
    } else {
      r_->srnet_alignment = time("align", [&] { return AlignToVisible(recon, visible, o.align, table, &in.image); });
      srnet_cam_ = Transformed(r_->srnet_alignment->T_cam_obj, recon);
    }
    return *srnet_cam_;
  }

  // The image the networks run on: the training crop of a raw frame, else the input itself.
  const RgbdImage& NetworkImage() const { return in.network_crop ? in.network_crop->image : in.image; }
  // Maps the crop camera's frame into the input image's camera (the identity without a crop).
  Eigen::Isometry3d CamFromCrop() const {
    Eigen::Isometry3d T_cam_crop = Eigen::Isometry3d::Identity();
    if (in.network_crop) T_cam_crop.linear() = in.network_crop->R_crop_cam.transpose();
    return T_cam_crop;
  }

  bool RefinesBySrnet() const { return o.refine == Refine::kSrnet || o.refine == Refine::kSrnetOrient; }

  const InferInputs& in;
  const InferOptions& o;
  StageTimer time;
  Eigen::MatrixX3d visible;  ///< camera frame
  std::optional<TablePrior> table;
  std::optional<Eigen::Isometry3d> T_cam_obj_library;  ///< set by NeedLibrary
  Eigen::MatrixX3d library_obj;                       ///< set by NeedLibrary

 private:
  InferResult* r_;
  std::optional<Eigen::MatrixX3d> srnet_cam_;
};

// InferOptions::gpnet_recentre_depth: `image` with the object's depth shifted by whole depth units so
// that its visible median depth is the contract's absolute depth offset, and the shift (m, along the
// optical axis: what shifting every depth value means). Unset for a contract whose depth input is
// relative already (its input does not change with the shift) or has no depth input: CheckInferWeights
// refuses those before.
struct RecentredDepth {
  RgbdImage image;
  double shift_m = 0;
};
std::optional<RecentredDepth> RecentreDepth(const NetContract& contract, const RgbdImage& image) {
  const auto depth = std::find_if(contract.inputs.begin(), contract.inputs.end(),
                                  [](const NetInputSpec& s) { return s.source == "depth"; });
  if (depth == contract.inputs.end() || depth->depth_reference != "none") return std::nullopt;
  const double median_units = VisibleMedianDepthUnits(image, depth->mask_threshold);
  const long shift_units = std::lround(median_units - depth->offset / image.depth_scale);
  RecentredDepth r{image, double(shift_units) * image.depth_scale};
  r.image.depth = image.depth.clone();
  for (int y = 0; y < image.depth.rows; ++y)
    for (int x = 0; x < image.depth.cols; ++x) {
      uint16_t& d = r.image.depth.at<uint16_t>(y, x);
      if (d > 0 && image.mask.at<uint8_t>(y, x) >= depth->mask_threshold)
        d = uint16_t(std::clamp<long>(long(d) - shift_units, 1, 65535));
    }
  return r;
}

Eigen::Isometry3d ProposeGpnet(InferRun& run) {
  if (!run.in.gpnet) throw UsageError("proposal gpnet needs GPNet weights (--gpnet)");
  const NetContract& contract = run.in.gpnet->contract();
  const RgbdImage& image = run.NetworkImage();
  const std::optional<RecentredDepth> recentred =
      run.o.gpnet_recentre_depth ? RecentreDepth(contract, image) : std::nullopt;
  const RgbdImage& net_image = recentred ? recentred->image : image;
  const Eigen::VectorXf label12 = run.time("gpnet", [&] { return run.in.gpnet->Run(net_image); });
  // The network's grasp is in the camera of the image it saw (the crop's, for a raw frame).
  Eigen::Isometry3d T_crop_grasp = GpnetGraspInCamera(label12, contract.output_frame, image.camera, image.source,
                                                      GpnetTranslationReference(contract, net_image));
  if (recentred) T_crop_grasp.translation().z() += recentred->shift_m;
  return run.in.network_crop ? run.CamFromCrop() * T_crop_grasp : T_crop_grasp;
}

Eigen::Isometry3d ProposeNaive(InferRun& run) {
  if (!run.in.T_cam_table) throw UsageError("proposal naive needs the table (a labels sample or --table)");
  // The paper's Naive + SRNet bases the pose on "the alignment of the SRNet point cloud to the
  // visible point cloud"; Naive alone on the visible cloud.
  const Eigen::MatrixX3d& base_cam = run.RefinesBySrnet() ? run.SrnetCloudCam() : run.visible;
  return run.time("naive", [&] {
    return NaiveProposal(base_cam, *run.in.T_cam_table, run.o.naive_height_m, run.o.naive_offset_m, run.in.seed);
  });
}

Eigen::Isometry3d ProposeGpd(InferRun& run) {
  std::optional<Eigen::Vector3d> up_cam;
  if (run.in.T_cam_table) up_cam = run.in.T_cam_table->linear().col(2);
  return run.time("gpd", [&] { return GpdCandidates(run.visible, run.in.gripper, run.o.gpd, run.in.seed, up_cam); })
      .candidates.front()
      .T_cam_grasp;
}

// The proposal, a grasp in the camera frame.
Eigen::Isometry3d Propose(InferRun& run) {
  const Proposal kind = run.o.proposal;
  if (kind == Proposal::kGpnet) return ProposeGpnet(run);
  if (kind == Proposal::kNaive) return ProposeNaive(run);
  if (kind == Proposal::kGpd) return ProposeGpd(run);
  if (kind == Proposal::kLibrary) {
    if (!run.in.T_obj_exemplar) throw UsageError("proposal library needs the object's exemplar (--exemplar)");
    run.NeedLibrary();
    return *run.T_cam_obj_library * *run.in.T_obj_exemplar;
  }
  if (run.in.file_grasps_cam.empty()) throw UsageError("proposal file needs grasps (--grasps-file)");
  return run.in.file_grasps_cam.front();
}

// The cloud the refinement snaps onto, camera frame.
Eigen::MatrixX3d SnapCloud(InferRun& run) {
  if (run.o.refine == Refine::kVisible) return run.visible;
  if (run.o.refine == Refine::kLibrary) {
    run.NeedLibrary();
    return Transformed(*run.T_cam_obj_library, run.library_obj);
  }
  if (!run.o.srnet_with_visible) return run.SrnetCloudCam();
  // The measured points where the camera saw the object, the reconstruction where it did not.
  const Eigen::MatrixX3d hidden = run.time("carve", [&] {
    return HiddenPoints(run.SrnetCloudCam(), run.in.image, run.o.align.free_space_margin_m, run.o.carve_mask_margin_px);
  });
  Eigen::MatrixX3d cloud_cam(hidden.rows() + run.visible.rows(), 3);
  cloud_cam << hidden, run.visible;
  return cloud_cam;
}

SnapResult Snap(InferRun& run, const Eigen::Isometry3d& T_cam_proposal, const Eigen::MatrixX3d& cloud_cam) {
  const InferOptions& o = run.o;
  if (o.refine == Refine::kSrnetOrient) {
    const Eigen::MatrixX3d normals_cam = run.time("normals", [&] { return EstimateNormals(cloud_cam); });
    return run.time("snap", [&] {
      return SnapGraspOriented(T_cam_proposal, cloud_cam, normals_cam, run.visible, run.in.gripper, o.snap,
                               o.srnet_with_visible, &run.in.image);
    });
  }
  if (run.RefinesBySrnet() && o.srnet_with_visible) {
    // SnapCloud put the reconstruction's hidden points first, the visible cloud after them.
    const Eigen::Index hidden = cloud_cam.rows() - run.visible.rows();
    return run.time("snap", [&] {
      return SnapGraspMeasuredFirst(T_cam_proposal, run.visible, cloud_cam.topRows(hidden), run.in.gripper, o.snap,
                                    &run.in.image);
    });
  }
  // The visible cloud was seen from the camera's origin: its normals face it.
  const std::optional<Eigen::Vector3d> viewpoint_cam =
      o.refine == Refine::kVisible ? std::optional<Eigen::Vector3d>(Eigen::Vector3d::Zero()) : std::nullopt;
  const bool measured = o.refine == Refine::kVisible || run.RefinesBySrnet();  // the cloud holds the image's points
  return run.time("snap", [&] {
    return SnapGrasp(T_cam_proposal, cloud_cam, run.in.gripper, o.snap, viewpoint_cam, measured ? &run.in.image : nullptr);
  });
}

}  // namespace

Eigen::Isometry3d GpnetGraspInCamera(const Eigen::VectorXf& label12, const std::string& output_frame,
                                     const PinholeCamera& camera, const std::string& source,
                                     const Eigen::Vector3d& reference_cam) {
  const Eigen::Isometry3d T_out_grasp = PoseFromLabel12(label12, source);
  Eigen::Isometry3d T_cam_out = Eigen::Isometry3d::Identity();
  if (output_frame == "view") T_cam_out.linear() = ViewRotation(camera).transpose();
  Eigen::Isometry3d T_cam_grasp = T_cam_out * T_out_grasp;
  T_cam_grasp.translation() += reference_cam;
  return T_cam_grasp;
}

Eigen::Vector3d GpnetTranslationReference(const NetContract& contract, const RgbdImage& image) {
  if (contract.translation_reference == "none") return Eigen::Vector3d::Zero();
  const PinholeCamera& c = image.camera;
  const double z = VisibleMedianDepth(image, contract.reference_mask_threshold);
  return z * Eigen::Vector3d(((c.width - 1) / 2.0 - c.cx) / c.fx, ((c.height - 1) / 2.0 - c.cy) / c.fy, 1.0);
}

std::string CheckInferWeights(const InferOptions& o, const OnnxNet* gpnet) {
  if (!gpnet || !o.gpnet_recentre_depth) return {};
  const NetContract& c = gpnet->contract();
  const std::string reference = DepthReference(c);
  if (reference != "none")
    return "gpnet_recentre_depth is for GPNet weights with an absolute depth input, but " + c.contract_file.string() +
           " declares depth_reference \"" + reference +
           "\": its input is relative to the object already (the same at any distance); leave the option off";
  if (std::none_of(c.inputs.begin(), c.inputs.end(), [](const NetInputSpec& s) { return s.source == "depth"; }))
    return "gpnet_recentre_depth needs a depth input, but " + c.contract_file.string() + " has none";
  return {};
}

InferResult RunInfer(const InferInputs& in, const InferOptions& o) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  if (auto why = CheckInferWeights(o, in.gpnet); !why.empty()) throw UsageError(why);
  CheckRgbdImage(in.image);
  if (in.network_crop) CheckRgbdImage(in.network_crop->image);
  InferResult r;
  const auto t_all = std::chrono::steady_clock::now();
  InferRun run(in, o, &r);
  r.T_cam_proposal = Propose(run);
  r.T_cam_grasp = r.T_cam_proposal;
  if (o.refine != Refine::kNone) {
    r.reconstruction_cam = SnapCloud(run);
    r.snap = Snap(run, r.T_cam_proposal, r.reconstruction_cam);
    r.T_cam_grasp = r.snap->T_cam_grasp;
  }
  r.T_cam_pregrasp = r.T_cam_grasp * Eigen::Translation3d(0, 0, -o.pregrasp_m);
  r.stage_ms.emplace_back("total", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_all).count());
  return r;
}

namespace {
nlohmann::json AlignmentJson(const AlignResult& a, AlignInit init, const std::optional<Eigen::Isometry3d>& truth) {
  nlohmann::json j{{"init", NameOf(kAlignInitNames, init)}, {"T_cam_obj", TransformToJson(a.T_cam_obj)}, {"fitness", a.fitness},
                   {"rmse_m", a.rmse_m}, {"visibility_violation", a.violation}, {"candidates", a.candidates},
                   {"seconds", a.seconds}};
  if (truth) {
    j["error_t_m"] = (a.T_cam_obj.translation() - truth->translation()).norm();
    j["error_r_deg"] = RotationAngle(a.T_cam_obj.linear(), truth->linear()) * 180 / M_PI;
  }
  return j;
}
}  // namespace

nlohmann::json InferResult::ToJson(const InferOptions& o, const InferInputs& in) const {
  nlohmann::json j;
  j["T_cam_grasp"] = TransformToJson(T_cam_grasp);
  j["pregrasp"] = {{"distance_m", o.pregrasp_m}, {"T_cam_pregrasp", TransformToJson(T_cam_pregrasp)}};
  if (in.T_robot_cam) {
    j["T_robot_grasp"] = TransformToJson(*in.T_robot_cam * T_cam_grasp);
    j["pregrasp"]["T_robot_pregrasp"] = TransformToJson(*in.T_robot_cam * T_cam_pregrasp);
  }
  j["stages"] = {{"proposal", NameOf(kProposalNames, o.proposal)}, {"refine", NameOf(kRefineNames, o.refine)}, {"align_init", NameOf(kAlignInitNames, o.align.init)}};
  j["proposal"] = {{"kind", NameOf(kProposalNames, o.proposal)}, {"T_cam_grasp", TransformToJson(T_cam_proposal)}};
  if (snap) {
    j["refinement"] = {{"kind", NameOf(kRefineNames, o.refine)}, {"how", snap->how}, {"moved_m", snap->moved_m},
                       {"rotated_deg", snap->rotated_rad * 180 / M_PI}, {"width_m", snap->width_m},
                       {"antipodal", snap->antipodal}, {"cloud_points", reconstruction_cam.rows()}};
  } else {
    j["refinement"] = {{"kind", "none"}};
  }
  if (srnet_alignment) j["icp"]["srnet"] = AlignmentJson(*srnet_alignment, o.align.init, in.T_cam_obj_true);
  if (library_alignment) j["icp"]["library"] = AlignmentJson(*library_alignment, o.align.init, in.T_cam_obj_true);
  if (in.T_cam_grasp_label) {
    const auto& L = *in.T_cam_grasp_label;
    auto err = [&](const Eigen::Isometry3d& T) {
      return nlohmann::json{{"t_m", (T.translation() - L.translation()).norm()},
                            {"r_deg", GraspRotationDistance(T.linear(), L.linear()) * 180 / M_PI}};
    };
    j["error_vs_label"] = {{"proposal", err(T_cam_proposal)}, {"refined", err(T_cam_grasp)}};
  }
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [name, ms] : stage_ms) t[name] = t.contains(name) ? t[name].get<double>() + ms : ms;
  j["time_ms"] = t;
  return j;
}

}  // namespace gf
