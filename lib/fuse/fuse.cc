#include "fuse/fuse.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/parallel.h"
#include "fuse/pose_refine.h"
#include "io/capture.h"

namespace fs = std::filesystem;

namespace gf {

void FuseOptions::Serialize(OptionsVisitor* v) {
  v->Visit("voxel_m", &voxel_m, "TSDF voxel edge (m)", Above(0));
  v->Visit("truncation_m", &truncation_m, "TSDF truncation distance (m), >= voxel_m; below the thinnest wall", Above(0));
  v->Visit("min_weight", &min_weight, "observations a voxel needs to yield points", Above(0));
  v->Visit("min_depth_m", &min_depth_m, "ignore depth readings nearer than this (m)", AtLeast(0));
  v->Visit("max_depth_m", &max_depth_m, "ignore depth readings farther than this (m), > min_depth_m", Finite());
  v->Visit("mask_erode_px", &mask_erode_px, "pixels eroded off each mask border before fusion", AtLeast(0));
  v->Visit("outlier_neighbors", &outlier_neighbors, "statistical outlier removal: neighbours (0 = off)", AtLeast(0));
  v->Visit("outlier_std_ratio", &outlier_std_ratio, "statistical outlier removal: threshold in std devs", Above(0));
  v->Visit("refine_poses", &refine_poses, "refine each camera's calibration by multi-view ICP (PCL)");
  v->Visit("icp_iterations", &icp_iterations, "ICP iterations per camera and round", AtLeast(1));
  v->Visit("icp_max_distance_m", &icp_max_distance_m, "ICP correspondence distance limit (m)", Above(0));
  v->Visit("icp_sample_m", &icp_sample_m, "point spacing of the clouds ICP aligns (m)", Above(0));
}

std::string FuseOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (truncation_m < voxel_m) return "truncation_m must be >= voxel_m";
  if (!(max_depth_m > min_depth_m)) return "max_depth_m must be > min_depth_m";
  return "";
}

namespace {

struct View {
  int camera = 0;
  cv::Rect roi;
  cv::Mat depth;  ///< CV_32F metres inside roi, 0 = no masked reading
  size_t points = 0;
};

// One frame's masked depth inside its mask's bounding box; with `samples_obj`, also every fourth
// reading as a point in the object frame (for the grid's bounds).
View LoadView(const Capture& capture, size_t index, const FuseOptions& o,
              std::vector<Eigen::Vector3f>* samples_obj) {
  const CaptureFrame& f = capture.frames[index];
  const CaptureCamera& cam = capture.camera(f.camera);
  const fs::path json = capture.dir / "capture.json";
  if (f.mask.empty())
    throw InputError(json, "frame " + std::to_string(index) + " (" + f.depth +
                               ") has no mask: run graspforge segment first");
  const cv::Mat depth = ReadDepthImage(capture.path_of(f.depth), cam.intrinsics);
  cv::Mat mask = ReadMaskImage(capture.path_of(f.mask), cam.intrinsics);
  CheckRgbMatchesDepth(capture, f, depth);
  if (o.mask_erode_px > 0)
    cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, {2 * o.mask_erode_px + 1, 2 * o.mask_erode_px + 1}));
  View view;
  for (size_t k = 0; k < capture.cameras.size(); ++k)
    if (capture.cameras[k].id == f.camera) view.camera = static_cast<int>(k);
  view.roi = cv::boundingRect(mask);
  if (view.roi.area() == 0) return view;
  view.depth = cv::Mat(view.roi.size(), CV_32F, cv::Scalar(0));
  const PinholeCamera& K = cam.intrinsics;
  const Eigen::Isometry3f T_obj_cam = capture.T_cam_obj(f).inverse().cast<float>();
  for (int v = 0; v < view.roi.height; ++v) {
    const uint16_t* d = depth.ptr<uint16_t>(v + view.roi.y) + view.roi.x;
    const uint8_t* m = mask.ptr<uint8_t>(v + view.roi.y) + view.roi.x;
    float* out = view.depth.ptr<float>(v);
    for (int u = 0; u < view.roi.width; ++u) {
      if (!m[u] || !d[u]) continue;
      const double z = d[u] * capture.depth_scale;
      if (z < o.min_depth_m || z > o.max_depth_m) continue;
      out[u] = static_cast<float>(z);
      ++view.points;
      if (samples_obj && ((u | v) & 1) == 0) {
        const float uu = static_cast<float>(u + view.roi.x), vv = static_cast<float>(v + view.roi.y);
        const Eigen::Vector3f p_cam((uu - K.cx) / K.fx * z, (vv - K.cy) / K.fy * z, z);
        samples_obj->push_back(T_obj_cam * p_cam);
      }
    }
  }
  return view;
}

