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

using TargetCloud = pcl::PointCloud<pcl::PointNormal>;

// Every 4th masked depth pixel each way of each camera's frames, in the table frame of its own frame.
std::vector<CameraPoints> CollectCameraPoints(const Capture& capture, const std::vector<RefineView>& views) {
  std::vector<CameraPoints> cams(capture.cameras.size());
  for (size_t f = 0; f < views.size(); ++f) {
    const RefineView& v = views[f];
    if (v.depth.empty()) continue;
    const CaptureCamera& cam = capture.cameras[static_cast<size_t>(v.camera)];
    const auto& K = cam.intrinsics;
    const double theta = capture.frames[f].turntable_deg * M_PI / 180.0;
    const Eigen::Isometry3d T_table_cam = capture.T_table_cam(capture.frames[f]);
    for (int y = 0; y < v.roi.height; y += 4)
      for (int x = 0; x < v.roi.width; x += 4) {
        const float z = v.depth.at<float>(y, x);
        if (z <= 0) continue;
        const Eigen::Vector3d p_cam = K.Backproject(x + v.roi.x, y + v.roi.y, z);
        cams[static_cast<size_t>(v.camera)].p_table.push_back(T_table_cam * p_cam);
        cams[static_cast<size_t>(v.camera)].theta.push_back(theta);
      }
  }
  return cams;
}

// The matched pairs of one camera's points with the target, both in the table frame of the point's
// own frame (where the correction acts), and the sum of squared point-to-plane residuals.
struct IcpPairs {
  pcl::PointCloud<pcl::PointXYZ> src;
  pcl::PointCloud<pcl::PointNormal> tgt;
  double ss = 0;
  /// RMS residual; 0 with fewer than 50 pairs, too few to trust.
  double Rmse() const { return src.size() < 50 ? 0.0 : std::sqrt(ss / static_cast<double>(src.size())); }
};

// Point-to-plane ICP of each camera's points against the other cameras', under the current
// corrections (`corrections[c]` acts on camera c's table-frame points).
class CameraIcp {
 public:
  CameraIcp(const Capture& capture, std::vector<CameraPoints> cams, const FuseOptions& o, int threads)
      : capture_(capture),
        cams_(std::move(cams)),
        o_(o),
        threads_(threads),
        T_obj_table0_(capture.T_table_obj.inverse()),
        corrections_(cams_.size(), Eigen::Isometry3d::Identity()) {}

  /// RMS point-to-plane residual of every camera against the others, without moving any.
  double TotalRmse() const;
  /// `iterations` ICP steps of camera c against the others (none with fewer than 50 target points).
  void Align(size_t c, int iterations);
  /// Per camera, applied as correction * T_table_cam.
  const std::vector<Eigen::Isometry3d>& corrections() const { return corrections_; }

 private:
  Eigen::Vector3d ToObj(size_t c, size_t i) const {
    return T_obj_table0_ * RotZ(-cams_[c].theta[i]) * corrections_[c] * cams_[c].p_table[i];
  }
  TargetCloud::Ptr BuildTarget(size_t skip) const;
  IcpPairs Match(size_t c, const TargetCloud& target, const pcl::KdTreeFLANN<pcl::PointNormal>& tree) const;

  const Capture& capture_;
  const std::vector<CameraPoints> cams_;
  const FuseOptions& o_;
  const int threads_;
  const Eigen::Isometry3d T_obj_table0_;  ///< the object frame at turntable angle 0
  std::vector<Eigen::Isometry3d> corrections_;
};

