// The acceptance checks of labels, and the exemplar-fits-mesh check (CGAL kept inside this file).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "labels/labels_internal.h"
#include "core/rng_streams.h"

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
  Rng rng(stream::kLabelsCheckPadSurface);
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
// The true meshes of a manifest's samples, each loaded once: `true_mesh` for every sample when given,
// else each sample's own mesh.
class CheckMeshes {
 public:
  CheckMeshes(const std::vector<LabelSample>& samples, const fs::path& manifest_file, const fs::path& true_mesh) {
    if (!true_mesh.empty()) {
      override_tri_ = LoadMesh(true_mesh);
      override_ = std::make_unique<internal::MeshDistance>(override_tri_);
      return;
    }
    for (const auto& s : samples) {
      if (s.mesh.empty()) throw InputError(manifest_file, "sample '" + s.id + "' has no mesh");
      if (!distance_.count(s.mesh)) {
        tri_[s.mesh] = LoadMesh(s.path_of(s.mesh));
        distance_[s.mesh] = std::make_unique<internal::MeshDistance>(tri_[s.mesh]);
      }
    }
  }
  const TriMesh& mesh(const LabelSample& s) const { return override_ ? override_tri_ : tri_.at(s.mesh); }
  const internal::MeshDistance& distance(const LabelSample& s) const {
    return override_ ? *override_ : *distance_.at(s.mesh);
  }

 private:
  std::map<std::string, TriMesh> tri_;
  std::map<std::string, std::unique_ptr<internal::MeshDistance>> distance_;
  TriMesh override_tri_;
  std::unique_ptr<internal::MeshDistance> override_;
};

const nlohmann::json& Augmentation(const LabelSample& s, const fs::path& manifest_file) {
  if (!s.extra.contains("augmentation") || !s.extra["augmentation"].is_object())
    throw InputError(manifest_file, "sample '" + s.id + "' has no augmentation");
  return s.extra["augmentation"];
}

// The unaugmented sample of each (object, camera, source frame): the source view of its augmentations.
std::string SourceKey(const LabelSample& s) {
  return s.object + "/" + s.camera + "/" + std::to_string(JsonIntOr(s.extra, "source_frame", -1));
}
std::map<std::string, size_t> SourceSamples(const std::vector<LabelSample>& samples) {
  std::map<std::string, size_t> source_of;
  for (size_t i = 0; i < samples.size(); ++i)
    if (samples[i].extra.contains("augmentation") && !samples[i].extra["augmentation"].value("augmented", false))
      source_of[SourceKey(samples[i])] = i;
  return source_of;
}

// The figures of one sample.
struct SampleFigures {
  bool augmented = false;
  double label_error = 0;
  double tool_px = -1;  ///< < 0: no source sample to compare with
  double mask_iou = 1;
  double median_depth_error_m = 0;
  std::vector<float> surface_m;  ///< distance of each (strided) depth pixel to the mesh
};

// max |T_cam_grasp - T_cam_obj T_obj_grasp| and |label12 - T_cam_grasp|.
double LabelError(const LabelSample& s, const fs::path& manifest_file) {
  if (!s.T_obj_grasp) throw InputError(manifest_file, "sample '" + s.id + "' has no T_obj_grasp");
  if (s.label12.empty()) throw InputError(manifest_file, "sample '" + s.id + "' has no label12");
  double e = (s.T_cam_grasp.matrix() - (s.T_cam_obj * *s.T_obj_grasp).matrix()).cwiseAbs().maxCoeff();
  const auto want = Label12(s.T_cam_grasp);
  if (s.label12.size() != 12) e = 1e300;
  for (size_t k = 0; k < s.label12.size() && k < 12; ++k) e = std::max(e, std::abs(s.label12[k] - want[k]));
  return e;
}

// The mesh projected through the sample's own intrinsics and pose, against its mask (IoU) and its
// depth (median |depth - mesh depth| over the pixels inside both).
void CompareWithRenderedMesh(const TriMesh& mesh, const LabelSample& s, const cv::Mat& depth, const cv::Mat& mask,
                             SampleFigures* fig) {
  const cv::Mat rendered = RenderMeshDepth(mesh, *s.intrinsics, s.T_cam_obj);
  size_t inter = 0, uni = 0;
  std::vector<double> dz;
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) {
      const bool in_mask = mask.at<uint8_t>(v, u) != 0, in_mesh = rendered.at<float>(v, u) > 0;
      inter += in_mask && in_mesh;
      uni += in_mask || in_mesh;
      const uint16_t z = depth.at<uint16_t>(v, u);
      if (in_mask && in_mesh && z) dz.push_back(std::abs(z * *s.depth_scale - rendered.at<float>(v, u)));
    }
  fig->mask_iou = uni ? double(inter) / uni : 0.0;
  if (!dz.empty()) {
    std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
    fig->median_depth_error_m = dz[dz.size() / 2];
  } else {
    fig->median_depth_error_m = 1e300;
  }
}