// Frames are read this many at a time: memory holds one chunk's views, never the whole capture's, so
// a capture of any length fuses in the memory of its grid.
constexpr size_t kChunkFrames = 64;

// The trimmed bounds of every frame's point samples without holding them: per axis, only the
// `keep` smallest and largest values seen so far. `keep` is set from the most samples the capture
// can yield (a quarter of each image's pixels), so the value at the trimmed rank is always among them
// and the bounds are exactly those of sorting every sample.
class TrimmedBounds {
 public:
  TrimmedBounds(const Capture& capture, double trim) : trim_(trim) {
    double most = 0;
    for (const auto& f : capture.frames) {
      const PinholeCamera& K = capture.camera(f.camera).intrinsics;
      most += std::ceil(K.width / 2.0) * std::ceil(K.height / 2.0);
    }
    keep_ = static_cast<size_t>(trim * most) + 1;
  }

  void Add(const std::vector<Eigen::Vector3f>& pts) {
    count_ += pts.size();
    for (int k = 0; k < 3; ++k) {
      for (const auto& p : pts) low_[k].push_back(p[k]), high_[k].push_back(p[k]);
      if (low_[k].size() > 2 * keep_ + kPrune) {
        Prune(&low_[k], std::less<float>());
        Prune(&high_[k], std::greater<float>());
      }
    }
  }

  size_t count() const { return count_; }

  // The values at ranks lo and n - 1 - lo of all samples (lo = trim * n), per axis.
  Eigen::AlignedBox3f Box() {
    Eigen::AlignedBox3f box;
    const size_t lo = static_cast<size_t>(trim_ * count_);
    for (int k = 0; k < 3; ++k) {
      std::nth_element(low_[k].begin(), low_[k].begin() + lo, low_[k].end());
      box.min()[k] = low_[k][lo];
      std::nth_element(high_[k].begin(), high_[k].begin() + lo, high_[k].end(), std::greater<float>());
      box.max()[k] = high_[k][lo];
    }
    return box;
  }

 private:
  static constexpr size_t kPrune = 1 << 16;  // values gathered before pruning: amortises nth_element
  template <typename Less>
  void Prune(std::vector<float>* v, Less less) const {
    if (v->size() <= keep_) return;
    std::nth_element(v->begin(), v->begin() + keep_, v->end(), less);
    v->resize(keep_);
  }

  double trim_;
  size_t keep_ = 1, count_ = 0;
  std::vector<float> low_[3], high_[3];
};

// Frames [begin, end) of the capture, read in parallel; with `bounds`, their point samples added to it.
std::vector<View> ReadViews(const Capture& capture, size_t begin, size_t end, const FuseOptions& o, int threads,
                            TrimmedBounds* bounds) {
  std::vector<View> views(end - begin);
  std::vector<std::vector<Eigen::Vector3f>> samples(bounds ? views.size() : 0);
  ParallelFor(views.size(), threads,
              [&](size_t i) { views[i] = LoadView(capture, begin + i, o, bounds ? &samples[i] : nullptr); });
  for (const auto& s : samples) bounds->Add(s);
  return views;
}

// The first pass over the frames: counts the frames and readings into `r`, and the bounds of the
// object (frame by frame, nothing kept but the counts and the bounds' extreme values).
Eigen::AlignedBox3f ScanFrames(const Capture& capture, const FuseOptions& o, int threads, const ProgressFn& progress,
                               FuseResult* r) {
  const size_t n = capture.frames.size();
  const fs::path json = capture.dir / "capture.json";
  // Robust bounds: a few stray pixels must not blow up the grid.
  TrimmedBounds bounds(capture, 1e-4);
  for (size_t begin = 0; begin < n; begin += kChunkFrames) {
    const size_t end = std::min(n, begin + kChunkFrames);
    for (const View& v : ReadViews(capture, begin, end, o, threads, &bounds)) {
      if (v.points == 0) ++r->views_empty;
      r->depth_points += v.points;
    }
    Report(progress, end, n, "read");
  }
  r->views_used = n - r->views_empty;
  if (r->views_used == 0) throw InputError(json, "every mask is empty: nothing to fuse");
  if (bounds.count() < 100)
    throw InputError(json, "only " + std::to_string(bounds.count()) + " masked depth readings: nothing to fuse");
  return bounds.Box();
}