// Target: the other cameras' points in the object frame, thinned, with normals.
TargetCloud::Ptr CameraIcp::BuildTarget(size_t skip) const {
  pcl::PointCloud<pcl::PointXYZ>::Ptr raw(new pcl::PointCloud<pcl::PointXYZ>);
  for (size_t c = 0; c < cams_.size(); ++c) {
    if (c == skip) continue;
    for (size_t i = 0; i < cams_[c].p_table.size(); ++i) {
      const Eigen::Vector3d p_obj = ToObj(c, i);
      raw->push_back(pcl::PointXYZ(p_obj.x(), p_obj.y(), p_obj.z()));
    }
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr thin(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(raw);
  const float leaf = static_cast<float>(o_.icp_sample_m);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(*thin);
  pcl::PointCloud<pcl::Normal> normals;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(thin);
  ne.setKSearch(12);
  ne.compute(normals);
  TargetCloud::Ptr target(new TargetCloud);
  for (size_t i = 0; i < thin->size(); ++i) {
    if (!std::isfinite(normals[i].normal_x)) continue;
    pcl::PointNormal p;
    p.getVector3fMap() = (*thin)[i].getVector3fMap();
    p.getNormalVector3fMap() = normals[i].getNormalVector3fMap();
    target->push_back(p);
  }
  return target;
}

IcpPairs CameraIcp::Match(size_t c, const TargetCloud& target, const pcl::KdTreeFLANN<pcl::PointNormal>& tree) const {
  const size_t np = cams_[c].p_table.size();
  std::vector<int> match(np, -1);
  std::vector<double> res(np, 0);
  const double max_d2 = o_.icp_max_distance_m * o_.icp_max_distance_m;
  ParallelFor((np + 1023) / 1024, threads_, [&](size_t b) {
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (size_t i = b * 1024; i < std::min(np, (b + 1) * 1024); ++i) {
      const Eigen::Vector3d p_obj = ToObj(c, i);
      pcl::PointNormal q;
      q.getVector3fMap() = p_obj.cast<float>();
      if (tree.nearestKSearch(q, 1, idx, d2) != 1 || d2[0] > max_d2) continue;
      match[i] = idx[0];
      const auto& t = target[static_cast<size_t>(idx[0])];
      res[i] = (p_obj - t.getVector3fMap().cast<double>()).dot(t.getNormalVector3fMap().cast<double>());
    }
  });
  IcpPairs pairs;
  for (size_t i = 0; i < np; ++i) {
    if (match[i] < 0) continue;
    pairs.ss += res[i] * res[i];
    const Eigen::Vector3d s_table = corrections_[c] * cams_[c].p_table[i];
    const auto& t = target[static_cast<size_t>(match[i])];
    const Eigen::Isometry3d T_table_obj = RotZ(cams_[c].theta[i]) * capture_.T_table_obj;
    const Eigen::Vector3d q_table = T_table_obj * t.getVector3fMap().cast<double>();
    const Eigen::Vector3d n_table = T_table_obj.linear() * t.getNormalVector3fMap().cast<double>();
    pairs.src.push_back(pcl::PointXYZ(s_table.x(), s_table.y(), s_table.z()));
    pcl::PointNormal pn;
    pn.getVector3fMap() = q_table.cast<float>();
    pn.getNormalVector3fMap() = n_table.cast<float>();
    pairs.tgt.push_back(pn);
  }
  return pairs;
}

double CameraIcp::TotalRmse() const {
  double ss = 0;
  size_t count = 0;
  for (size_t c = 0; c < cams_.size(); ++c) {
    if (cams_[c].p_table.empty()) continue;
    const auto target = BuildTarget(c);
    if (target->size() < 50) continue;
    pcl::KdTreeFLANN<pcl::PointNormal> tree;
    tree.setInputCloud(target);
    const IcpPairs pairs = Match(c, *target, tree);
    const double r = pairs.Rmse();
    ss += r * r * pairs.src.size();
    count += pairs.src.size();
  }
  return count ? std::sqrt(ss / count) : 0.0;
}

void CameraIcp::Align(size_t c, int iterations) {
  if (cams_[c].p_table.empty()) return;
  const auto target = BuildTarget(c);
  if (target->size() < 50) return;
  pcl::KdTreeFLANN<pcl::PointNormal> tree;
  tree.setInputCloud(target);
  for (int it = 0; it < iterations; ++it) {
    const IcpPairs pairs = Match(c, *target, tree);
    if (pairs.src.size() < 50) continue;
    pcl::registration::TransformationEstimationPointToPlaneLLS<pcl::PointXYZ, pcl::PointNormal, double> est;
    Eigen::Matrix4d delta_table;  // maps table-frame points under the current correction to the target
    est.estimateRigidTransformation(pairs.src, pairs.tgt, delta_table);
    if (delta_table.allFinite())
      corrections_[c] = NearestRigid(delta_table.topLeftCorner<3, 3>(), delta_table.topRightCorner<3, 1>()) *
                        corrections_[c];
  }
}

}  // namespace

PoseRefinement RefineCameraPoses(const Capture& capture, const std::vector<RefineView>& views,
                                 const FuseOptions& o, int threads) {
  CameraIcp icp(capture, CollectCameraPoints(capture, views), o, threads);
  PoseRefinement out;
  out.rmse_before_m = icp.TotalRmse();
  constexpr int kRounds = 3;
  for (int round = 0; round < kRounds; ++round)
    for (size_t c = 1; c < capture.cameras.size(); ++c) icp.Align(c, o.icp_iterations);
  out.rmse_after_m = icp.TotalRmse();
  out.corrections = icp.corrections();
  return out;
}

}  // namespace gf
