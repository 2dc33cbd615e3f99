// The paper's online system on one segmented RGB-D image, each part swappable: a proposal (GPNet,
// the Naive baseline, the library exemplar, or a grasp from a file), a reconstruction (SRNet, or the
// library mesh), alignment of object-frame clouds to the visible cloud, and refinement by snapping.
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/options.h"
#include "gripper/gripper.h"
#include "runtime/align.h"
#include "runtime/gpd.h"
#include "runtime/refine.h"
#include "runtime/weights.h"

namespace gf {

/// The proposals and refinements a system combines; their names are also the rows of evaluate's table.
enum class Proposal { kGpnet, kNaive, kLibrary, kFile, kGpd };
inline constexpr EnumNames<Proposal, 5> kProposalNames{{{Proposal::kGpnet, "gpnet"},
                                                       {Proposal::kNaive, "naive"},
                                                       {Proposal::kLibrary, "library"},
                                                       {Proposal::kFile, "file"},
                                                       {Proposal::kGpd, "gpd"}}};
enum class Refine { kNone, kVisible, kSrnet, kLibrary, kSrnetOrient };
inline constexpr EnumNames<Refine, 5> kRefineNames{{{Refine::kNone, "none"},
                                                   {Refine::kVisible, "visible"},
                                                   {Refine::kSrnet, "srnet"},
                                                   {Refine::kLibrary, "library"},
                                                   {Refine::kSrnetOrient, "srnet+orient"}}};
/// How the library mesh is placed (InferOptions::library_pose).
enum class LibraryPose { kRegistered, kTruth };
inline constexpr EnumNames<LibraryPose, 2> kLibraryPoseNames{
    {{LibraryPose::kRegistered, "registered"}, {LibraryPose::kTruth, "truth"}}};

struct InferOptions {
  /// gpnet | naive | library | file | gpd (GPD's geometric candidate stage on the visible cloud, the
  /// best-ranked hand: "GPD candidates, geometric ranking"; its learned classifier is not available)
  Proposal proposal = Proposal::kGpnet;
  Refine refine = Refine::kSrnet;
  int srnet_points = 2048;         ///< unit-sphere points fed to the HOF mapping MLP, >= 10
  double pregrasp_m = 0.20;        ///< pre-grasp distance back along the approach axis (m), >= 0
  double naive_height_m = 0.20;    ///< Naive proposal height above the table (m)
  double naive_offset_m = 0.02;    ///< Naive proposal uniform offset in the table plane (m), >= 0
  int library_points = 4096;       ///< points sampled on the library mesh, >= 10
  /// How the library mesh is placed: "registered" (registered to the visible cloud, as on a robot, and
  /// as the paper estimates the pose "based on the available point cloud") or "truth" (the true pose
  /// when the input has it, else registered: an oracle, labelled so in evaluate's reports).
  LibraryPose library_pose = LibraryPose::kRegistered;
  int visible_stride = 1;          ///< pixel stride of the visible cloud, >= 1
  /// srnet and srnet+orient snap onto the aligned reconstruction together with the visible cloud: the
  /// measured surface where the camera saw the object, the reconstruction only where it did not (the
  /// paper snaps onto the reconstruction alone: false).
  bool srnet_with_visible = true;
  /// srnet_with_visible: a reconstruction point on a pixel more than this outside the object's mask lies
  /// where the camera saw no object and is dropped; the margin allows for a mask's error at its edge
  /// (px), >= 0.
  int carve_mask_margin_px = 2;
  /// GPNet weights whose depth input is absolute (depth_reference "none" or no key in the contract):
  /// shift the object's depth so that its visible median depth is the training set's mean (the input's
  /// offset), and the proposal back by the same shift along the optical axis: as if the camera stood at
  /// the training distance (docs/weights.md, Camera distance). Off: the input as it is, as trained. With
  /// a relative contract (depth_reference "visible_median") it is a usage error (CheckInferWeights).
  bool gpnet_recentre_depth = false;
  AlignOptions align;
  SnapOptions snap;
  GpdOptions gpd;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// What the networks see of a raw camera frame: the labels' training crop of it (io/crop.h), a camera
/// turned by R_crop_cam about the same optical centre (the identity for the unaugmented crop).
struct NetworkCrop {
  RgbdImage image;
  Eigen::Matrix3d R_crop_cam = Eigen::Matrix3d::Identity();
};

struct InferInputs {
  RgbdImage image;  ///< what the geometry (visible cloud, alignment, refinement) works on
  /// Set for a raw camera frame (infer --raw): GPNet and SRNet run on this crop of `image` and their
  /// outputs are mapped back into `image`'s camera; unset, they run on `image` itself (a label crop).
  std::optional<NetworkCrop> network_crop;
  const OnnxNet* gpnet = nullptr;  ///< needed for proposal gpnet
  const OnnxNet* srnet = nullptr;  ///< needed for refine srnet / srnet+orient
  GripperModel gripper;
  std::optional<Eigen::Isometry3d> T_cam_table;     ///< the table (rig calibration); enables the table prior
  std::optional<Eigen::Isometry3d> T_cam_obj_true;  ///< the true pose, when known (labels samples)
  std::optional<Eigen::Isometry3d> T_cam_grasp_label;  ///< the label, when known: errors are reported
  std::optional<Eigen::Isometry3d> T_robot_cam;
  const TriMesh* library_mesh = nullptr;              ///< the object's mesh (object frame)
  std::optional<Eigen::Isometry3d> T_obj_exemplar;    ///< the object's exemplar grasp
  std::vector<Eigen::Isometry3d> file_grasps_cam;     ///< proposal "file": camera-frame grasps (first used)
  uint64_t seed = 0;
};

struct InferResult {
  Eigen::Isometry3d T_cam_proposal = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cam_grasp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cam_pregrasp = Eigen::Isometry3d::Identity();
  std::optional<AlignResult> srnet_alignment, library_alignment;
  std::optional<SnapResult> snap;
  Eigen::MatrixX3d reconstruction_cam;  ///< the cloud snapped onto (empty for refine none)
  std::vector<std::pair<std::string, double>> stage_ms;  ///< in order of execution
  nlohmann::json ToJson(const InferOptions& options, const InferInputs& inputs) const;
};

/// Why `options` cannot run with this GPNet (empty when they can, or when there is none): the contract
/// declares what the depth input needs (docs/weights.md), and gpnet_recentre_depth is only for an
/// absolute one (depth_reference "none"): on a relative contract it would change nothing the network
/// sees but let a user believe the proposal was corrected for the camera's distance twice.
std::string CheckInferWeights(const InferOptions& options, const OnnxNet* gpnet);

/// @throws InputError for bad images (CheckRgbdImage) or non-finite network outputs, UsageError when a
/// choice lacks its input (gpnet without a model, naive without the table...) or CheckInferWeights
/// fails, WorkError otherwise.
InferResult RunInfer(const InferInputs& inputs, const InferOptions& options);

/// `n` points uniform on the mesh surface (area weighted), from Rng(seed): the points of
/// SampleMeshSurfaceWithNormals (registration.h).
Eigen::MatrixX3d SampleMeshSurface(const TriMesh& mesh, int n, uint64_t seed);

/// The points of `cloud_cam` (a reconstruction placed in the camera) the camera could not have seen:
/// behind the measured depth by more than `margin_m`, on a pixel of the object's mask without a depth
/// reading, or outside the image. A point in front of a depth reading lies in space the camera saw
/// empty, and one on a pixel more than `mask_margin_px` outside the object's mask in space it saw
/// without the object: neither is kept.
Eigen::MatrixX3d HiddenPoints(const Eigen::MatrixX3d& cloud_cam, const RgbdImage& image, double margin_m,
                              int mask_margin_px);

/// The nearest rigid transform of a GPNet 12-vector [t, R row-major]. @throws InputError(source) when
/// not finite or the 3x3 is degenerate.
Eigen::Isometry3d PoseFromLabel12(const Eigen::VectorXf& y, const std::string& source);

/// The grasp (T_cam_grasp) of a GPNet output `label12` in the contract's `output_frame`: "cam", or
/// "view", the camera turned by ViewRotation(camera) (docs/weights.md), mapped back as
/// R_view_cam^T * T_view_grasp; then moved by `reference_cam` (GpnetTranslationReference), the point the
/// translation was regressed relative to. @throws InputError(source) as PoseFromLabel12.
Eigen::Isometry3d GpnetGraspInCamera(const Eigen::VectorXf& label12, const std::string& output_frame,
                                     const PinholeCamera& camera, const std::string& source,
                                     const Eigen::Vector3d& reference_cam = Eigen::Vector3d::Zero());

/// The point (camera frame of `image`) a GPNet contract's translation is relative to: zero for
/// translation_reference "none"; for "visible_median_depth" the ray through the image centre
/// ((W-1)/2, (H-1)/2) at camera depth VisibleMedianDepth(image): on the view axis, at the object.
/// Regressing the grasp relative to it leaves the network the grasp's offset from the object, which
/// does not change with the camera's distance (graspforge_nets.translation_reference).
Eigen::Vector3d GpnetTranslationReference(const NetContract& contract, const RgbdImage& image);

}  // namespace gf