// Multi-view ICP on the cameras' calibration: corrects each capture->cameras[k].T_table_cam in place.
void RefinePoses(const std::vector<View>& views, const FuseOptions& o, int threads, Capture* capture,
                 FuseResult* r) {
  std::vector<RefineView> rv(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    rv[i].camera = views[i].camera;
    rv[i].roi = views[i].roi;
    rv[i].depth = views[i].depth;
  }
  const PoseRefinement pr = RefineCameraPoses(*capture, rv, o, threads);
  for (size_t k = 0; k < capture->cameras.size(); ++k) {
    capture->cameras[k].T_table_cam = pr.corrections[k] * capture->cameras[k].T_table_cam;
    r->camera_corrections.emplace_back(capture->cameras[k].id, pr.corrections[k]);
  }
  r->refined = true;
  r->icp_rmse_before_m = pr.rmse_before_m;
  r->icp_rmse_after_m = pr.rmse_after_m;
}

// The TSDF over the object's (trimmed) bounds: value in [-1, 1] (units of the truncation) and weight
// (observations) per voxel, x fastest.
struct Tsdf {
  Eigen::Vector3f lo;  ///< corner of voxel (0, 0, 0), object frame
  float voxel = 0, mu = 0;
  int nx = 0, ny = 0, nz = 0;
  size_t slice = 0;  ///< voxels per z slice
  std::vector<float> value, weight;
  size_t at(int i, int j, int k) const {
    return static_cast<size_t>(k) * slice + static_cast<size_t>(j) * nx + i;
  }
};

Tsdf MakeTsdf(const Eigen::AlignedBox3f& bounds, const FuseOptions& o) {
  Tsdf g;
  g.voxel = static_cast<float>(o.voxel_m), g.mu = static_cast<float>(o.truncation_m);
  // Bounds from the refined poses are within millimetres of these; the margin covers it.
  const float margin = g.mu + 2 * g.voxel;
  g.lo = bounds.min().array() - margin;
  const Eigen::Vector3f extent = bounds.max() - bounds.min() + Eigen::Vector3f::Constant(2 * margin);
  const Eigen::Vector3i dims = (extent / g.voxel).array().ceil().cast<int>();
  const double voxels = static_cast<double>(dims.x()) * dims.y() * dims.z();
  if (voxels > 4e8)
    throw WorkError("fuse: the object spans " + std::to_string(dims.x()) + "x" + std::to_string(dims.y()) + "x" +
                    std::to_string(dims.z()) + " voxels; increase voxel_m or fix the masks");
  g.nx = dims.x(), g.ny = dims.y(), g.nz = dims.z();
  g.slice = static_cast<size_t>(g.nx) * g.ny;
  g.value.assign(g.slice * g.nz, 0.f);
  g.weight.assign(g.slice * g.nz, 0.f);
  return g;
}

// Voxel-centric integration of frames [first, first + views.size()), one z slice per task: each
// voxel's running average sees the frames in capture order whatever the thread count and however
// the frames are chunked, so the result is deterministic.
void Integrate(const Capture& capture, const std::vector<View>& views, size_t first, int threads, Tsdf* g) {
  struct ViewPose {
    Eigen::Matrix3f R_cam_obj;
    Eigen::Vector3f t_cam_obj;
    float fx, fy, cx, cy;
  };
  const size_t n = views.size();
  std::vector<ViewPose> poses(n);
  for (size_t i = 0; i < n; ++i) {
    const CaptureFrame& frame = capture.frames[first + i];
    const Eigen::Isometry3f T_cam_obj = capture.T_cam_obj(frame).cast<float>();
    const auto& K = capture.camera(frame.camera).intrinsics;
    poses[i] = {T_cam_obj.linear(), T_cam_obj.translation(), static_cast<float>(K.fx), static_cast<float>(K.fy),
                static_cast<float>(K.cx), static_cast<float>(K.cy)};
  }
  const float voxel = g->voxel, mu = g->mu;
  const int nx = g->nx, ny = g->ny;
  ParallelFor(static_cast<size_t>(g->nz), threads, [&](size_t k) {
    float* T = g->value.data() + k * g->slice;
    float* W = g->weight.data() + k * g->slice;
    for (size_t f = 0; f < n; ++f) {
      const View& view = views[f];
      if (view.points == 0) continue;
      const ViewPose& P = poses[f];
      const Eigen::Vector3f dx = P.R_cam_obj.col(0) * voxel, dy = P.R_cam_obj.col(1) * voxel;
      const Eigen::Vector3f p0_obj = g->lo + Eigen::Vector3f(0.5f, 0.5f, k + 0.5f) * voxel;
      const Eigen::Vector3f c0 = P.R_cam_obj * p0_obj + P.t_cam_obj;
      const int rx = view.roi.x, ry = view.roi.y, rw = view.roi.width, rh = view.roi.height;
      for (int j = 0; j < ny; ++j) {
        Eigen::Vector3f c = c0 + dy * static_cast<float>(j);  // voxel (i, j, k) in the camera frame
        for (int i = 0; i < nx; ++i, c += dx) {
          if (c.z() <= 0) continue;
          const float inv = 1.f / c.z();
          const int u = static_cast<int>(std::floor(P.fx * c.x() * inv + P.cx + 0.5f)) - rx;
          const int v = static_cast<int>(std::floor(P.fy * c.y() * inv + P.cy + 0.5f)) - ry;
          if (u < 0 || v < 0 || u >= rw || v >= rh) continue;
          const float d = view.depth.at<float>(v, u);
          if (d == 0.f) continue;
          const float sdf = d - c.z();
          if (sdf < -mu) continue;
          const float obs = std::min(1.f, sdf / mu);
          const size_t idx = static_cast<size_t>(j) * nx + i;
          const float w = W[idx];
          T[idx] = (T[idx] * w + obs) / (w + 1.f);
          W[idx] = w + 1.f;
        }
      }
    }
  });
}

