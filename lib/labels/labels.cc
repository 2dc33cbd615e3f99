#include "labels/labels.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/stored_path.h"
#include "core/surface_sampling.h"
#include "core/transform.h"
#include "gripper/gripper.h"
#include "gripper/gripper_drawing.h"
#include "io/capture.h"
#include "io/grasp_file.h"
#include "io/png_writer.h"
#include "io/symmetries.h"
#include "labels/labels_internal.h"

namespace fs = std::filesystem;

namespace gf {

void AugmentOptions::Serialize(OptionsVisitor* v) {
  v->Visit("pan_deg", &pan_deg, "virtual camera pan (about +y) drawn in [-pan_deg, pan_deg]", InRange(0, 60));
  v->Visit("tilt_deg", &tilt_deg, "virtual camera tilt (about +x) drawn in [-tilt_deg, tilt_deg]", InRange(0, 60));
  v->Visit("roll_deg", &roll_deg, "roll about the optical axis drawn in [-roll_deg, roll_deg]", InRange(0, 180));
  v->Visit("scale_min", &scale_min, "object size relative to the unaugmented crop, lower bound", Above(0));
  v->Visit("scale_max", &scale_max, "object size relative to the unaugmented crop, upper bound, >= scale_min", Above(0));
  v->Visit("shift", &shift,
           "object centre offset from the image centre drawn in [-shift, shift] * size per axis", InRange(0, 0.5));
  v->Visit("gain_min", &gain_min, "grayscale gain lower bound", Above(0));
  v->Visit("gain_max", &gain_max, "grayscale gain upper bound, >= gain_min", Above(0));
  v->Visit("bias", &bias, "grayscale bias drawn in [-bias, bias] grey levels", AtLeast(0));
  v->Visit("gray_noise", &gray_noise, "sigma of per-pixel grayscale noise (grey levels)", AtLeast(0));
  v->Visit("depth_noise_m", &depth_noise_m, "sigma of per-pixel depth noise (m)", InRange(0, 0.01));
  v->Visit("max_redraws", &max_redraws,
           "draws per sample before a range that keeps the object out of view is an error", AtLeast(1));
}

std::string AugmentOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (!(scale_max >= scale_min)) return "augmentation needs scale_min <= scale_max";
  if (!(gain_max >= gain_min)) return "augmentation needs gain_min <= gain_max";
  return {};
}

void LabelsOptions::Serialize(OptionsVisitor* v) {
  v->Visit("size", &size, "network input width and height (px)", InRange(16, 4096));
  v->Visit("crop_margin", &crop_margin, "unaugmented crop = the object's extent * (1 + margin)", InRange(0, 10));
  v->VisitEnum("mask", &mask, "object masks: capture (the frames' mask/, from segment) or truth (capture/truth/)",
           kLabelMasksNames);
  v->VisitEnum("split", &split,
           "auto (training object: views split train/val by val_fraction), train (all train), test (held out)",
           kLabelSplitNames);
  v->Visit("val_fraction", &val_fraction, "fraction of a training object's views in val with split auto", InRangeBelow(0, 1));
  v->Visit("augment", &augment, "augmented samples per view, besides the unaugmented one", InRange(0, 1000));
  v->Visit("augmentation", &augmentation, "ranges of the augmentation");
  v->Visit("depth_scale", &depth_scale, "metres per unit of the written 16-bit depth", InRangeAbove(0, 0.01));
  v->Visit("depth_discontinuity_m", &depth_discontinuity_m,
           "depth steps larger than this (m) are not interpolated across", Above(0));
  v->Visit("srnet_points", &srnet_points, "points sampled on the mesh for the SRNet target", AtLeast(1));
  v->Visit("contact_sheet_tiles", &contact_sheet_tiles, "samples shown on the contact sheet", AtLeast(0));
  v->Visit("contact_sheet_columns", &contact_sheet_columns, "columns of the contact sheet", AtLeast(1));
  v->Visit("exemplar_tolerance_m", &exemplar_tolerance_m,
           "largest distance from the mesh surface of the exemplar's pad contacts (m)", Above(0));
  v->Visit("object", &object, "object name; empty = the exemplar's");
  v->Visit("mesh", &mesh, "how to read --mesh");
}

std::string LabelsOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (auto why = augmentation.Check(); !why.empty()) return why;
  if (auto why = mesh.Check(); !why.empty()) return "mesh." + why;
  return {};
}

CropOptions CropOptionsOf(const LabelsOptions& o) {
  CropOptions c;
  c.size = o.size;
  c.margin = o.crop_margin;
  c.depth_scale = o.depth_scale;
  c.depth_discontinuity_m = o.depth_discontinuity_m;
  return c;
}

std::vector<double> Label12(const Eigen::Isometry3d& T_cam_grasp) {
  const Eigen::Vector3d& t = T_cam_grasp.translation();
  std::vector<double> l = {t.x(), t.y(), t.z()};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) l.push_back(T_cam_grasp.linear()(r, c));
  return l;
}

