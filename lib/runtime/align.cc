// PCL's precompiled kd-tree and ICP (libpcl_*.so, built with OpenMP) enter an OpenMP parallel region on
// every single-point query: 2.6 us against 0.33 us for the same FLANN search instantiated here, where
// the pragmas are inert. Alignment makes tens of thousands of such queries per image.
#define PCL_NO_PRECOMPILE
#include "runtime/align.h"

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/transform.h"

namespace gf {
namespace {
// The library never prints (STYLE.md): PCL's ICP reports at its error level (so L_ERROR still
// printed it) when a candidate finds too few correspondences, which the candidate's score already
// accounts for; L_ALWAYS silences PCL's console whole.
const bool kPclQuiet = [] {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  return true;
}();
}  // namespace

void AlignOptions::Serialize(OptionsVisitor* v) {
  v->VisitEnum("init", &init, "initial estimate: global (candidates scored by fit and visibility) or centroid (plain ICP)",
           kAlignInitNames);
  v->Visit("voxel_m", &voxel_m, "voxel grid on the visible cloud before ICP (m)", AtLeast(0));
  v->Visit("max_correspondence_m", &max_correspondence_m, "ICP correspondence distance (m)", Above(0));
  v->Visit("icp_iterations", &icp_iterations, "ICP iterations of the final refinement", Above(0));
  v->Visit("coarse_iterations", &coarse_iterations, "ICP iterations per candidate", Above(0));
  v->Visit("yaw_candidates", &yaw_candidates, "yaws about the table normal tried when the table is known", AtLeast(1));
  v->Visit("refine_best", &refine_best, "best candidates refined fully", AtLeast(1));
  v->Visit("coarse_points", &coarse_points, "visible points used per candidate", AtLeast(10));
  v->Visit("max_points", &max_points, "visible points used by the final ICP", AtLeast(10));
  v->Visit("inlier_m", &inlier_m, "a visible point this close to the placed model fits (m)", Above(0));
  v->Visit("free_space_margin_m", &free_space_margin_m, "model points this far in front of the measured depth violate free space (m)", Above(0));
  v->Visit("visibility_weight", &visibility_weight, "weight of free-space violations in the candidate score", AtLeast(0));
  v->Visit("final_point_to_plane", &final_point_to_plane, "final ICP minimises point-to-plane (else point-to-point)");
}

std::string AlignOptions::Check() const { return CheckOptionRanges(*this); }

namespace {

using PointN = pcl::PointNormal;
using CloudN = pcl::PointCloud<PointN>;

pcl::PointCloud<pcl::PointXYZ>::Ptr ToXyz(const Eigen::MatrixX3d& p) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  c->resize(p.rows());
  for (Eigen::Index i = 0; i < p.rows(); ++i) (*c)[i] = pcl::PointXYZ(float(p(i, 0)), float(p(i, 1)), float(p(i, 2)));
  return c;
}

CloudN::Ptr ToCloudN(const Eigen::MatrixX3d& p, const Eigen::MatrixX3d* n) {
  CloudN::Ptr c(new CloudN);
  c->resize(p.rows());
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    auto& q = (*c)[i];
    q.x = float(p(i, 0));
    q.y = float(p(i, 1));
    q.z = float(p(i, 2));
    q.normal_x = n ? float((*n)(i, 0)) : 0.f;
    q.normal_y = n ? float((*n)(i, 1)) : 0.f;
    q.normal_z = n ? float((*n)(i, 2)) : 0.f;
  }
  return c;
}

struct Candidate {
  Eigen::Isometry3d T_cam_obj;
  double score = -1e9, fitness = 0, rmse = 0, violation = 0;
};

}  // namespace

Eigen::Matrix3d PrincipalAxes(const Eigen::MatrixX3d& p, Eigen::Vector3d* centroid) {
  *centroid = p.colwise().mean().transpose();
  const Eigen::MatrixX3d c = p.rowwise() - centroid->transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c.transpose() * c / double(p.rows()));
  return es.eigenvectors();
}