// Integrates the frames chunk by chunk, each read again (the first pass kept none of them).
void IntegrateFrames(const Capture& capture, const FuseOptions& o, int threads, const ProgressFn& progress,
                     Tsdf* g) {
  const size_t n = capture.frames.size();
  for (size_t begin = 0; begin < n; begin += kChunkFrames) {
    const size_t end = std::min(n, begin + kChunkFrames);
    Integrate(capture, ReadViews(capture, begin, end, o, threads, nullptr), begin, threads, g);
    Report(progress, end, n, "integrate");
  }
}

// Zero crossings along the grid edges between two well observed, untruncated voxels, with the
// interpolated TSDF gradient as normal; points in slab (z) order.
pcl::PointCloud<pcl::PointNormal>::Ptr ExtractSurface(const Tsdf& g, const FuseOptions& o, int threads) {
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  const std::vector<float>& tsdf = g.value;
  const std::vector<float>& weight = g.weight;
  const float min_w = static_cast<float>(o.min_weight);
  auto gradient = [&](int i, int j, int k, Eigen::Vector3f* grad) {
    const int ijk[3] = {i, j, k};
    const int lim[3] = {nx, ny, nz};
    for (int a = 0; a < 3; ++a) {
      int lo_ijk[3] = {i, j, k}, hi_ijk[3] = {i, j, k};
      lo_ijk[a] = std::max(0, ijk[a] - 1);
      hi_ijk[a] = std::min(lim[a] - 1, ijk[a] + 1);
      const size_t a0 = g.at(lo_ijk[0], lo_ijk[1], lo_ijk[2]), a1 = g.at(hi_ijk[0], hi_ijk[1], hi_ijk[2]);
      if (weight[a0] <= 0 || weight[a1] <= 0 || hi_ijk[a] == lo_ijk[a]) return false;
      (*grad)[a] = (tsdf[a1] - tsdf[a0]) / static_cast<float>(hi_ijk[a] - lo_ijk[a]);
    }
    return true;
  };
  const float max_jump = 3.f * g.voxel / g.mu;
  std::vector<std::vector<Eigen::Matrix<float, 6, 1>>> slabs(static_cast<size_t>(nz));
  ParallelFor(static_cast<size_t>(nz), threads, [&](size_t kk) {
    const int k = static_cast<int>(kk);
    auto& out = slabs[kk];
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const size_t a = g.at(i, j, k);
        if (weight[a] < min_w) continue;
        const float t0 = tsdf[a];
        if (std::abs(t0) >= 1.f) continue;
        for (int axis = 0; axis < 3; ++axis) {
          const int i1 = i + (axis == 0), j1 = j + (axis == 1), k1 = k + (axis == 2);
          if (i1 >= nx || j1 >= ny || k1 >= nz) continue;
          const size_t b = g.at(i1, j1, k1);
          if (weight[b] < min_w) continue;
          const float t1 = tsdf[b];
          if (std::abs(t1) >= 1.f || (t0 > 0) == (t1 > 0) || std::abs(t0 - t1) > max_jump) continue;
          const float s = t0 / (t0 - t1);
          Eigen::Vector3f g0, g1;
          if (!gradient(i, j, k, &g0) || !gradient(i1, j1, k1, &g1)) continue;
          Eigen::Vector3f grad = (1 - s) * g0 + s * g1;
          if (!(grad.norm() > 1e-6f)) continue;
          Eigen::Matrix<float, 6, 1> pn;
          pn.head<3>() = g.lo + (Eigen::Vector3f(i, j, k) + Eigen::Vector3f::Constant(0.5f)) * g.voxel;
          pn[axis] += s * g.voxel;
          pn.tail<3>() = grad.normalized();
          out.push_back(pn);
        }
      }
    }
  });
  pcl::PointCloud<pcl::PointNormal>::Ptr pc(new pcl::PointCloud<pcl::PointNormal>);
  for (const auto& s : slabs)
    for (const auto& pn : s) {
      pcl::PointNormal p;
      p.getVector3fMap() = pn.head<3>();
      p.getNormalVector3fMap() = pn.tail<3>();
      p.curvature = 0;
      pc->push_back(p);
    }
  return pc;
}