namespace {

nlohmann::json MatrixToJson(const Eigen::Matrix3d& R) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({R(r, 0), R(r, 1), R(r, 2)});
  return j;
}

// Approximately standard normal: Irwin-Hall sum of four 16-bit uniforms from one 64-bit draw,
// rescaled to unit variance. Per-pixel noise needs speed far more than Gaussian tails.
inline double FastNormal(Rng* rng) {
  const uint64_t x = rng->Next();
  const double s = double(x & 0xffff) + double((x >> 16) & 0xffff) + double((x >> 32) & 0xffff) +
                   double(x >> 48);
  return (s / 65536.0 - 2.0) * 1.7320508075688772;
}

}  // namespace

namespace internal {

bool DrawSampleView(const std::vector<cv::Point>& hull_source, const PinholeCamera& source,
                    const LabelsOptions& o, bool augmented, Rng* rng, SampleDraw* out) {
  SampleDraw d;
  d.augmented = augmented;
  if (augmented) {
    const auto& a = o.augmentation;
    d.pan_deg = rng->Uniform(-a.pan_deg, a.pan_deg);
    d.tilt_deg = rng->Uniform(-a.tilt_deg, a.tilt_deg);
    d.roll_deg = rng->Uniform(-a.roll_deg, a.roll_deg);
    d.scale = rng->Uniform(a.scale_min, a.scale_max);
    d.shift = {rng->Uniform(-a.shift, a.shift), rng->Uniform(-a.shift, a.shift)};
    d.gain = rng->Uniform(a.gain_min, a.gain_max);
    d.bias = rng->Uniform(-a.bias, a.bias);
    d.gray_noise = a.gray_noise;
    d.depth_noise_m = a.depth_noise_m;
    d.noise_seed = rng->Next();
  }
  const double k = M_PI / 180.0;
  d.view.R_sample_source = (Eigen::AngleAxisd(d.roll_deg * k, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(d.tilt_deg * k, Eigen::Vector3d::UnitX()) *
                            Eigen::AngleAxisd(d.pan_deg * k, Eigen::Vector3d::UnitY()))
                               .toRotationMatrix();
  if (!FrameCrop(hull_source, source, d.view.R_sample_source, CropOptionsOf(o), d.scale, d.shift, &d.view))
    return false;
  *out = d;
  return true;
}

nlohmann::json DrawToJson(const SampleDraw& d, const PinholeCamera& source, int redraws) {
  return {{"augmented", d.augmented},
          {"pan_deg", d.pan_deg},
          {"tilt_deg", d.tilt_deg},
          {"roll_deg", d.roll_deg},
          {"R_sample_source", MatrixToJson(d.view.R_sample_source)},
          {"scale", d.scale},
          {"shift", {d.shift.x(), d.shift.y()}},
          {"gain", d.gain},
          {"bias", d.bias},
          {"gray_noise", d.gray_noise},
          {"depth_noise_m", d.depth_noise_m},
          {"noise_seed", d.noise_seed},
          {"redraws", redraws},
          {"source_intrinsics", CameraToJson(source)}};
}

void ApplyPhotometric(const SampleDraw& d, double depth_scale_out, cv::Mat* gray, cv::Mat* depth,
                      const cv::Mat& mask) {
  if (!d.augmented) return;
  Rng rng(d.noise_seed);
  const double depth_sigma_units = d.depth_noise_m / depth_scale_out;
  for (int v = 0; v < gray->rows; ++v) {
    uint8_t* g = gray->ptr<uint8_t>(v);
    uint16_t* z = depth->ptr<uint16_t>(v);
    const uint8_t* m = mask.ptr<uint8_t>(v);
    for (int u = 0; u < gray->cols; ++u) {
      if (!m[u]) continue;
      const double gv = d.gain * g[u] + d.bias + (d.gray_noise > 0 ? d.gray_noise * FastNormal(&rng) : 0.0);
      // Keep masked pixels > 0 so that the object stays distinguishable from the masked background.
      g[u] = static_cast<uint8_t>(std::clamp(gv + 0.5, 1.0, 255.0));
      if (z[u] && depth_sigma_units > 0)
        z[u] = static_cast<uint16_t>(std::clamp(z[u] + depth_sigma_units * FastNormal(&rng) + 0.5, 1.0, 65535.0));
    }
  }
}

std::vector<Eigen::Vector3f> SampleSurface(const TriMesh& mesh, int n, Rng* rng) {
  const SurfaceSampler sampler(mesh);
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(n);
  for (int i = 0; i < n; ++i) pts.push_back(sampler.Draw(rng, TrianglePoint::kSqrt).p.cast<float>());
  return pts;
}

}  // namespace internal

namespace {

struct FramePaths {
  fs::path rgb, depth, mask;
};

fs::path ResolveTruthMask(const Capture& c, size_t index) {
  const CaptureFrame& f = c.frames[index];
  // render lists them as capture.json "truth": {"masks": [one per frame]}.
  if (c.extra.contains("truth") && c.extra["truth"].is_object() && c.extra["truth"].contains("masks")) {
    const auto& masks = c.extra["truth"]["masks"];
    if (masks.is_array() && masks.size() == c.frames.size() && masks[index].is_string())
      return c.dir / masks[index].get<std::string>();
  }
  const fs::path truth = c.dir / "truth";
  const std::string base = fs::path(!f.mask.empty() ? f.mask : f.depth).filename().string();
  std::vector<fs::path> tries;
  if (!f.mask.empty()) tries.push_back(truth / f.mask);
  tries.push_back(truth / "mask" / base);
  tries.push_back(truth / "masks" / base);
  tries.push_back(truth / base);
  std::error_code ec;
  for (const auto& t : tries)
    if (fs::is_regular_file(t, ec)) return t;
  return tries.front();
}

// A turntable capture has every camera at every step: a gap in a camera's angles, or cameras with
// different counts, means frames are missing.
void CheckFramesComplete(const Capture& c) {
  if (c.has_frame_poses()) return;  // posed frames (a BOP scene): no turntable steps to miss
  const fs::path file = c.dir / "capture.json";
  std::map<std::string, std::vector<double>> angles;
  for (const auto& f : c.frames) {
    double a = std::fmod(f.turntable_deg, 360.0);
    if (a < 0) a += 360.0;
    angles[f.camera].push_back(a);
  }
  size_t count = 0;
  std::string first;
  for (auto& [cam, a] : angles) {
    std::sort(a.begin(), a.end());
    for (size_t i = 1; i < a.size(); ++i)
      if (a[i] - a[i - 1] < 1e-6)
        throw InputError(file, "camera '" + cam + "' has two frames at " + std::to_string(a[i]) + " deg");
    if (a.size() >= 3) {
      double step = 1e300;
      for (size_t i = 1; i < a.size(); ++i) step = std::min(step, a[i] - a[i - 1]);
      for (size_t i = 1; i < a.size(); ++i)
        if (a[i] - a[i - 1] > 1.5 * step) {
          std::ostringstream s;
          s << "missing frames: camera '" << cam << "' jumps from " << a[i - 1] << " to " << a[i]
            << " deg (steps of " << step << " deg)";
          throw InputError(file, s.str());
        }
    }
    if (first.empty()) {
      first = cam;
      count = a.size();
    } else if (a.size() != count) {
      throw InputError(file, "missing frames: camera '" + cam + "' has " + std::to_string(a.size()) +
                                 " frames but camera '" + first + "' has " + std::to_string(count));
    }
  }
  for (const auto& cam : c.cameras)
    if (!angles.count(cam.id)) throw InputError(file, "missing frames: camera '" + cam.id + "' has none");
  // A rendered capture says how many steps its rig made.
  if (c.extra.contains("rig") && c.extra["rig"].is_object() && c.extra["rig"].contains("steps") &&
      c.extra["rig"]["steps"].is_number_integer()) {
    const size_t steps = c.extra["rig"]["steps"].get<size_t>();
    for (const auto& [cam, a] : angles)
      if (a.size() != steps)
        throw InputError(file, "missing frames: camera '" + cam + "' has " + std::to_string(a.size()) +
                                   " frames but the rig made " + std::to_string(steps) + " steps");
  }
}

void WriteNpyPoints(const fs::path& file, const std::vector<Eigen::Vector3f>& points) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(points.size()) +
                       ", 3), }";
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string bytes("\x93NUMPY\x01\x00", 8);
  const uint16_t len = static_cast<uint16_t>(header.size());
  bytes.push_back(static_cast<char>(len & 0xff));
  bytes.push_back(static_cast<char>(len >> 8));
  bytes += header;
  const size_t off = bytes.size();
  bytes.resize(off + points.size() * 12);
  for (size_t i = 0; i < points.size(); ++i) std::memcpy(&bytes[off + 12 * i], points[i].data(), 12);
  WriteFileAtomic(file, bytes);
}

// Which object the labels are of: flags, exemplar and capture must agree. The capture's object is its
// own "object" key, else the folder of the <object>/capture layout (docs/formats.md: one folder per
// object), which --set object=NAME overrides.
std::string ResolveObjectName(const Capture& capture, const ExemplarFile& exemplar, const fs::path& exemplar_file,
                              const LabelsOptions& o) {
  std::string capture_object, capture_object_from;
  const fs::path capture_abs = fs::absolute(capture.dir).lexically_normal();
  if (capture.extra.contains("object") && capture.extra["object"].is_string()) {
    capture_object = capture.extra["object"].get<std::string>();
    capture_object_from = "capture.json";
  } else if (o.object.empty() && capture_abs.filename() == "capture") {
    capture_object = capture_abs.parent_path().filename().string();
    capture_object_from = "its folder; --set object=NAME to override";
  }
  std::string object = !o.object.empty() ? o.object : !exemplar.object.empty() ? exemplar.object : capture_object;
  if (object.empty()) object = capture_abs.parent_path().filename().string();
  if (object.empty()) throw InputError(exemplar_file, "no object name (set --set object=NAME)");
  if (!exemplar.object.empty() && exemplar.object != object)
    throw InputError(exemplar_file, "exemplar is for object '" + exemplar.object + "' but the labels are for '" +
                                        object + "'");
  if (!capture_object.empty() && capture_object != object)
    throw InputError(exemplar_file, "exemplar is for object '" + object + "' but the capture is of '" +
                                        capture_object + "' (from " + capture_object_from + ")");
  for (char ch : object)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
      throw InputError(exemplar_file, "object name '" + object + "' has characters other than [A-Za-z0-9_.-]");
  return object;
}

fs::path ResolveMeshFile(const fs::path& mesh_arg, const Capture& capture) {
  if (!mesh_arg.empty()) return mesh_arg;
  const fs::path mesh_file = capture.dir.parent_path() / "mesh.ply";
  std::error_code ec;
  if (!fs::is_regular_file(mesh_file, ec)) throw InputError(mesh_file, "no mesh of the object here; pass --mesh");
  return mesh_file;
}

// The pads size the fit check and the contact sheet draws the gripper: a named gripper that does not
// load is an InputError naming its file, never the default gripper in its place. Only an exemplar
// that names no gripper gets the default.
// The capture's stated symmetries (capture.json `symmetries`, from `import bop`), which every sample
// carries on for evaluate: checked here so that a bad one is the capture's error, not evaluate's.
void CheckSymmetries(const Capture& c) {
  if (!c.extra.contains("symmetries")) return;
  try {
    SymmetriesFromJson(c.extra["symmetries"]);
  } catch (const ValueError& e) {
    throw InputError(c.dir / "capture.json", e.what());
  }
}

GripperModel LoadExemplarGripper(const ExemplarFile& exemplar) {
  if (exemplar.gripper.empty()) return GripperModel{};
  return LoadGripper(FindGripperFile(exemplar.gripper));
}

std::vector<FramePaths> ResolveFramePaths(const Capture& capture, const LabelsOptions& o) {
  const fs::path capture_json = capture.dir / "capture.json";
  std::error_code ec;
  std::vector<FramePaths> paths(capture.frames.size());
  for (size_t i = 0; i < capture.frames.size(); ++i) {
    const auto& f = capture.frames[i];
    const std::string what = "frame " + std::to_string(i) + " (" + f.camera + ", " +
                             std::to_string(f.turntable_deg) + " deg)";
    if (f.rgb.empty()) throw InputError(capture_json, what + " has no rgb image");
    paths[i].rgb = capture.path_of(f.rgb);
    paths[i].depth = capture.path_of(f.depth);
    if (o.mask == LabelMasks::kTruth) {
      paths[i].mask = ResolveTruthMask(capture, i);
    } else {
      if (f.mask.empty())
        throw InputError(capture_json, what + " has no mask (run graspforge segment, or use --mask truth)");
      paths[i].mask = capture.path_of(f.mask);
    }
    for (const auto* p : {&paths[i].rgb, &paths[i].depth, &paths[i].mask})
      if (!fs::is_regular_file(*p, ec)) throw InputError(*p, "missing image of " + what);
  }
  return paths;
}

// Splits by view, so that no view has samples on both sides.
std::vector<std::string> SplitViews(size_t nframes, const LabelsOptions& o, uint64_t seed, const std::string& object) {
  std::vector<std::string> split(nframes, o.split == LabelSplit::kTest ? "test" : "train");
  if (o.split != LabelSplit::kAuto) return split;
  std::vector<size_t> order(nframes);
  for (size_t i = 0; i < nframes; ++i) order[i] = i;
  Rng rng(seed, {HashString(object), HashString("split")});
  for (size_t i = nframes; i > 1; --i) std::swap(order[i - 1], order[rng.Index(i)]);
  const size_t nval = static_cast<size_t>(std::lround(o.val_fraction * nframes));
  for (size_t i = 0; i < nval; ++i) split[order[i]] = "val";
  return split;
}

// The files every sample of the object shares: its mesh, the mesh stage's mass properties (so that
// physics on the labels alone, as in evaluate or merged datasets, uses the object's mass) and the
// SRNet target.
void WriteObjectFiles(const fs::path& root, const TriMesh& mesh, const fs::path& mesh_file, const LabelsOptions& o,
                      uint64_t seed, const std::string& object) {
  SaveMesh(root / "mesh.ply", mesh);
  std::error_code ec;
  if (const fs::path props = fs::path(mesh_file).replace_extension(".json"); fs::is_regular_file(props, ec)) {
    const nlohmann::json j = ReadJsonFile(props);  // a corrupt file is an InputError naming it
    if (j.contains("mass_kg")) WriteJsonFile(root / "mesh.json", j);
  }
  Rng rng(seed, {HashString(object), HashString("srnet")});
  WriteNpyPoints(root / "srnet_target.npy", internal::SampleSurface(mesh, o.srnet_points, &rng));
}

// The samples shown on the contact sheet and their tiles, filled in by the frames' tasks.
struct ContactSheet {
  std::vector<size_t> samples;  ///< sorted sample indices (frame * per_frame + k)
  std::vector<cv::Mat> tiles;   ///< one per entry of `samples`
  double scale = 1;             ///< tile pixels per sample pixel
  int tile_px = 0;