Eigen::MatrixX3d VisibleCloud(const RgbdImage& im, int stride) {
  std::vector<Eigen::Vector3d> pts;
  stride = std::max(1, stride);
  for (int v = 0; v < im.depth.rows; v += stride)
    for (int u = 0; u < im.depth.cols; u += stride) {
      const uint16_t d = im.depth.at<uint16_t>(v, u);
      if (d > 0 && im.mask.at<uint8_t>(v, u) >= 128) pts.push_back(im.camera.Backproject(u, v, d * im.depth_scale));
    }
  Eigen::MatrixX3d out(pts.size(), 3);
  for (size_t i = 0; i < pts.size(); ++i) out.row(i) = pts[i].transpose();
  return out;
}

Eigen::MatrixX3d EstimateNormals(const Eigen::MatrixX3d& points, int k) {
  auto cloud = ToXyz(points);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setSearchMethod(tree);
  ne.setInputCloud(cloud);
  ne.setKSearch(std::min<int>(k, int(points.rows()) - 1));
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  const Eigen::Vector3d c = points.colwise().mean().transpose();
  Eigen::MatrixX3d n(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    Eigen::Vector3d v(normals[i].normal_x, normals[i].normal_y, normals[i].normal_z);
    if (!v.allFinite() || v.norm() < 0.5) v = (points.row(i).transpose() - c).normalized();
    if (v.dot(points.row(i).transpose() - c) < 0) v = -v;
    n.row(i) = v.normalized().transpose();
  }
  return n;
}

struct PointIndex::Impl {
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
};

PointIndex::PointIndex(const Eigen::MatrixX3d& points) : impl_(std::make_unique<Impl>()) {
  if (points.rows() == 0) throw WorkError("an empty cloud has no nearest points");
  impl_->cloud = ToXyz(points);
  impl_->tree.setInputCloud(impl_->cloud);
}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;

int PointIndex::Nearest(const Eigen::Vector3d& p, double* sq_dist) const {
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  impl_->tree.nearestKSearch(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())), 1, idx, d2);
  if (sq_dist) *sq_dist = d2[0];
  return idx[0];
}

Eigen::Isometry3d RefineByIcp(const Eigen::MatrixX3d& source, const Eigen::MatrixX3d& target,
                              const Eigen::Isometry3d& T_target_source, int iterations, double max_correspondence_m) {
  if (source.rows() < 3 || target.rows() < 3) throw WorkError("ICP needs at least 3 points in each cloud");
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource(ToXyz(source));
  icp.setInputTarget(ToXyz(target));
  icp.setMaxCorrespondenceDistance(max_correspondence_m);
  icp.setMaximumIterations(iterations);
  icp.setTransformationEpsilon(1e-12);
  icp.setEuclideanFitnessEpsilon(1e-14);
  pcl::PointCloud<pcl::PointXYZ> out;
  icp.align(out, T_target_source.matrix().cast<float>());
  const Eigen::Isometry3d T(icp.getFinalTransformation().cast<double>());
  return NearestRigid(T.linear(), T.translation());
}

namespace {

// The model with what every candidate needs of it, in the object frame.
struct ModelSamples {
  const Eigen::MatrixX3d& points_obj;
  Eigen::MatrixX3d normals_obj;
  Eigen::Vector3d centroid_obj;
  Eigen::Matrix3d R_obj_axes;  ///< principal axes (columns, ascending variance)
};

// The visible points on the voxel grid, thinned evenly for the final ICP (fine) and for the
// candidates (coarse), in the camera frame.
struct VisibleSamples {
  Eigen::MatrixX3d fine_cam, coarse_cam;
  Eigen::Vector3d centroid_cam;  ///< of fine_cam
  Eigen::Matrix3d R_cam_axes;    ///< principal axes of fine_cam (columns, ascending variance)
};

pcl::PointCloud<pcl::PointXYZ> VoxelFiltered(const Eigen::MatrixX3d& points, double voxel_m) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz = ToXyz(points);
  if (!(voxel_m > 0)) return *xyz;
  pcl::VoxelGrid<pcl::PointXYZ> vg;
  vg.setInputCloud(xyz);
  vg.setLeafSize(float(voxel_m), float(voxel_m), float(voxel_m));
  pcl::PointCloud<pcl::PointXYZ> out;
  vg.filter(out);
  return out;
}