SampleFigures CheckSample(const LabelSample& s, const LabelSample* source, const CheckMeshes& meshes,
                          const fs::path& manifest_file, int pixel_stride) {
  for (const auto& [key, missing] : {std::pair<const char*, bool>{"depth", s.depth.empty()},
                                     {"mask", s.mask.empty()},
                                     {"depth_scale", !s.depth_scale},
                                     {"intrinsics", !s.intrinsics}})
    if (missing) throw InputError(manifest_file, "sample '" + s.id + "' has no " + key);
  SampleFigures fig;
  fig.label_error = LabelError(s, manifest_file);
  const PinholeCamera& cam = *s.intrinsics;
  const nlohmann::json& a = Augmentation(s, manifest_file);
  fig.augmented = a.value("augmented", false);
  // Where the tool point was in the source view (the unaugmented sample of the same frame and
  // camera: the source camera's frame, independent of this sample's pose), carried into this
  // sample by the augmentation's homography K R K_src^-1, against this sample's own projection.
  WithJsonErrors(manifest_file, [&] {
    const Eigen::Matrix3d R_sample_source = MatrixFromJson(a.at("R_sample_source"));
    const PinholeCamera src = CameraFromJson(a.at("source_intrinsics"));
    if (!fig.augmented || !source) return 0;
    const Eigen::Vector2d uv_src = src.Project(source->T_cam_grasp.translation());
    const Eigen::Vector3d h =
        cam.K() * R_sample_source * src.K().inverse() * Eigen::Vector3d(uv_src.x(), uv_src.y(), 1);
    fig.tool_px = (h.head<2>() / h.z() - cam.Project(s.T_cam_grasp.translation())).norm();
    return 0;
  });
  const cv::Mat depth = ReadDepthImage(s.path_of(s.depth), cam);
  const cv::Mat mask = ReadMaskImage(s.path_of(s.mask), cam);
  CompareWithRenderedMesh(meshes.mesh(s), s, depth, mask, &fig);
  const internal::MeshDistance& md = meshes.distance(s);
  const Eigen::Isometry3d T_obj_cam = s.T_cam_obj.inverse();
  for (int v = 0; v < depth.rows; v += pixel_stride)
    for (int u = 0; u < depth.cols; u += pixel_stride) {
      const uint16_t z = depth.at<uint16_t>(v, u);
      if (!z) continue;
      fig.surface_m.push_back(static_cast<float>(md(T_obj_cam * cam.Backproject(u, v, z * *s.depth_scale))));
    }
  return fig;
}

LabelsCheck Summarise(const std::vector<SampleFigures>& figs) {
  const size_t n = figs.size();
  LabelsCheck r;
  r.samples = n;
  r.min_mask_iou = n ? 1.0 : 0.0;
  std::vector<float> all;
  for (const auto& f : figs) r.augmented += f.augmented;
  for (const auto& f : figs) {
    r.max_label_error = std::max(r.max_label_error, f.label_error);
    if (f.tool_px >= 0) {
      r.max_tool_point_px = std::max(r.max_tool_point_px, f.tool_px);
      ++r.tool_point_samples;
    }
    r.min_mask_iou = std::min(r.min_mask_iou, f.mask_iou);
    r.max_median_depth_error_m = std::max(r.max_median_depth_error_m, f.median_depth_error_m);
    if (!f.surface_m.empty()) {
      auto d = f.surface_m;
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      if (d[d.size() / 2] > 0.0015) ++r.failed_samples;
    } else {
      ++r.failed_samples;
    }
    if (f.augmented || r.augmented == 0) all.insert(all.end(), f.surface_m.begin(), f.surface_m.end());
  }
  r.surface_points = all.size();
  if (!all.empty()) {
    std::sort(all.begin(), all.end());
    r.median_surface_error_m = all[all.size() / 2];
    r.p95_surface_error_m = all[std::min(all.size() - 1, all.size() * 95 / 100)];
  }
  return r;
}
}  // namespace

LabelsCheck CheckLabels(const fs::path& manifest_file, const fs::path& true_mesh, int pixel_stride, int threads) {
  const std::vector<LabelSample> samples = ReadLabelManifest(manifest_file);
  const CheckMeshes meshes(samples, manifest_file, true_mesh);
  const std::map<std::string, size_t> source_of = SourceSamples(samples);
  std::vector<SampleFigures> figs(samples.size());
  ParallelFor(samples.size(), threads, [&](size_t i) {
    const auto it = source_of.find(SourceKey(samples[i]));
    const LabelSample* source = it != source_of.end() ? &samples[it->second] : nullptr;
    figs[i] = CheckSample(samples[i], source, meshes, manifest_file, pixel_stride);
  });
  return Summarise(figs);
}

}  // namespace gf