  /// The tile of `sample`, or nullptr when it is not shown.
  cv::Mat* TileOf(size_t sample) {
    const auto it = std::lower_bound(samples.begin(), samples.end(), sample);
    return it != samples.end() && *it == sample ? &tiles[it - samples.begin()] : nullptr;
  }
};

ContactSheet PlanContactSheet(size_t nframes, int per_frame, const LabelsOptions& o) {
  ContactSheet sheet;
  // Spread over the views; the +t keeps the cameras (frames interleaved by camera) mixed, t %
  // per_frame cycles through unaugmented and augmented samples.
  const size_t want = std::min<size_t>(o.contact_sheet_tiles, nframes * per_frame);
  for (size_t t = 0; t < want; ++t)
    sheet.samples.push_back(((t * nframes / want + t) % nframes) * per_frame + t % per_frame);
  std::sort(sheet.samples.begin(), sheet.samples.end());
  sheet.samples.erase(std::unique(sheet.samples.begin(), sheet.samples.end()), sheet.samples.end());
  sheet.tiles.resize(sheet.samples.size());
  sheet.scale = std::min(1.0, 224.0 / o.size);
  sheet.tile_px = static_cast<int>(std::lround(o.size * sheet.scale));
  return sheet;
}

void WriteContactSheet(const fs::path& file, const ContactSheet& s, int columns) {
  const size_t ntiles = s.tiles.size();
  const int px = s.tile_px;
  const int cols = std::min<int>(columns, ntiles);
  const int rows = static_cast<int>((ntiles + cols - 1) / cols);
  cv::Mat sheet(rows * px, cols * px, CV_8UC3, cv::Scalar(40, 40, 40));
  for (size_t t = 0; t < ntiles; ++t) s.tiles[t].copyTo(sheet(cv::Rect((t % cols) * px, (t / cols) * px, px, px)));
  for (int c = 1; c < cols; ++c) cv::line(sheet, {c * px, 0}, {c * px, sheet.rows}, {90, 90, 90});
  for (int r = 1; r < rows; ++r) cv::line(sheet, {0, r * px}, {sheet.cols, r * px}, {90, 90, 90});
  WritePng(file, sheet);
}

// What every frame's samples share.
struct LabelsJob {
  const Capture& capture;
  const ExemplarFile& exemplar;
  const GripperModel& gripper;
  const LabelsOptions& o;
  const std::string& object;
  uint64_t seed;
  fs::path root;  ///< the staging folder
};

// Sample k of a frame (k = 0 the unaugmented crop), redrawn while the object leaves the view; the
// number of rejected draws goes to `tries`.
internal::SampleDraw DrawSample(const CropSource& src, const PinholeCamera& K, const LabelsOptions& o, int k,
                                Rng* rng, const fs::path& rgb_file, int* tries) {
  internal::SampleDraw d;
  *tries = 0;
  while (!internal::DrawSampleView(src.hull, K, o, k > 0, rng, &d)) {
    if (k == 0 || ++*tries >= o.augmentation.max_redraws) {
      throw InputError(rgb_file, k == 0 ? "the object does not fit the crop"
                                        : "the augmentation range keeps the object out of view (" +
                                              std::to_string(*tries) + " draws rejected)");
    }
  }
  return d;
}

// The manifest line of one sample; its images are already at `rel_gray`, `rel_depth`, `rel_mask`.
LabelSample MakeSampleLine(const LabelsJob& job, size_t i, const std::string& id, const std::string& split,
                           const internal::SampleDraw& d, int tries, const Eigen::Isometry3d& T_cam_obj,
                           const std::string& rel_gray, const std::string& rel_depth, const std::string& rel_mask) {
  const CaptureFrame& f = job.capture.frames[i];
  const ExemplarFile& exemplar = job.exemplar;
  LabelSample line;
  line.id = id;
  line.object = job.object;
  line.camera = f.camera;
  line.turntable_deg = f.turntable_deg;
  line.split = split;
  line.gray = rel_gray;
  line.depth = rel_depth;
  line.mask = rel_mask;
  line.depth_scale = job.o.depth_scale;
  line.intrinsics = d.view.camera;
  line.T_cam_obj = T_cam_obj;
  line.T_cam_grasp = T_cam_obj * exemplar.grasp.T_obj_grasp;
  line.label12 = Label12(line.T_cam_grasp);
  line.T_obj_grasp = exemplar.grasp.T_obj_grasp;
  line.gripper = exemplar.gripper.empty() ? job.gripper.name : exemplar.gripper;
  line.srnet_target = "srnet_target.npy";
  line.mesh = "mesh.ply";
  const PinholeCamera& K_src = job.capture.camera(f.camera).intrinsics;
  line.extra = {{"grasp_width_m", exemplar.grasp.width_m},
                {"srnet_target_frame", "obj"},
                {"source_frame", i},
                {"augmentation", internal::DrawToJson(d, K_src, tries)}};
  if (job.capture.extra.contains("symmetries")) line.extra["symmetries"] = job.capture.extra["symmetries"];
  return line;
}

cv::Mat MakeTile(const LabelsJob& job, const CaptureFrame& f, int k, const cv::Mat& gray,
                 const internal::SampleDraw& d, const Eigen::Isometry3d& T_cam_grasp, const ContactSheet& sheet) {
  cv::Mat tile;
  cv::cvtColor(gray, tile, cv::COLOR_GRAY2BGR);
  if (sheet.scale < 1) cv::resize(tile, tile, cv::Size(sheet.tile_px, sheet.tile_px), 0, 0, cv::INTER_AREA);
  DrawGripper(&tile, d.view.camera, T_cam_grasp, job.gripper, job.exemplar.grasp.width_m, sheet.scale);
  cv::putText(tile,
              f.camera + " " + std::to_string(static_cast<int>(std::lround(f.turntable_deg))) + (k ? " aug" : ""),
              cv::Point(4, 14), cv::FONT_HERSHEY_PLAIN, 0.9, cv::Scalar(255, 255, 255), 1);
  return tile;
}

// Every sample of frame i: draw its view, re-render and write its images, and its manifest line (to
// `lines`) and contact-sheet tile. Returns the rejected draws.
size_t LabelFrame(const LabelsJob& job, size_t i, const FramePaths& paths, const std::string& split,
                  ContactSheet* sheet, std::vector<LabelSample>* lines) {
  const LabelsOptions& o = job.o;
  const CaptureFrame& f = job.capture.frames[i];
  const PinholeCamera& K = job.capture.camera(f.camera).intrinsics;
  const CropSource src = ReadCropSource(paths.rgb, paths.depth, paths.mask, K);
  const Eigen::Isometry3d T_src_obj = job.capture.T_cam_obj(f);
  const uint64_t object_id = HashString(job.object);
  const int per_frame = 1 + o.augment;
  size_t redraws = 0;
  for (int k = 0; k < per_frame; ++k) {
    Rng rng(job.seed, {object_id, i, static_cast<uint64_t>(k)});
    int tries = 0;
    const internal::SampleDraw d = DrawSample(src, K, o, k, &rng, paths.rgb, &tries);
    redraws += tries;
    cv::Mat g, z, m;
    RenderSampleImages(src.gray, src.depth, src.mask, K, job.capture.depth_scale, d.view, o.depth_scale,
                       o.depth_discontinuity_m, &g, &z, &m);
    internal::ApplyPhotometric(d, o.depth_scale, &g, &z, m);
    char idbuf[64];
    std::snprintf(idbuf, sizeof idbuf, "_f%04zu_a%02d", i, k);
    const std::string id = job.object + "_" + f.camera + idbuf;
    const std::string rel_g = "images/gray/" + id + ".png", rel_z = "images/depth/" + id + ".png",
                      rel_m = "images/mask/" + id + ".png";
    // Five samples a frame, three images each: libpng + zlib were half of this stage's CPU, and the
    // crops' flat backgrounds are what our encoder's eight-byte run search is fast on (png_writer.h).
    WritePngStaged(job.root / rel_g, g);
    WritePngStaged(job.root / rel_z, z);
    WritePngStaged(job.root / rel_m, m);
    Eigen::Isometry3d T_cam_src = Eigen::Isometry3d::Identity();
    T_cam_src.linear() = d.view.R_sample_source;
    const Eigen::Isometry3d T_cam_obj = T_cam_src * T_src_obj;
    lines->push_back(MakeSampleLine(job, i, id, split, d, tries, T_cam_obj, rel_g, rel_z, rel_m));
    // The runtime's table prior: the turntable formula from T_cam_obj unless this capture places the
    // table otherwise (frame poses, an object off the table's origin), then the table itself.
    const Eigen::Isometry3d T_cam_table = T_cam_src * job.capture.T_table_cam(f).inverse();
    if (!T_cam_table.isApprox(lines->back().T_cam_table_or_formula(), 1e-9)) lines->back().T_cam_table = T_cam_table;
    if (cv::Mat* tile = sheet->TileOf(i * per_frame + k))
      *tile = MakeTile(job, f, k, g, d, lines->back().T_cam_grasp, *sheet);
  }
  return redraws;
}

// `file` is where it is written (in the staging folder), `final_file` where it will lie: the paths it
// records are relative to the latter.
void WriteLabelsSummary(const fs::path& file, const fs::path& final_file, const LabelsResult& result,
                        const ExemplarFile& exemplar, const fs::path& capture_dir, const fs::path& exemplar_file,
                        const fs::path& mesh_file, const LabelsOptions& o, uint64_t seed, bool contact_sheet) {
  auto rel = [&](const fs::path& p) { return PathRelativeToHolder(p, final_file); };
  const nlohmann::json summary = {
      {"object", result.object},
      {"rule", exemplar.rule},
      {"gripper", exemplar.gripper},
      {"capture", rel(capture_dir)},
      {"exemplar", rel(exemplar_file)},
      {"mesh_source", rel(mesh_file)},
      {"views", result.views},
      {"samples", result.samples},
      {"augment", o.augment},
      {"splits", {{"train", result.train}, {"val", result.val}, {"test", result.test}}},
      {"redraws", result.redraws},
      {"size", o.size},
      {"mask", NameOf(kLabelMasksNames, o.mask)},
      {"seed", seed},
      {"manifest", "manifest.jsonl"},
      {"mesh", "mesh.ply"},
      {"srnet_target", "srnet_target.npy"},
      {"contact_sheet", contact_sheet ? "contact_sheet.png" : ""}};
  WriteJsonFile(file, summary);
}

// labels.json records its capture, exemplar and mesh relative to itself: a copy in a merged dataset
// lies elsewhere, so its paths are re-based there (written anew: the copy is a hard link to the original).
void RelocateLabelsSummaries(const fs::path& source_dir, const fs::path& staged_dir, const fs::path& final_dir) {
  std::vector<fs::path> summaries;  // listed first: rewriting adds and renames entries
  for (const auto& entry : fs::recursive_directory_iterator(staged_dir))
    if (entry.path().filename() == "labels.json" && entry.is_regular_file()) summaries.push_back(entry.path());
  for (const fs::path& staged_file : summaries) {
    const fs::path rel = staged_file.lexically_relative(staged_dir);
    const fs::path source_file = source_dir / rel, final_file = final_dir / rel;
    nlohmann::json j = ReadJsonFile(source_file);
    if (!j.is_object()) throw InputError(source_file, "not a JSON object");
    for (const char* key : {"capture", "exemplar", "mesh_source"})
      if (j.contains(key) && j[key].is_string() && !j[key].get<std::string>().empty())
        j[key] = PathRelativeToHolder(ResolveStoredPath(j[key].get<std::string>(), source_file), final_file);
    WriteJsonFile(staged_file, j);
  }
}

}  // namespace