// Every k-th point, k the smallest step leaving at most `max_points`.
Eigen::MatrixX3d EvenSubsample(const pcl::PointCloud<pcl::PointXYZ>& cloud, size_t max_points) {
  const size_t step = (cloud.size() + max_points - 1) / max_points;
  Eigen::MatrixX3d out(Eigen::Index((cloud.size() + step - 1) / step), 3);
  for (size_t i = 0, k = 0; i < cloud.size(); i += step, ++k) out.row(Eigen::Index(k)) << cloud[i].x, cloud[i].y, cloud[i].z;
  return out;
}

// Source of the ICP: the visible points (every one has a true counterpart on a complete model).
VisibleSamples SampleVisible(const Eigen::MatrixX3d& visible_cam, const AlignOptions& o) {
  const pcl::PointCloud<pcl::PointXYZ> gridded = VoxelFiltered(visible_cam, o.voxel_m);
  if (gridded.size() < 10) throw WorkError("alignment: the visible cloud has fewer than 10 points after the voxel grid");
  VisibleSamples v;
  v.fine_cam = EvenSubsample(gridded, size_t(o.max_points));
  v.coarse_cam = EvenSubsample(gridded, size_t(o.coarse_points));
  v.R_cam_axes = PrincipalAxes(v.fine_cam, &v.centroid_cam);
  return v;
}

ModelSamples SampleModel(const Eigen::MatrixX3d& model_obj) {
  ModelSamples m{model_obj, EstimateNormals(model_obj, 8), {}, {}};
  m.R_obj_axes = PrincipalAxes(model_obj, &m.centroid_obj);
  return m;
}

// ICP of the visible points onto the model and the score of a placement, sharing the model's kd-trees
// between all candidates (by default PCL rebuilds its tree at each align()).
class CandidateFitter {
 public:
  CandidateFitter(const ModelSamples& model, const VisibleSamples& visible, const AlignOptions& o, const RgbdImage* image)
      : model_(model), o_(o), image_(image) {
    CloudN::Ptr target = ToCloudN(model.points_obj, &model.normals_obj);
    source_fine_ = ToCloudN(visible.fine_cam, nullptr);
    source_coarse_ = ToCloudN(visible.coarse_cam, nullptr);
    icp_.setInputTarget(target);
    pcl::search::KdTree<PointN>::Ptr target_tree(new pcl::search::KdTree<PointN>);
    target_tree->setInputCloud(target);
    icp_.setSearchMethodTarget(target_tree, true);
    icp_.setMaxCorrespondenceDistance(o.max_correspondence_m);
    icp_.setTransformationEpsilon(1e-10);
    icp_.setEuclideanFitnessEpsilon(1e-12);
    point_to_plane_ = std::make_shared<pcl::registration::TransformationEstimationPointToPlaneLLS<PointN, PointN>>();
    model_tree_.setInputCloud(ToXyz(model.points_obj));
  }

