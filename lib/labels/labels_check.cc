// The acceptance checks of labels, and the exemplar-fits-mesh check (CGAL kept inside this file).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/mesh_io.h"
#include "labels/labels_internal.h"

namespace fs = std::filesystem;

namespace gf {
namespace internal {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
}  // namespace

struct MeshDistance::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
};

MeshDistance::MeshDistance(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  auto P = [&](int i) { return Kernel::Point_3(mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2)); };
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Triangle t(P(mesh.F(f, 0)), P(mesh.F(f, 1)), P(mesh.F(f, 2)));
    if (!t.is_degenerate()) impl_->triangles.push_back(t);
  }
  if (impl_->triangles.empty()) throw ValueError("mesh has no triangles");
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
  // The search structure is built lazily: build it now, before any concurrent query.
  (void)impl_->tree.squared_distance(Kernel::Point_3(0, 0, 0));
}

MeshDistance::~MeshDistance() = default;

double MeshDistance::operator()(const Eigen::Vector3d& p) const {
  return std::sqrt(impl_->tree.squared_distance(Kernel::Point_3(p.x(), p.y(), p.z())));
}

void CheckExemplarFitsMesh(const ExemplarFile& exemplar, const fs::path& exemplar_file, const TriMesh& mesh,
                           const GripperModel& gripper, double tolerance_m) {
  // The surface under the pads, from dense area-weighted samples in the tool frame.
  Rng rng(0x1abe15);
  const auto pts = SampleSurface(mesh, 40000, &rng);
  const Eigen::Isometry3d T_grasp_obj = exemplar.grasp.T_obj_grasp.inverse();
  const double w = exemplar.grasp.width_m;
  const double reach = (w > 0 ? 0.5 * w : 0.5 * gripper.stroke_max_m) + 2 * tolerance_m;
  double ymin = 1e300, ymax = -1e300;
  size_t n = 0;
  for (const auto& pf : pts) {
    const Eigen::Vector3d p = T_grasp_obj * pf.cast<double>();
    if (std::abs(p.x()) > 0.5 * gripper.pad_width_m || std::abs(p.z()) > 0.5 * gripper.pad_length_m ||
        std::abs(p.y()) > reach)
      continue;
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
    ++n;
  }
  const std::string what = exemplar.object.empty() ? std::string("the exemplar")
                                                   : "the exemplar (of '" + exemplar.object + "')";
  if (n == 0)
    throw InputError(exemplar_file, what + " grasps nothing of this mesh: no surface between its pads");
  if (w > 0 && (std::abs(ymax - 0.5 * w) > tolerance_m || std::abs(ymin + 0.5 * w) > tolerance_m)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  " does not fit this mesh: its pads are %.1f mm apart but the surface between them spans "
                  "%.1f mm (%.1f to %.1f mm)",
                  1e3 * w, 1e3 * (ymax - ymin), 1e3 * ymin, 1e3 * ymax);
    throw InputError(exemplar_file, what + buf);
  }
}

}  // namespace internal

namespace {
/// Depth (m, 0 = background) of `mesh` seen through `cam` at pose T_cam_obj: a z-buffer over pixel
/// centres, depth interpolated perspective-correctly. Independent of how the labels stage warped its
/// images: it uses only the sample's own intrinsics and pose.
cv::Mat RenderMeshDepth(const TriMesh& mesh, const PinholeCamera& cam, const Eigen::Isometry3d& T_cam_obj) {
  cv::Mat depth(cam.height, cam.width, CV_32F, cv::Scalar(0));
  std::vector<Eigen::Vector3d> p_cam(mesh.num_vertices());
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) p_cam[i] = T_cam_obj * mesh.vertex(i);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d& a = p_cam[mesh.F(f, 0)];
    const Eigen::Vector3d& b = p_cam[mesh.F(f, 1)];
    const Eigen::Vector3d& c = p_cam[mesh.F(f, 2)];
    if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
    const Eigen::Vector2d A = cam.Project(a), B = cam.Project(b), C = cam.Project(c);
    const double area = (B - A).x() * (C - A).y() - (C - A).x() * (B - A).y();
    if (area == 0) continue;
    const int u0 = std::max(0, int(std::ceil(std::min({A.x(), B.x(), C.x()}))));
    const int u1 = std::min(cam.width - 1, int(std::floor(std::max({A.x(), B.x(), C.x()}))));
    const int v0 = std::max(0, int(std::ceil(std::min({A.y(), B.y(), C.y()}))));
    const int v1 = std::min(cam.height - 1, int(std::floor(std::max({A.y(), B.y(), C.y()}))));
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector2d P(u, v);
        const double wa = ((B - P).x() * (C - P).y() - (C - P).x() * (B - P).y()) / area;
        const double wb = ((C - P).x() * (A - P).y() - (A - P).x() * (C - P).y()) / area;
        const double wc = 1 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const float z = static_cast<float>(1.0 / (wa / a.z() + wb / b.z() + wc / c.z()));
        float& d = depth.at<float>(v, u);
        if (d == 0 || z < d) d = z;
      }
  }
  return depth;
}

