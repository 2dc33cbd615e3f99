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
// The library never prints (STYLE.md): PCL's ICP warns on stderr when a candidate finds too few
// correspondences, which the candidate's score already accounts for.
const bool kPclQuiet = [] {
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  return true;
}();
}  // namespace

void AlignOptions::Serialize(OptionsVisitor* v) {
  v->Visit("init", &init, "initial estimate: global (candidates scored by fit and visibility) or centroid (plain ICP)",
           {"global", "centroid"});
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

AlignResult AlignToVisible(const Eigen::MatrixX3d& model_obj, const Eigen::MatrixX3d& visible_cam,
                           const AlignOptions& o, const std::optional<TablePrior>& table, const RgbdImage* image) {
  const auto t0 = std::chrono::steady_clock::now();
  if (model_obj.rows() < 10) throw WorkError("alignment: the model has fewer than 10 points");
  if (visible_cam.rows() < 10) throw WorkError("alignment: the visible cloud has fewer than 10 points");

  // Source: the visible points (every one has a true counterpart on a complete model).
  pcl::PointCloud<pcl::PointXYZ>::Ptr vis_xyz = ToXyz(visible_cam);
  pcl::PointCloud<pcl::PointXYZ> vis_ds;
  if (o.voxel_m > 0) {
    pcl::VoxelGrid<pcl::PointXYZ> vg;
    vg.setInputCloud(vis_xyz);
    vg.setLeafSize(float(o.voxel_m), float(o.voxel_m), float(o.voxel_m));
    vg.filter(vis_ds);
  } else {
    vis_ds = *vis_xyz;
  }
  auto subsample = [&](size_t max_points) {
    const size_t step = (vis_ds.size() + max_points - 1) / max_points;
    Eigen::MatrixX3d out(Eigen::Index((vis_ds.size() + step - 1) / step), 3);
    for (size_t i = 0, k = 0; i < vis_ds.size(); i += step, ++k)
      out.row(Eigen::Index(k)) << vis_ds[i].x, vis_ds[i].y, vis_ds[i].z;
    return out;
  };
  if (vis_ds.size() < 10) throw WorkError("alignment: the visible cloud has fewer than 10 points after the voxel grid");
  const Eigen::MatrixX3d vis = subsample(size_t(o.max_points));
  const Eigen::MatrixX3d vis_coarse = subsample(size_t(o.coarse_points));

  const Eigen::MatrixX3d model_n = EstimateNormals(model_obj, 8);
  CloudN::Ptr target = ToCloudN(model_obj, &model_n);
  CloudN::Ptr source = ToCloudN(vis, nullptr), source_coarse = ToCloudN(vis_coarse, nullptr);
  pcl::IterativeClosestPoint<PointN, PointN> icp;
  icp.setInputTarget(target);
  // One kd-tree for every candidate: by default PCL rebuilds it at each align().
  pcl::search::KdTree<PointN>::Ptr target_tree(new pcl::search::KdTree<PointN>);
  target_tree->setInputCloud(target);
  icp.setSearchMethodTarget(target_tree, true);
  icp.setMaxCorrespondenceDistance(o.max_correspondence_m);
  icp.setTransformationEpsilon(1e-10);
  icp.setEuclideanFitnessEpsilon(1e-12);
  auto p2plane = std::make_shared<pcl::registration::TransformationEstimationPointToPlaneLLS<PointN, PointN>>();
  pcl::KdTreeFLANN<pcl::PointXYZ> model_tree;
  model_tree.setInputCloud(ToXyz(model_obj));

  auto run_icp = [&](const Eigen::Isometry3d& T_cam_obj, int iterations, bool point_to_plane, bool coarse) {
    icp.setInputSource(coarse ? source_coarse : source);
    if (point_to_plane)
      icp.setTransformationEstimation(p2plane);
    else
      icp.setTransformationEstimation(
          std::make_shared<pcl::registration::TransformationEstimationSVD<PointN, PointN>>());
    icp.setMaximumIterations(iterations);
    CloudN out;
    icp.align(out, T_cam_obj.inverse().matrix().cast<float>());
    Eigen::Isometry3d T_obj_cam(icp.getFinalTransformation().cast<double>());
    // Re-orthonormalise: PCL works in float.
    T_obj_cam = NearestRigid(T_obj_cam.linear(), T_obj_cam.translation());
    return Eigen::Isometry3d(T_obj_cam.inverse());
  };

  auto score = [&](const Eigen::Isometry3d& T_cam_obj, const Eigen::MatrixX3d& vis) {
    Candidate c;
    c.T_cam_obj = T_cam_obj;
    const Eigen::Isometry3d T_obj_cam = T_cam_obj.inverse();
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    double sum = 0;
    int in = 0;
    for (Eigen::Index i = 0; i < vis.rows(); ++i) {
      const Eigen::Vector3d p = T_obj_cam * Eigen::Vector3d(vis.row(i).transpose());
      model_tree.nearestKSearch(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())), 1, idx, d2);
      if (d2[0] <= o.inlier_m * o.inlier_m) {
        ++in;
        sum += d2[0];
      }
    }
    c.fitness = double(in) / double(vis.rows());
    c.rmse = in ? std::sqrt(sum / in) : 0.0;
    if (image) {
      int facing = 0, bad = 0;
      const auto& cam = image->camera;
      const Eigen::Index stride = std::max<Eigen::Index>(1, model_obj.rows() / 600);
      for (Eigen::Index i = 0; i < model_obj.rows(); i += stride) {
        const Eigen::Vector3d p = T_cam_obj * Eigen::Vector3d(model_obj.row(i).transpose());
        const Eigen::Vector3d n = T_cam_obj.linear() * Eigen::Vector3d(model_n.row(i).transpose());
        if (p.z() <= 0 || n.dot(p) >= 0) continue;
        const auto px = cam.Pixel(p);
        if (!px) continue;
        const int u = px->x(), v = px->y();
        const uint16_t d = image->depth.at<uint16_t>(v, u);
        if (d == 0) continue;
        ++facing;
        const double z = d * image->depth_scale;
        const bool object = image->mask.at<uint8_t>(v, u) >= 128;
        if (p.z() < z - o.free_space_margin_m || (!object && z > p.z() + o.free_space_margin_m)) ++bad;
      }
      c.violation = facing ? double(bad) / facing : 1.0;
    }
    c.score = c.fitness - o.visibility_weight * c.violation;
    return c;
  };

  Eigen::Vector3d c_model, c_vis;
  const Eigen::Matrix3d E_model = PrincipalAxes(model_obj, &c_model);
  const Eigen::Matrix3d E_vis = PrincipalAxes(vis, &c_vis);
  // The visible cloud's centroid is that of the model's camera-facing side, not of the whole model:
  // matching it to the whole model's centroid would start every candidate half a depth too close.
  // (The centroid baseline keeps the plain centroid match, as the paper.)
  auto place = [&](const Eigen::Matrix3d& R_cam_obj) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R_cam_obj;
    Eigen::Vector3d c_facing = c_model;
    for (int pass = 0; pass < (o.init == "centroid" ? 1 : 2); ++pass) {
      T.translation() = c_vis - R_cam_obj * c_facing;
      if (table) {  // the object's origin rests on the table plane
        const Eigen::Vector3d n = table->T_cam_table.linear().col(2), o_t = table->T_cam_table.translation();
        T.translation() -= (T.translation() - o_t).dot(n) * n;
      }
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int count = 0;
      for (Eigen::Index i = 0; i < model_obj.rows(); ++i) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(model_obj.row(i).transpose());
        if ((R_cam_obj * Eigen::Vector3d(model_n.row(i).transpose())).dot(p) < 0) {
          sum += model_obj.row(i).transpose();
          ++count;
        }
      }
      if (count < 10 || o.init == "centroid") break;
      c_facing = sum / count;
    }
    return T;
  };

  std::vector<Eigen::Isometry3d> guesses;
  if (o.init == "centroid") {
    guesses.push_back(place(table ? Eigen::Matrix3d(table->T_cam_table.linear()) : Eigen::Matrix3d(Eigen::Matrix3d::Identity())));
  } else if (table) {
    for (int k = 0; k < o.yaw_candidates; ++k)
      guesses.push_back(place(table->T_cam_table.linear() * RotZ(2 * M_PI * (k + 0.5) / o.yaw_candidates).linear()));
  } else {
    int perm[3] = {0, 1, 2};
    do {
      for (int s = 0; s < 8; ++s) {
        Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
        for (int r = 0; r < 3; ++r) P(r, perm[r]) = (s >> r & 1) ? -1.0 : 1.0;
        const Eigen::Matrix3d R = E_vis * P * E_model.transpose();
        if (R.determinant() > 0) guesses.push_back(place(R));
      }
    } while (std::next_permutation(perm, perm + 3));
  }

  AlignResult result;
  result.candidates = int(guesses.size());
  Candidate best;
  if (o.init == "centroid") {
    best = score(run_icp(guesses[0], o.icp_iterations, o.final_point_to_plane, false), vis);
  } else {
    std::vector<Candidate> coarse;
    for (const auto& g : guesses) coarse.push_back(score(run_icp(g, o.coarse_iterations, false, true), vis_coarse));
    auto by_score = [](const Candidate& a, const Candidate& b) { return a.score > b.score; };
    std::sort(coarse.begin(), coarse.end(), by_score);
    // A partial view of a nearly symmetric object often fits best turned half way round, with the
    // distinguishing part hidden; the true pose is then a half turn about the up axis (the table normal,
    // else the visible cloud's main axis) from the best candidates, which their own ICP may have missed.
    const Eigen::Vector3d up = table ? Eigen::Vector3d(table->T_cam_table.linear().col(2)) : Eigen::Vector3d(E_vis.col(2));
    const int n_best = std::min<int>(o.refine_best, int(coarse.size()));
    for (int k = 0; k < n_best; ++k) {
      const Eigen::Isometry3d& T = coarse[k].T_cam_obj;
      const Eigen::Vector3d c = T * c_model;
      Eigen::Isometry3d flip = Eigen::Translation3d(c) * Eigen::AngleAxisd(M_PI, up) * Eigen::Translation3d(-c) * T;
      coarse.push_back(score(run_icp(flip, o.coarse_iterations, false, true), vis_coarse));
    }
    std::sort(coarse.begin(), coarse.end(), by_score);
    for (int k = 0; k < std::min<int>(o.refine_best, int(coarse.size())); ++k) {
      Candidate c = score(run_icp(coarse[k].T_cam_obj, o.icp_iterations, o.final_point_to_plane, false), vis);
      if (c.score > best.score) best = c;
    }
  }
  result.T_cam_obj = best.T_cam_obj;
  result.fitness = best.fitness;
  result.rmse_m = best.rmse;
  result.violation = best.violation;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace gf