  /// ICP from `T_cam_obj` of the fine or the coarse visible points; the refined T_cam_obj.
  Eigen::Isometry3d Icp(const Eigen::Isometry3d& T_cam_obj, int iterations, bool point_to_plane, bool coarse) {
    icp_.setInputSource(coarse ? source_coarse_ : source_fine_);
    if (point_to_plane)
      icp_.setTransformationEstimation(point_to_plane_);
    else
      icp_.setTransformationEstimation(std::make_shared<pcl::registration::TransformationEstimationSVD<PointN, PointN>>());
    icp_.setMaximumIterations(iterations);
    CloudN out;
    icp_.align(out, T_cam_obj.inverse().matrix().cast<float>());
    Eigen::Isometry3d T_obj_cam(icp_.getFinalTransformation().cast<double>());
    // Re-orthonormalise: PCL works in float.
    T_obj_cam = NearestRigid(T_obj_cam.linear(), T_obj_cam.translation());
    return Eigen::Isometry3d(T_obj_cam.inverse());
  }

  /// The fit of `visible_cam` to the model placed by `T_cam_obj`, less the weighted free-space violations.
  Candidate Score(const Eigen::Isometry3d& T_cam_obj, const Eigen::MatrixX3d& visible_cam) const {
    Candidate c;
    c.T_cam_obj = T_cam_obj;
    FitVisible(T_cam_obj, visible_cam, &c);
    if (image_) c.violation = FreeSpaceViolation(T_cam_obj, *image_);
    c.score = c.fitness - o_.visibility_weight * c.violation;
    return c;
  }

 private:
  // Fitness (fraction of visible points within inlier_m of the model) and the inliers' RMS distance.
  void FitVisible(const Eigen::Isometry3d& T_cam_obj, const Eigen::MatrixX3d& visible_cam, Candidate* c) const {
    const Eigen::Isometry3d T_obj_cam = T_cam_obj.inverse();
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    double sum = 0;
    int in = 0;
    for (Eigen::Index i = 0; i < visible_cam.rows(); ++i) {
      const Eigen::Vector3d p_obj = T_obj_cam * Eigen::Vector3d(visible_cam.row(i).transpose());
      model_tree_.nearestKSearch(pcl::PointXYZ(float(p_obj.x()), float(p_obj.y()), float(p_obj.z())), 1, idx, d2);
      if (d2[0] <= o_.inlier_m * o_.inlier_m) {
        ++in;
        sum += d2[0];
      }
    }
    c->fitness = double(in) / double(visible_cam.rows());
    c->rmse = in ? std::sqrt(sum / in) : 0.0;
  }

  // The fraction of the model's camera-facing points (about 600) that the image contradicts: in front
  // of the measured depth, or where the camera sees something farther that is not the object.
  double FreeSpaceViolation(const Eigen::Isometry3d& T_cam_obj, const RgbdImage& image) const {
    const Eigen::MatrixX3d& model_obj = model_.points_obj;
    int facing = 0, bad = 0;
    const Eigen::Index stride = std::max<Eigen::Index>(1, model_obj.rows() / 600);
    for (Eigen::Index i = 0; i < model_obj.rows(); i += stride) {
      const Eigen::Vector3d p_cam = T_cam_obj * Eigen::Vector3d(model_obj.row(i).transpose());
      const Eigen::Vector3d n_cam = T_cam_obj.linear() * Eigen::Vector3d(model_.normals_obj.row(i).transpose());
      if (p_cam.z() <= 0 || n_cam.dot(p_cam) >= 0) continue;
      const auto px = image.camera.Pixel(p_cam);
      if (!px) continue;
      const int u = px->x(), v = px->y();
      const uint16_t d = image.depth.at<uint16_t>(v, u);
      if (d == 0) continue;
      ++facing;
      const double z = d * image.depth_scale;
      const bool object = image.mask.at<uint8_t>(v, u) >= 128;
      if (p_cam.z() < z - o_.free_space_margin_m || (!object && z > p_cam.z() + o_.free_space_margin_m)) ++bad;
    }
    return facing ? double(bad) / facing : 1.0;
  }