Eigen::Matrix3d MatrixFromJson(const nlohmann::json& j) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = j.at(r).at(c).get<double>();
  return R;
}
}  // namespace

LabelsCheck CheckLabels(const fs::path& manifest_file, const fs::path& true_mesh, int pixel_stride, int threads) {
  const fs::path dir = manifest_file.parent_path();
  const auto samples = ReadManifest(manifest_file);
  std::map<std::string, std::unique_ptr<internal::MeshDistance>> meshes;
  std::map<std::string, TriMesh> mesh_files;
  std::unique_ptr<internal::MeshDistance> override_mesh;
  TriMesh override_tri;
  if (!true_mesh.empty()) {
    override_tri = LoadMesh(true_mesh);
    override_mesh = std::make_unique<internal::MeshDistance>(override_tri);
  }
  for (const auto& s : samples) {
    if (override_mesh) break;
    const std::string m = s.value("mesh", "");
    if (m.empty()) throw InputError(manifest_file, "sample '" + s["id"].get<std::string>() + "' has no mesh");
    if (!meshes.count(m)) {
      mesh_files[m] = LoadMesh(dir / m);
      meshes[m] = std::make_unique<internal::MeshDistance>(mesh_files[m]);
    }
  }
  const size_t n = samples.size();
  // The unaugmented sample of each (object, camera, source frame): the source view of its augmentations.
  std::map<std::string, size_t> source_of;
  const auto source_key = [](const nlohmann::json& s) {
    return s.value("object", "") + "/" + s.value("camera", "") + "/" +
           std::to_string(s.value("source_frame", -1));
  };
  for (size_t i = 0; i < n; ++i)
    if (samples[i].contains("augmentation") && !samples[i]["augmentation"].value("augmented", false))
      source_of[source_key(samples[i])] = i;
  std::vector<std::vector<float>> dist(n);
  std::vector<double> label_err(n, 0), tool_px(n, -1), mask_iou(n, 1), depth_err(n, 0);
  std::vector<char> augmented(n, 0);
  ParallelFor(n, threads, [&](size_t i) {
    const auto& s = samples[i];
    WithJsonErrors(manifest_file, [&] {
      const Eigen::Isometry3d T_cam_obj = TransformFromJson(s.at("T_cam_obj"));
      const Eigen::Isometry3d T_cam_grasp = TransformFromJson(s.at("T_cam_grasp"));
      const Eigen::Isometry3d T_obj_grasp = TransformFromJson(s.at("T_obj_grasp"));
      double e = (T_cam_grasp.matrix() - (T_cam_obj * T_obj_grasp).matrix()).cwiseAbs().maxCoeff();
      const auto l12 = s.at("label12").get<std::vector<double>>();
      const auto want = Label12(T_cam_grasp);
      if (l12.size() != 12) e = 1e300;
      for (size_t k = 0; k < l12.size() && k < 12; ++k) e = std::max(e, std::abs(l12[k] - want[k]));
      label_err[i] = e;
      const PinholeCamera cam = CameraFromJson(s.at("intrinsics"));
      const auto& a = s.at("augmentation");
      augmented[i] = a.value("augmented", false);
      const Eigen::Matrix3d R = MatrixFromJson(a.at("R_sample_source"));
      const PinholeCamera src = CameraFromJson(a.at("source_intrinsics"));
      // Where the tool point was in the source view (the unaugmented sample of the same frame and
      // camera: the source camera's frame, independent of this sample's pose), carried into this
      // sample by the augmentation's homography K R K_src^-1, against this sample's own projection.
      if (const auto it = source_of.find(source_key(s)); augmented[i] && it != source_of.end()) {
        const Eigen::Vector3d p_src = TransformFromJson(samples[it->second].at("T_cam_grasp")).translation();
        const Eigen::Vector2d uv_src = src.Project(p_src);
        const Eigen::Vector3d h = cam.K() * R * src.K().inverse() * Eigen::Vector3d(uv_src.x(), uv_src.y(), 1);
        tool_px[i] = (h.head<2>() / h.z() - cam.Project(T_cam_grasp.translation())).norm();
      }
      const cv::Mat depth = ReadDepthImage(dir / s.at("depth").get<std::string>(), cam);
      const cv::Mat mask = ReadMaskImage(dir / s.at("mask").get<std::string>(), cam);
      const double scale = s.at("depth_scale").get<double>();
      const internal::MeshDistance& md = override_mesh ? *override_mesh : *meshes.at(s.at("mesh").get<std::string>());
      // The mesh projected through the sample's own intrinsics and pose, against its mask and depth.
      const cv::Mat rendered =
          RenderMeshDepth(override_mesh ? override_tri : mesh_files.at(s.at("mesh").get<std::string>()), cam, T_cam_obj);
      size_t inter = 0, uni = 0;
      std::vector<double> dz;
      for (int v = 0; v < mask.rows; ++v)
        for (int u = 0; u < mask.cols; ++u) {
          const bool in_mask = mask.at<uint8_t>(v, u) != 0, in_mesh = rendered.at<float>(v, u) > 0;
          inter += in_mask && in_mesh;
          uni += in_mask || in_mesh;
          const uint16_t z = depth.at<uint16_t>(v, u);
          if (in_mask && in_mesh && z) dz.push_back(std::abs(z * scale - rendered.at<float>(v, u)));
        }
      mask_iou[i] = uni ? double(inter) / uni : 0.0;
      if (!dz.empty()) {
        std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
        depth_err[i] = dz[dz.size() / 2];
      } else {
        depth_err[i] = 1e300;
      }
      const Eigen::Isometry3d T_obj_cam = T_cam_obj.inverse();
      for (int v = 0; v < depth.rows; v += pixel_stride)
        for (int u = 0; u < depth.cols; u += pixel_stride) {
          const uint16_t z = depth.at<uint16_t>(v, u);
          if (!z) continue;
          dist[i].push_back(static_cast<float>(md(T_obj_cam * cam.Backproject(u, v, z * scale))));
        }
      return 0;
    });
  });
  LabelsCheck r;
  r.samples = n;
  r.min_mask_iou = n ? 1.0 : 0.0;
  std::vector<float> all;
  for (size_t i = 0; i < n; ++i) r.augmented += augmented[i];
  for (size_t i = 0; i < n; ++i) {
    r.max_label_error = std::max(r.max_label_error, label_err[i]);
    if (tool_px[i] >= 0) {
      r.max_tool_point_px = std::max(r.max_tool_point_px, tool_px[i]);
      ++r.tool_point_samples;
    }
    r.min_mask_iou = std::min(r.min_mask_iou, mask_iou[i]);
    r.max_median_depth_error_m = std::max(r.max_median_depth_error_m, depth_err[i]);
    if (!dist[i].empty()) {
      auto d = dist[i];
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      if (d[d.size() / 2] > 0.0015) ++r.failed_samples;
    } else {
      ++r.failed_samples;
    }
    if (augmented[i] || r.augmented == 0) all.insert(all.end(), dist[i].begin(), dist[i].end());
  }
  r.surface_points = all.size();
  if (!all.empty()) {
    std::sort(all.begin(), all.end());
    r.median_surface_error_m = all[all.size() / 2];
    r.p95_surface_error_m = all[std::min(all.size() - 1, all.size() * 95 / 100)];
  }
  return r;
}

}  // namespace gf
