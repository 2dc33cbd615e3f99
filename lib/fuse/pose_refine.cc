#include "fuse/pose_refine.h"

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>

#include <cmath>

#include "core/parallel.h"
#include "core/transform.h"

namespace gf {

namespace {

struct CameraPoints {
  std::vector<Eigen::Vector3d> p_table;  ///< with the calibrated pose, before the correction
  std::vector<double> theta;             ///< turntable angle of each point's frame (rad)
};

Eigen::Isometry3d Rz(double a) { return RotZ(a); }

}  // namespace

PoseRefinement RefineCameraPoses(const Capture& capture, const std::vector<RefineView>& views,
                                 const FuseOptions& o, int threads) {
  const size_t ncam = capture.cameras.size();
  PoseRefinement out;
  out.corrections.assign(ncam, Eigen::Isometry3d::Identity());
  std::vector<CameraPoints> cams(ncam);
  for (size_t f = 0; f < views.size(); ++f) {
    const RefineView& v = views[f];
    if (v.depth.empty()) continue;
    const CaptureCamera& cam = capture.cameras[static_cast<size_t>(v.camera)];
    const auto& K = cam.intrinsics;
    const double theta = capture.frames[f].turntable_deg * M_PI / 180.0;
    for (int y = 0; y < v.roi.height; y += 4)
      for (int x = 0; x < v.roi.width; x += 4) {
        const float z = v.depth.at<float>(y, x);
        if (z <= 0) continue;
        const Eigen::Vector3d p_cam = K.Backproject(x + v.roi.x, y + v.roi.y, z);
        cams[static_cast<size_t>(v.camera)].p_table.push_back(cam.T_table_cam * p_cam);
        cams[static_cast<size_t>(v.camera)].theta.push_back(theta);
      }
  }
  const Eigen::Isometry3d T_obj_table0 = capture.T_table_obj.inverse();
  auto to_obj = [&](size_t c, size_t i) {
    return T_obj_table0 * Rz(-cams[c].theta[i]) * out.corrections[c] * cams[c].p_table[i];
  };

  // Target: the other cameras' points in the object frame, thinned, with normals.
  auto build_target = [&](size_t skip) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr raw(new pcl::PointCloud<pcl::PointXYZ>);
    for (size_t c = 0; c < ncam; ++c) {
      if (c == skip) continue;
      for (size_t i = 0; i < cams[c].p_table.size(); ++i) {
        const Eigen::Vector3d p = to_obj(c, i);
        raw->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      }
    }
    pcl::PointCloud<pcl::PointXYZ>::Ptr thin(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(raw);
    const float leaf = static_cast<float>(o.icp_sample_m);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(*thin);
    pcl::PointCloud<pcl::Normal> normals;
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(thin);
    ne.setKSearch(12);
    ne.compute(normals);
    pcl::PointCloud<pcl::PointNormal>::Ptr target(new pcl::PointCloud<pcl::PointNormal>);
    for (size_t i = 0; i < thin->size(); ++i) {
      if (!std::isfinite(normals[i].normal_x)) continue;
      pcl::PointNormal p;
      p.getVector3fMap() = (*thin)[i].getVector3fMap();
      p.getNormalVector3fMap() = normals[i].getNormalVector3fMap();
      target->push_back(p);
    }
    return target;
  };

  // One ICP step for camera c; returns the RMS point-to-plane residual before the step.
  auto step = [&](size_t c, const pcl::PointCloud<pcl::PointNormal>::Ptr& target,
                  const pcl::KdTreeFLANN<pcl::PointNormal>& tree, bool apply, size_t* pairs) {
    const size_t np = cams[c].p_table.size();
    std::vector<int> match(np, -1);
    std::vector<double> res(np, 0);
    const double max_d2 = o.icp_max_distance_m * o.icp_max_distance_m;
    ParallelFor((np + 1023) / 1024, threads, [&](size_t b) {
      std::vector<int> idx(1);
      std::vector<float> d2(1);
      for (size_t i = b * 1024; i < std::min(np, (b + 1) * 1024); ++i) {
        const Eigen::Vector3d p = to_obj(c, i);
        pcl::PointNormal q;
        q.getVector3fMap() = p.cast<float>();
        if (tree.nearestKSearch(q, 1, idx, d2) != 1 || d2[0] > max_d2) continue;
        match[i] = idx[0];
        const auto& t = (*target)[static_cast<size_t>(idx[0])];
        res[i] = (p - t.getVector3fMap().cast<double>()).dot(t.getNormalVector3fMap().cast<double>());
      }
    });
    pcl::PointCloud<pcl::PointXYZ> src;
    pcl::PointCloud<pcl::PointNormal> tgt;
    double ss = 0;
    for (size_t i = 0; i < np; ++i) {
      if (match[i] < 0) continue;
      ss += res[i] * res[i];
      // Both sides in the table frame of the point's own frame, where the correction acts.
      const Eigen::Vector3d s = out.corrections[c] * cams[c].p_table[i];
      const auto& t = (*target)[static_cast<size_t>(match[i])];
      const Eigen::Isometry3d T_table_obj = Rz(cams[c].theta[i]) * capture.T_table_obj;
      const Eigen::Vector3d q = T_table_obj * t.getVector3fMap().cast<double>();
      const Eigen::Vector3d n = T_table_obj.linear() * t.getNormalVector3fMap().cast<double>();
      src.push_back(pcl::PointXYZ(s.x(), s.y(), s.z()));
      pcl::PointNormal pn;
      pn.getVector3fMap() = q.cast<float>();
      pn.getNormalVector3fMap() = n.cast<float>();
      tgt.push_back(pn);
    }
    *pairs = src.size();
    if (src.size() < 50) return 0.0;
    if (apply) {
      pcl::registration::TransformationEstimationPointToPlaneLLS<pcl::PointXYZ, pcl::PointNormal, double> est;
      Eigen::Matrix4d delta;
      est.estimateRigidTransformation(src, tgt, delta);
      if (delta.allFinite()) {
        out.corrections[c] = NearestRigid(delta.topLeftCorner<3, 3>(), delta.topRightCorner<3, 1>()) *
                             out.corrections[c];
      }
    }
    return std::sqrt(ss / static_cast<double>(src.size()));
  };

  auto total_rmse = [&]() {
    double ss = 0;
    size_t count = 0;
    for (size_t c = 0; c < ncam; ++c) {
      if (cams[c].p_table.empty()) continue;
      const auto target = build_target(c);
      if (target->size() < 50) continue;
      pcl::KdTreeFLANN<pcl::PointNormal> tree;
      tree.setInputCloud(target);
      size_t pairs = 0;
      const double r = step(c, target, tree, false, &pairs);
      ss += r * r * pairs;
      count += pairs;
    }
    return count ? std::sqrt(ss / count) : 0.0;
  };

  out.rmse_before_m = total_rmse();
  constexpr int kRounds = 3;
  for (int round = 0; round < kRounds; ++round) {
    for (size_t c = 1; c < ncam; ++c) {
      if (cams[c].p_table.empty()) continue;
      const auto target = build_target(c);
      if (target->size() < 50) continue;
      pcl::KdTreeFLANN<pcl::PointNormal> tree;
      tree.setInputCloud(target);
      for (int it = 0; it < o.icp_iterations; ++it) {
        size_t pairs = 0;
        step(c, target, tree, true, &pairs);
      }
    }
  }
  out.rmse_after_m = total_rmse();
  return out;
}

}  // namespace gf