  const ModelSamples& model_;
  const AlignOptions& o_;
  const RgbdImage* image_;
  CloudN::Ptr source_fine_, source_coarse_;
  pcl::IterativeClosestPoint<PointN, PointN> icp_;
  std::shared_ptr<pcl::registration::TransformationEstimationPointToPlaneLLS<PointN, PointN>> point_to_plane_;
  pcl::KdTreeFLANN<pcl::PointXYZ> model_tree_;
};

// The model turned by `R_cam_obj` and moved so that its centroid meets the visible one, its origin on
// the table plane when the table is known. The visible cloud's centroid is that of the model's
// camera-facing side, not of the whole model: matching it to the whole model's centroid would start
// every candidate half a depth too close, so the global init matches the facing side's centroid
// (the centroid baseline keeps the plain centroid match, as the paper).
Eigen::Isometry3d PlaceAtVisibleCentroid(const Eigen::Matrix3d& R_cam_obj, const ModelSamples& model,
                                         const VisibleSamples& visible, const std::optional<TablePrior>& table,
                                         bool match_facing_side) {
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
  T_cam_obj.linear() = R_cam_obj;
  Eigen::Vector3d facing_centroid_obj = model.centroid_obj;
  for (int pass = 0; pass < (match_facing_side ? 2 : 1); ++pass) {
    T_cam_obj.translation() = visible.centroid_cam - R_cam_obj * facing_centroid_obj;
    if (table) {  // the object's origin rests on the table plane
      const Eigen::Vector3d n_cam = table->T_cam_table.linear().col(2), o_cam = table->T_cam_table.translation();
      T_cam_obj.translation() -= (T_cam_obj.translation() - o_cam).dot(n_cam) * n_cam;
    }
    Eigen::Vector3d sum_obj = Eigen::Vector3d::Zero();
    int count = 0;
    for (Eigen::Index i = 0; i < model.points_obj.rows(); ++i) {
      const Eigen::Vector3d p_cam = T_cam_obj * Eigen::Vector3d(model.points_obj.row(i).transpose());
      if ((R_cam_obj * Eigen::Vector3d(model.normals_obj.row(i).transpose())).dot(p_cam) < 0) {
        sum_obj += model.points_obj.row(i).transpose();
        ++count;
      }
    }
    if (count < 10 || !match_facing_side) break;
    facing_centroid_obj = sum_obj / count;
  }
  return T_cam_obj;
}

// The candidate rotations R_cam_obj: the table's own (centroid init), yaws about the table normal
// (objects stand on it), or else every proper pairing of the model's principal axes with the visible
// cloud's, in any order and with any signs.
std::vector<Eigen::Matrix3d> CandidateRotations(const ModelSamples& model, const VisibleSamples& visible,
                                                const std::optional<TablePrior>& table, const AlignOptions& o) {
  std::vector<Eigen::Matrix3d> rotations;
  if (o.init == AlignInit::kCentroid) {
    rotations.push_back(table ? Eigen::Matrix3d(table->T_cam_table.linear()) : Eigen::Matrix3d(Eigen::Matrix3d::Identity()));
  } else if (table) {
    for (int k = 0; k < o.yaw_candidates; ++k)
      rotations.push_back(table->T_cam_table.linear() * RotZ(2 * M_PI * (k + 0.5) / o.yaw_candidates).linear());
  } else {
    int perm[3] = {0, 1, 2};
    do {
      for (int s = 0; s < 8; ++s) {
        Eigen::Matrix3d R_visible_axes_model_axes = Eigen::Matrix3d::Zero();
        for (int r = 0; r < 3; ++r) R_visible_axes_model_axes(r, perm[r]) = (s >> r & 1) ? -1.0 : 1.0;
        const Eigen::Matrix3d R_cam_obj = visible.R_cam_axes * R_visible_axes_model_axes * model.R_obj_axes.transpose();
        if (R_cam_obj.determinant() > 0) rotations.push_back(R_cam_obj);
      }
    } while (std::next_permutation(perm, perm + 3));
  }
  return rotations;
}