LabelsResult MakeLabels(const fs::path& capture_dir, const fs::path& exemplar_file, const fs::path& mesh_arg,
                        const fs::path& out_dir, const LabelsOptions& o, uint64_t seed, int threads,
                        const ProgressFn& progress, const StagedFilesFn& add_files) {
  const auto t0 = std::chrono::steady_clock::now();
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  const Capture capture = ReadCapture(capture_dir);
  const ExemplarFile exemplar = ReadExemplarFile(exemplar_file);
  const std::string object = ResolveObjectName(capture, exemplar, exemplar_file, o);
  const fs::path mesh_file = ResolveMeshFile(mesh_arg, capture);
  const TriMesh mesh = LoadMesh(mesh_file, o.mesh);
  const GripperModel gripper = LoadExemplarGripper(exemplar);
  internal::CheckExemplarFitsMesh(exemplar, exemplar_file, mesh, gripper, o.exemplar_tolerance_m);
  CheckFramesComplete(capture);
  CheckSymmetries(capture);
  const std::vector<FramePaths> paths = ResolveFramePaths(capture, o);
  const size_t nframes = capture.frames.size();
  const std::vector<std::string> split = SplitViews(nframes, o, seed, object);

  StagingDir staging(out_dir);
  const fs::path root = staging.path();
  for (const char* d : {"images/gray", "images/depth", "images/mask"}) fs::create_directories(root / d);
  WriteObjectFiles(root, mesh, mesh_file, o, seed, object);

  const LabelsJob job{capture, exemplar, gripper, o, object, seed, root};
  ContactSheet sheet = PlanContactSheet(nframes, 1 + o.augment, o);
  std::vector<std::vector<LabelSample>> lines(nframes);
  std::vector<size_t> redraws(nframes, 0);
  std::atomic<size_t> done{0};
  ParallelFor(nframes, threads, [&](size_t i) {
    redraws[i] = LabelFrame(job, i, paths[i], split[i], &sheet, &lines[i]);
    Report(progress, ++done, nframes, "labels");
  });

  LabelsResult result;
  result.object = object;
  result.views = nframes;
  std::vector<LabelSample> manifest;
  for (size_t i = 0; i < nframes; ++i) {
    manifest.insert(manifest.end(), lines[i].begin(), lines[i].end());
    const size_t n = lines[i].size();
    (split[i] == "train" ? result.train : split[i] == "val" ? result.val : result.test) += n;
    result.samples += n;
    result.redraws += redraws[i];
  }
  WriteManifest(root / "manifest.jsonl", manifest, threads);
  if (!sheet.tiles.empty()) WriteContactSheet(root / "contact_sheet.png", sheet, o.contact_sheet_columns);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WriteLabelsSummary(root / "labels.json", out_dir / "labels.json", result, exemplar, capture.dir, exemplar_file,
                     mesh_file, o, seed, !sheet.tiles.empty());
  if (add_files) add_files(root);
  staging.Commit();
  result.manifest = out_dir / "manifest.jsonl";
  return result;
}