// Statistical outlier removal (when enabled) into the result's cloud and bounds.
void KeepInliers(const pcl::PointCloud<pcl::PointNormal>::Ptr& pc, const FuseOptions& o, FuseResult* r) {
  pcl::PointCloud<pcl::PointNormal> kept;
  if (o.outlier_neighbors > 0) {
    pcl::StatisticalOutlierRemoval<pcl::PointNormal> sor;
    sor.setInputCloud(pc);
    sor.setMeanK(o.outlier_neighbors);
    sor.setStddevMulThresh(o.outlier_std_ratio);
    sor.filter(kept);
  } else {
    kept = *pc;
  }
  r->outliers_removed = pc->size() - kept.size();
  r->cloud.points.resize(static_cast<Eigen::Index>(kept.size()), 3);
  r->cloud.normals.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i) {
    r->cloud.points.row(static_cast<Eigen::Index>(i)) = kept[i].getVector3fMap().cast<double>().transpose();
    r->cloud.normals.row(static_cast<Eigen::Index>(i)) = kept[i].getNormalVector3fMap().cast<double>().transpose();
    r->bounds.extend(r->cloud.points.row(static_cast<Eigen::Index>(i)).transpose());
  }
}

}  // namespace

FuseResult FuseCapture(const Capture& input, const FuseOptions& o, int threads, const ProgressFn& progress) {
  if (auto why = o.Check(); !why.empty()) throw UsageError("fuse options: " + why);
  Capture capture = input;
  // The ICP corrects each camera's turntable calibration, which a frame with its own pose ignores.
  if (o.refine_poses && capture.has_frame_poses())
    throw InputError(capture.dir / "capture.json",
                     "refine_poses corrects each camera's T_table_cam, but its frames carry their own T_cam_obj");
  FuseResult r;
  Tsdf tsdf = MakeTsdf(ScanFrames(capture, o, threads, progress, &r), o);
  r.grid = Eigen::Vector3i(tsdf.nx, tsdf.ny, tsdf.nz);
  if (o.refine_poses) {
    // ICP aligns every view with the others: this one option holds all of them at once.
    const std::vector<View> views = ReadViews(capture, 0, capture.frames.size(), o, threads, nullptr);
    RefinePoses(views, o, threads, &capture, &r);
    Integrate(capture, views, 0, threads, &tsdf);
  } else {
    IntegrateFrames(capture, o, threads, progress, &tsdf);
  }
  const pcl::PointCloud<pcl::PointNormal>::Ptr pc = ExtractSurface(tsdf, o, threads);
  if (pc->size() < 10) throw WorkError("fuse: no surface came out of the TSDF (check masks and poses)");
  KeepInliers(pc, o, &r);
  return r;
}

std::vector<double> NearestPointDistances(const Eigen::MatrixX3d& queries, const Eigen::MatrixX3d& points,
                                          int threads) {
  std::vector<double> d(static_cast<size_t>(queries.rows()), std::numeric_limits<double>::infinity());
  if (points.rows() == 0) return d;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    pc->push_back(pcl::PointXYZ(static_cast<float>(points(i, 0)), static_cast<float>(points(i, 1)),
                                static_cast<float>(points(i, 2))));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(pc);
  const size_t n = d.size(), block = 4096;
  ParallelFor((n + block - 1) / block, threads, [&](size_t b) {
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (size_t i = b * block; i < std::min(n, (b + 1) * block); ++i) {
      const Eigen::Index r = static_cast<Eigen::Index>(i);
      const pcl::PointXYZ q(static_cast<float>(queries(r, 0)), static_cast<float>(queries(r, 1)),
                            static_cast<float>(queries(r, 2)));
      if (tree.nearestKSearch(q, 1, idx, d2) == 1) {
        const Eigen::Vector3d p = points.row(idx[0]).transpose();
        d[i] = (p - queries.row(r).transpose()).norm();
      }
    }
  });
  return d;
}

}  // namespace gf