// Global init: a short ICP of the coarse points from every guess, the best few also turned half way
// round, then a full ICP of the best few.
Candidate BestOfCandidates(CandidateFitter& fitter, const std::vector<Eigen::Isometry3d>& guesses,
                           const ModelSamples& model, const VisibleSamples& visible,
                           const std::optional<TablePrior>& table, const AlignOptions& o) {
  std::vector<Candidate> coarse;
  for (const auto& g : guesses) coarse.push_back(fitter.Score(fitter.Icp(g, o.coarse_iterations, false, true), visible.coarse_cam));
  auto by_score = [](const Candidate& a, const Candidate& b) { return a.score > b.score; };
  std::sort(coarse.begin(), coarse.end(), by_score);
  // A partial view of a nearly symmetric object often fits best turned half way round, with the
  // distinguishing part hidden; the true pose is then a half turn about the up axis (the table normal,
  // else the visible cloud's main axis) from the best candidates, which their own ICP may have missed.
  const Eigen::Vector3d up_cam =
      table ? Eigen::Vector3d(table->T_cam_table.linear().col(2)) : Eigen::Vector3d(visible.R_cam_axes.col(2));
  const int n_best = std::min<int>(o.refine_best, int(coarse.size()));
  for (int k = 0; k < n_best; ++k) {
    const Eigen::Isometry3d& T_cam_obj = coarse[k].T_cam_obj;
    const Eigen::Vector3d centroid_cam = T_cam_obj * model.centroid_obj;
    const Eigen::Isometry3d T_cam_obj_turned = Eigen::Translation3d(centroid_cam) * Eigen::AngleAxisd(M_PI, up_cam) *
                                               Eigen::Translation3d(-centroid_cam) * T_cam_obj;
    coarse.push_back(fitter.Score(fitter.Icp(T_cam_obj_turned, o.coarse_iterations, false, true), visible.coarse_cam));
  }
  std::sort(coarse.begin(), coarse.end(), by_score);
  Candidate best;
  for (int k = 0; k < std::min<int>(o.refine_best, int(coarse.size())); ++k) {
    Candidate c = fitter.Score(fitter.Icp(coarse[k].T_cam_obj, o.icp_iterations, o.final_point_to_plane, false), visible.fine_cam);
    if (c.score > best.score) best = c;
  }
  return best;
}

}  // namespace

AlignResult AlignToVisible(const Eigen::MatrixX3d& model_obj, const Eigen::MatrixX3d& visible_cam,
                           const AlignOptions& o, const std::optional<TablePrior>& table, const RgbdImage* image) {
  const auto t0 = std::chrono::steady_clock::now();
  if (model_obj.rows() < 10) throw WorkError("alignment: the model has fewer than 10 points");
  if (visible_cam.rows() < 10) throw WorkError("alignment: the visible cloud has fewer than 10 points");
  const VisibleSamples visible = SampleVisible(visible_cam, o);
  const ModelSamples model = SampleModel(model_obj);
  CandidateFitter fitter(model, visible, o, image);

  const bool global = o.init != AlignInit::kCentroid;
  std::vector<Eigen::Isometry3d> guesses;
  for (const Eigen::Matrix3d& R_cam_obj : CandidateRotations(model, visible, table, o))
    guesses.push_back(PlaceAtVisibleCentroid(R_cam_obj, model, visible, table, global));
  const Candidate best =
      global ? BestOfCandidates(fitter, guesses, model, visible, table, o)
             : fitter.Score(fitter.Icp(guesses[0], o.icp_iterations, o.final_point_to_plane, false), visible.fine_cam);

  AlignResult result;
  result.candidates = int(guesses.size());
  result.T_cam_obj = best.T_cam_obj;
  result.fitness = best.fitness;
  result.rmse_m = best.rmse;
  result.violation = best.violation;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace gf