MergeResult MergeLabels(const std::vector<fs::path>& inputs, const fs::path& out_dir, int threads) {
  if (inputs.empty()) throw UsageError("labels merge: no inputs");
  MergeResult result;
  StagingDir staging(out_dir);
  const fs::path root = staging.path();
  // 1. Each input's folder and object name, in order (a repeated name is an error before any copy).
  std::set<std::string> names, ids;
  std::vector<fs::path> dirs;
  std::vector<std::string> object_names;
  for (const auto& in : inputs) {
    const fs::path dir = fs::is_regular_file(in) ? in.parent_path() : in;
    std::error_code ec;
    std::string name;
    if (fs::is_regular_file(dir / "labels.json", ec)) {
      const auto j = ReadJsonFile(dir / "labels.json");
      name = WithJsonErrors(dir / "labels.json", [&] { return j.at("object").get<std::string>(); });
    } else if (fs::is_regular_file(dir / "dataset.json", ec)) {
      name = fs::absolute(dir).lexically_normal().filename().string();
    } else {
      throw InputError(dir, "not a labels folder (no labels.json) nor a merged dataset (no dataset.json)");
    }
    if (!names.insert(name).second) throw InputError(dir, "a second input named '" + name + "'");
    dirs.push_back(dir);
    object_names.push_back(name);
  }
  fs::create_directories(root / "objects");
  // 2. Read each manifest and link each folder in, in parallel: a 100-object dataset is 324,000 image
  // files, and the links and manifest parsing were all of a merge's 15 s.
  std::vector<std::vector<LabelSample>> samples_of(dirs.size());
  ParallelFor(dirs.size(), threads, [&](size_t k) {
    const fs::path& dir = dirs[k];
    samples_of[k] = ReadLabelManifest(dir / "manifest.jsonl");
    const fs::path dest = root / "objects" / object_names[k];
    // Hard links keep a merged dataset free on disk; across file systems fall back to copies.
    std::error_code ec;
    fs::copy(dir, dest, fs::copy_options::recursive | fs::copy_options::create_hard_links, ec);
    if (ec) {
      fs::remove_all(dest);
      fs::copy(dir, dest, fs::copy_options::recursive);
    }
    RelocateLabelsSummaries(dir, dest, staging.target() / "objects" / object_names[k]);
  });
  // 3. One manifest, in the inputs' order.
  std::vector<LabelSample> manifest;
  size_t total = 0;
  for (const auto& samples : samples_of) total += samples.size();
  manifest.reserve(total);
  nlohmann::json objects = nlohmann::json::array();
  for (size_t k = 0; k < dirs.size(); ++k) {
    const std::string& name = object_names[k];
    const std::string prefix = "objects/" + name + "/";
    for (auto& s : samples_of[k]) {
      if (!ids.insert(s.id).second)
        throw InputError(dirs[k] / "manifest.jsonl", "sample id '" + s.id + "' appears twice");
      for (std::string* path : {&s.gray, &s.depth, &s.mask, &s.srnet_target, &s.mesh})
        if (!path->empty()) *path = prefix + *path;
      (s.split == "train" ? result.train : s.split == "val" ? result.val : result.test)++;
      ++result.samples;
      manifest.push_back(std::move(s));
    }
    result.objects.push_back(name);
    objects.push_back({{"name", name}, {"folder", prefix}, {"samples", samples_of[k].size()}});
  }
  WriteManifest(root / "manifest.jsonl", manifest, threads);
  WriteJsonFile(root / "dataset.json",
                {{"objects", objects},
                 {"samples", result.samples},
                 {"splits", {{"train", result.train}, {"val", result.val}, {"test", result.test}}},
                 {"manifest", "manifest.jsonl"}});
  staging.Commit();
  return result;
}

}  // namespace gf
