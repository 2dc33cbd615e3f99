#include "interop/bop.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/mesh.h"
#include "core/parallel.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "io/symmetries.h"

namespace fs = std::filesystem;

namespace gf {

namespace {

std::string Id6(long n) {
  char b[32];
  std::snprintf(b, sizeof b, "%06ld", n);
  return b;
}

// BOP's own toolkit writes its JSON with Python's json module, which spells a non-finite float as a bare
// NaN, Infinity or -Infinity: not JSON, so a plain parser's error names a byte offset, not the key. Such
// tokens (outside strings) are read as the strings "NaN", "Infinity", "-Infinity", which the number
// readers below refuse by the key they sit at.
nlohmann::json ReadPythonJson(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, "cannot open file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string out;
  out.reserve(text.size() + 64);
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) out += text[++i];
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    bool replaced = false;
    for (const char* token : {"NaN", "Infinity", "-Infinity"}) {
      const size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0) {
        out += std::string("\"") + token + "\"";
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  try {
    return nlohmann::json::parse(out);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    if (auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw InputError(file, "not valid JSON: " + what);
  }
}

// How a value that should be a number is described when it is not one.
std::string NotANumber(const nlohmann::json& v) {
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "NaN" || s == "Infinity" || s == "-Infinity") return "is " + s + ", not a finite number";
  }
  return "is not a number";
}

// The value at `key` of the object `j`, else an InputError naming the file and the key.
const nlohmann::json& Key(const nlohmann::json& j, const std::string& key, const fs::path& file,
                          const std::string& where) {
  if (!j.is_object()) throw InputError(file, where + " is not a JSON object");
  if (!j.contains(key)) throw InputError(file, where + ": missing key '" + key + "'");
  return j[key];
}

// `v` as `n` finite numbers.
std::vector<double> NumbersOf(const nlohmann::json& v, size_t n, const fs::path& file, const std::string& what) {
  if (!v.is_array() || v.size() != n) throw InputError(file, what + " is not a list of " + std::to_string(n) + " numbers");
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) {
    if (!v[i].is_number()) throw InputError(file, what + " entry " + std::to_string(i) + " " + NotANumber(v[i]));
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) throw InputError(file, what + " is not finite");
  }
  return out;
}

// `n` finite numbers at `key`.
std::vector<double> Numbers(const nlohmann::json& j, const std::string& key, size_t n, const fs::path& file,
                            const std::string& where) {
  return NumbersOf(Key(j, key, file, where), n, file, where + ": '" + key + "'");
}

double Number(const nlohmann::json& j, const std::string& key, const fs::path& file, const std::string& where) {
  const nlohmann::json& v = Key(j, key, file, where);
  if (!v.is_number()) throw InputError(file, where + ": '" + key + "' " + NotANumber(v));
  return v.get<double>();
}

double PositiveNumber(const nlohmann::json& j, const std::string& key, const fs::path& file, const std::string& where) {
  const nlohmann::json& v = Key(j, key, file, where);
  if (!v.is_number() || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
    throw InputError(file, where + ": '" + key + "' must be a positive number");
  return v.get<double>();
}

// A rotation (9, row-major) and a translation in mm as a pose in metres. BOP files hold float32
// rotations printed to ~7 digits: checked at 1e-5, then projected onto SO(3) for our 1e-6 readers.
Eigen::Isometry3d PoseFromMm(const std::vector<double>& R9, const Eigen::Vector3d& t_mm, const fs::path& file,
                             const std::string& what) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M(r, c) = R9[static_cast<size_t>(3 * r + c)];
  M.block<3, 1>(0, 3) = t_mm / 1000.0;
  std::string why;
  if (!IsRigid(M, 1e-5, &why)) throw InputError(file, what + " is not a rotation: " + why);
  return NearestRigid(M.block<3, 3>(0, 0), M.block<3, 1>(0, 3));
}

// ---- import ----

// One image of the scene that shows the object.
struct BopImage {
  long id = 0;
  size_t gt = 0;  ///< index of the object's instance in scene_gt (the mask files' gt id)
  PinholeCamera K;
  double depth_scale_mm = 1;  ///< mm per depth unit
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
  fs::path rgb, depth, mask;
};

struct Model {
  ObjectSymmetries symmetries;
  double diameter_m = 0;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  ///< bounding-box centre (BOP models: the origin)
};

long ImageId(const std::string& key, const fs::path& file) {
  char* end = nullptr;
  const long id = std::strtol(key.c_str(), &end, 10);
  if (key.empty() || *end != '\0' || id < 0) throw InputError(file, "image key '" + key + "' is not an image id");
  return id;
}

PinholeCamera IntrinsicsOf(const nlohmann::json& jc, const fs::path& file, const std::string& where) {
  if (jc.is_object() && !jc.contains("cam_K") && jc.contains("cam_model"))
    throw InputError(file, where + ": missing key 'cam_K' (cam_model cameras are not read)");
  const std::vector<double> K = Numbers(jc, "cam_K", 9, file, where);
  if (K[1] != 0 || K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
    throw InputError(file, where + ": 'cam_K' is not a pinhole matrix [fx 0 cx 0 fy cy 0 0 1]");
  PinholeCamera cam;
  cam.fx = K[0];
  cam.cx = K[2];
  cam.fy = K[4];
  cam.cy = K[5];
  return cam;
}

fs::path ExistingFile(const std::vector<fs::path>& tries) {
  std::error_code ec;
  for (const auto& t : tries)
    if (fs::is_regular_file(t, ec)) return t;
  throw InputError(tries.front(), "no such file");
}

// The scene's images that show the object, with their cameras, poses and files.
std::vector<BopImage> ReadImages(const fs::path& scene_dir, int object, size_t* images_in_scene) {
  const fs::path cam_file = scene_dir / "scene_camera.json", gt_file = scene_dir / "scene_gt.json";
  const nlohmann::json cams = ReadPythonJson(cam_file), gts = ReadPythonJson(gt_file);
  if (!cams.is_object()) throw InputError(cam_file, "not a JSON object of images");
  if (!gts.is_object()) throw InputError(gt_file, "not a JSON object of images");
  std::vector<std::pair<long, std::string>> keys;
  for (auto it = gts.begin(); it != gts.end(); ++it) keys.emplace_back(ImageId(it.key(), gt_file), it.key());
  std::sort(keys.begin(), keys.end());
  *images_in_scene = keys.size();
  std::vector<BopImage> out;
  for (const auto& [id, key] : keys) {
    const std::string where = "image " + key;
    const nlohmann::json& list = gts[key];
    if (!list.is_array()) throw InputError(gt_file, where + " is not a list of instances");
    std::optional<size_t> gt;
    for (size_t g = 0; g < list.size() && !gt; ++g) {
      const nlohmann::json& id_json = Key(list[g], "obj_id", gt_file, where + "[" + std::to_string(g) + "]");
      if (!id_json.is_number_integer()) throw InputError(gt_file, where + "[" + std::to_string(g) + "]: 'obj_id' is not an integer");
      if (id_json.get<long>() == object) gt = g;
    }
    if (!gt) continue;  // the object is not in this image
    BopImage im;
    im.id = id;
    im.gt = *gt;
    const std::string inst = where + "[" + std::to_string(*gt) + "]";
    const std::vector<double> R = Numbers(list[*gt], "cam_R_m2c", 9, gt_file, inst);
    const std::vector<double> t = Numbers(list[*gt], "cam_t_m2c", 3, gt_file, inst);
    im.T_cam_obj = PoseFromMm(R, Eigen::Vector3d(t[0], t[1], t[2]), gt_file, inst + ": 'cam_R_m2c'");
    if (!cams.contains(key)) throw InputError(cam_file, "missing key '" + key + "' (an image of scene_gt.json)");
    im.K = IntrinsicsOf(cams[key], cam_file, where);
    im.depth_scale_mm = PositiveNumber(cams[key], "depth_scale", cam_file, where);
    im.depth = ExistingFile({scene_dir / "depth" / (Id6(id) + ".png")});
    im.rgb = ExistingFile({scene_dir / "rgb" / (Id6(id) + ".png"), scene_dir / "rgb" / (Id6(id) + ".jpg"),
                           scene_dir / "gray" / (Id6(id) + ".png"), scene_dir / "gray" / (Id6(id) + ".tif")});
    im.mask = ExistingFile({scene_dir / "mask_visib" / (Id6(id) + "_" + Id6(static_cast<long>(*gt)) + ".png")});
    const cv::Size size = ReadImageSize(im.depth);
    im.K.width = size.width;
    im.K.height = size.height;
    if (const std::string why = im.K.Check(); !why.empty()) throw InputError(cam_file, where + ": bad cam_K: " + why);
    out.push_back(im);
  }
  return out;
}

Model ReadModel(const fs::path& dataset, int object) {
  const fs::path file = dataset / "models" / "models_info.json";
  const nlohmann::json info = ReadPythonJson(file);
  const std::string key = std::to_string(object);
  const nlohmann::json& m = Key(info, key, file, "models_info");
  const std::string where = "object " + key;
  Model model;
  model.diameter_m = PositiveNumber(m, "diameter", file, where) / 1000.0;
  if (m.contains("min_x") && m.contains("size_x")) {
    for (int a = 0; a < 3; ++a) {
      const std::string axis(1, "xyz"[a]);
      const double lo = Number(m, "min_" + axis, file, where), size = Number(m, "size_" + axis, file, where);
      model.center_m[a] = (lo + size / 2) / 1000.0;
    }
  }
  if (m.contains("symmetries_discrete")) {
    const nlohmann::json& list = m["symmetries_discrete"];
    if (!list.is_array()) throw InputError(file, where + ": 'symmetries_discrete' is not a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string what = where + ": 'symmetries_discrete'[" + std::to_string(i) + "]";
      const std::vector<double> v = NumbersOf(list[i], 16, file, what);
      if (v[12] != 0 || v[13] != 0 || v[14] != 0 || v[15] != 1) throw InputError(file, what + " has a bottom row other than 0 0 0 1");
      model.symmetries.discrete.push_back(
          PoseFromMm({v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]}, {v[3], v[7], v[11]}, file, what));
    }
  }
  if (m.contains("symmetries_continuous")) {
    const nlohmann::json& list = m["symmetries_continuous"];
    if (!list.is_array()) throw InputError(file, where + ": 'symmetries_continuous' is not a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string what = where + ": 'symmetries_continuous'[" + std::to_string(i) + "]";
      const std::vector<double> axis = Numbers(list[i], "axis", 3, file, what);
      ContinuousSymmetry c;
      c.axis = Eigen::Vector3d(axis[0], axis[1], axis[2]);
      if (c.axis.norm() < 1e-9) throw InputError(file, what + ": 'axis' is zero");
      c.axis.normalize();
      if (list[i].contains("offset")) {
        const std::vector<double> o = Numbers(list[i], "offset", 3, file, what);
        c.offset_m = Eigen::Vector3d(o[0], o[1], o[2]) / 1000.0;
      }
      model.symmetries.continuous.push_back(c);
    }
  }
  return model;
}

// One camera per distinct intrinsics and image size, in order of first use; each image's index.
std::vector<CaptureCamera> Cameras(const std::vector<BopImage>& images, std::vector<size_t>* camera_of) {
  std::vector<CaptureCamera> cams;
  for (const auto& im : images) {
    size_t k = 0;
    auto same = [&](const PinholeCamera& a) {
      return a.fx == im.K.fx && a.fy == im.K.fy && a.cx == im.K.cx && a.cy == im.K.cy && a.width == im.K.width &&
             a.height == im.K.height;
    };
    while (k < cams.size() && !same(cams[k].intrinsics)) ++k;
    if (k == cams.size()) cams.push_back({"cam" + std::to_string(k), im.K, Eigen::Isometry3d::Identity()});
    camera_of->push_back(k);
  }
  return cams;
}

cv::Mat ReadOfSize(const fs::path& file, int flags, int type, const char* what, const cv::Size& size) {
  const cv::Mat m = ReadImageFile(file, flags, what);
  if (m.type() != type) throw InputError(file, std::string(what) + " image has the wrong pixel type");
  if (m.size() != size)
    throw InputError(file, std::string(what) + " image is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                               " but its depth image is " + std::to_string(size.width) + "x" + std::to_string(size.height));
  return m;
}

// Every 4th pixel each way of the depth outside the object's mask, in the object frame, within
// `radius_m` of the object's centre: what the support plane is fitted to.
std::vector<Eigen::Vector3f> BackgroundPoints(const cv::Mat& depth, const cv::Mat& mask, const BopImage& im,
                                              double unit_m, const Model& model, double radius_m) {
  std::vector<Eigen::Vector3f> out;
  const Eigen::Isometry3d T_obj_cam = im.T_cam_obj.inverse();
  for (int v = 0; v < depth.rows; v += 4)
    for (int u = 0; u < depth.cols; u += 4) {
      const uint16_t d = depth.at<uint16_t>(v, u);
      if (d == 0 || mask.at<uint8_t>(v, u) > 127) continue;
      const Eigen::Vector3d p = T_obj_cam * im.K.Backproject(u, v, d * unit_m);
      if ((p - model.center_m).norm() < radius_m) out.push_back(p.cast<float>());
    }
  return out;
}

struct FramePoints {
  std::vector<Eigen::Vector3f> background;
  size_t clipped = 0;
};

// One image read, converted (depth to the capture's unit, mask to 255 = object) and written.
FramePoints ImportImage(const BopImage& im, const std::string& name, double out_scale_mm, const Model& model,
                        const BopImportOptions& o, const fs::path& staging) {
  cv::Mat depth = ReadImageFile(im.depth, cv::IMREAD_ANYDEPTH, "16-bit depth");
  if (depth.type() != CV_16U) throw InputError(im.depth, "depth image is not 16-bit");
  const cv::Size size = depth.size();
  const cv::Mat mask_in = ReadOfSize(im.mask, cv::IMREAD_GRAYSCALE, CV_8U, "mask", size);
  const cv::Mat rgb = ReadOfSize(im.rgb, cv::IMREAD_COLOR, CV_8UC3, "colour", size);
  FramePoints fp;
  if (im.depth_scale_mm != out_scale_mm) {
    const double f = im.depth_scale_mm / out_scale_mm;
    for (int v = 0; v < depth.rows; ++v)
      for (int u = 0; u < depth.cols; ++u) {
        uint16_t& d = depth.at<uint16_t>(v, u);
        const double r = std::round(d * f);
        if (r > 65535) ++fp.clipped;
        d = r > 65535 ? 0 : static_cast<uint16_t>(r);
      }
  }
  const cv::Mat mask = mask_in > 127;  // 255 = object, as BOP's
  if (o.fit_table)
    fp.background = BackgroundPoints(depth, mask, im, out_scale_mm / 1000.0, model,
                                     o.table_radius_diameters * model.diameter_m);
  WritePng(staging / "depth" / name, depth);
  WritePng(staging / "mask" / name, mask);
  WritePng(staging / "rgb" / name, rgb);
  return fp;
}

struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0;
  size_t inliers = 0;
};

// The dominant plane of `points` that the object could rest on (its centre within one diameter of
// it), by RANSAC with a fixed seed and a least-squares polish; n points to the object's side.
Plane FitSupportPlane(const std::vector<Eigen::Vector3f>& points, const Model& model, double inlier_m) {
  Plane best;
  if (points.size() < 3) return best;
  std::mt19937_64 rng(0x5eedb0b);
  for (int it = 0; it < 500; ++it) {
    const Eigen::Vector3d a = points[rng() % points.size()].cast<double>(), b = points[rng() % points.size()].cast<double>(),
                          c = points[rng() % points.size()].cast<double>();
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    const double d = -n.dot(a);
    if (std::abs(n.dot(model.center_m) + d) > model.diameter_m) continue;
    size_t count = 0;
    for (const auto& p : points) count += std::abs(n.dot(p.cast<double>()) + d) < inlier_m;
    if (count > best.inliers) best = {n, d, count};
  }
  if (best.inliers < 3) return best;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> in;
  for (const auto& p : points)
    if (std::abs(best.n.dot(p.cast<double>()) + best.d) < inlier_m) in.push_back(p.cast<double>());
  for (const auto& p : in) mean += p;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : in) C += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (n.dot(best.n) < 0) n = -n;
  best.n = n;
  best.d = -n.dot(mean);
  if (best.n.dot(model.center_m) + best.d < 0) {
    best.n = -best.n;
    best.d = -best.d;
  }
  return best;
}

// The table frame on `plane` under the object's centre, z up from the plane, x the object's x laid
// on it: T_table_obj.
Eigen::Isometry3d TableFromPlane(const Plane& plane, const Model& model) {
  const Eigen::Vector3d z = plane.n;
  const Eigen::Vector3d origin = model.center_m - (z.dot(model.center_m) + plane.d) * z;
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 0.1) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  Eigen::Isometry3d T_obj_table = Eigen::Isometry3d::Identity();
  T_obj_table.linear() << x, z.cross(x), z;
  T_obj_table.translation() = origin;
  return T_obj_table.inverse();
}

// Every image, in parallel; the first error (in time) is rethrown once all have ended.
std::vector<FramePoints> ImportImages(const std::vector<BopImage>& images, const std::vector<std::string>& names,
                                      double out_scale_mm, const Model& model, const BopImportOptions& o,
                                      const fs::path& staging, int threads, const ProgressFn& progress) {
  std::vector<FramePoints> out(images.size());
  std::mutex error_mutex;
  std::exception_ptr first_error;
  std::atomic<size_t> done{0};
  ParallelFor(images.size(), threads, [&](size_t k) {
    try {
      out[k] = ImportImage(images[k], names[k], out_scale_mm, model, o, staging);
      Report(progress, ++done, images.size(), "import bop");
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error) first_error = std::current_exception();
    }
  });
  if (first_error) std::rethrow_exception(first_error);
  return out;
}

// One depth unit for the capture (mm): the finest of the scene's (usually all equal: copied exactly).
double FinestDepthScaleMm(const std::vector<BopImage>& images) {
  double scale_mm = images[0].depth_scale_mm;
  for (const auto& im : images) scale_mm = std::min(scale_mm, im.depth_scale_mm);
  return scale_mm;
}

// The capture's cameras and frames, each with its pose; its images named <camera>_<im>.png in `names`.
Capture CaptureLayout(const std::vector<BopImage>& images, double scale_mm, std::vector<std::string>* names) {
  Capture capture;
  std::vector<size_t> camera_of;
  capture.cameras = Cameras(images, &camera_of);
  capture.depth_scale = scale_mm / 1000.0;
  for (size_t k = 0; k < images.size(); ++k) {
    const std::string name = capture.cameras[camera_of[k]].id + "_" + Id6(images[k].id) + ".png";
    names->push_back(name);
    CaptureFrame f;
    f.camera = capture.cameras[camera_of[k]].id;
    f.rgb = "rgb/" + name;
    f.depth = "depth/" + name;
    f.mask = "mask/" + name;
    f.T_cam_obj = images[k].T_cam_obj;
    capture.frames.push_back(f);
  }
  return capture;
}

// The support plane of every image's background points as the capture's T_table_obj, when found.
void FitTable(const std::vector<FramePoints>& points, const Model& model, const BopImportOptions& o, Capture* capture,
              BopImportSummary* sum) {
  std::vector<Eigen::Vector3f> background;
  for (const auto& p : points) {
    background.insert(background.end(), p.background.begin(), p.background.end());
    sum->depth_clipped += p.clipped;
  }
  const Plane plane = o.fit_table ? FitSupportPlane(background, model, o.table_inlier_m) : Plane{};
  sum->table_fitted = plane.inliers >= 200;
  sum->table_inliers = background.empty() ? 0 : double(plane.inliers) / double(background.size());
  if (sum->table_fitted) capture->T_table_obj = TableFromPlane(plane, model);
}

// capture.json's record of where the capture came from.
nlohmann::json ImportRecord(const fs::path& dataset, const BopImportOptions& o, const std::vector<BopImage>& images,
                            double scale_mm, const BopImportSummary& sum) {
  nlohmann::json ids = nlohmann::json::array(), gt = nlohmann::json::array();
  for (const auto& im : images) {
    ids.push_back(im.id);
    gt.push_back(im.gt);
  }
  return {{"format", "bop"},      {"dir", dataset.string()},
          {"split", o.split},     {"scene", o.scene},
          {"obj_id", o.object},   {"images", ids},
          {"gt_ids", gt},         {"depth_scale_mm", scale_mm},
          {"table_fitted", sum.table_fitted}, {"table_inliers", sum.table_inliers}};
}

}  // namespace

std::string BopImportOptions::Check() const {
  if (scene < 0) return "scene must be >= 0";
  if (object < 1) return "object must be >= 1 (BOP obj_id)";
  if (split.empty() || split.find('/') != std::string::npos) return "split must be a folder name";
  if (!(table_inlier_m > 0) || !std::isfinite(table_inlier_m)) return "table_inlier_m must be > 0";
  if (!(table_radius_diameters > 0) || !std::isfinite(table_radius_diameters))
    return "table_radius_diameters must be > 0";
  return {};
}

BopImportSummary ImportBop(const fs::path& dataset, const fs::path& out_dir, const BopImportOptions& o, int threads,
                           const ProgressFn& progress) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path scene_dir = dataset / o.split / Id6(o.scene);
  std::error_code ec;
  if (!fs::is_directory(scene_dir, ec))
    throw InputError(scene_dir, "no such folder (split " + o.split + ", scene " + std::to_string(o.scene) + ")");

  BopImportSummary sum;
  const std::vector<BopImage> images = ReadImages(scene_dir, o.object, &sum.images);
  if (images.empty())
    throw InputError(scene_dir / "scene_gt.json", "no image shows object " + std::to_string(o.object));
  const Model model = ReadModel(dataset, o.object);
  const double scale_mm = FinestDepthScaleMm(images);
  std::vector<std::string> names;
  Capture capture = CaptureLayout(images, scale_mm, &names);

  StagingDir staging(out_dir);
  for (const char* sub : {"rgb", "depth", "mask"}) fs::create_directories(staging.path() / sub);
  const std::vector<FramePoints> points =
      ImportImages(images, names, scale_mm, model, o, staging.path(), threads, progress);
  FitTable(points, model, o, &capture, &sum);
  capture.dir = staging.path();
  capture.extra["object"] = "obj_" + Id6(o.object);
  if (!model.symmetries.empty()) capture.extra["symmetries"] = SymmetriesToJson(model.symmetries);
  capture.extra["imported_from"] = ImportRecord(dataset, o, images, scale_mm, sum);
  WriteCapture(capture);
  staging.Commit();

  sum.frames = images.size();
  sum.cameras = capture.cameras.size();
  sum.symmetries = model.symmetries.discrete.size() + model.symmetries.continuous.size();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

// ---- export ----

namespace {

std::vector<double> Row9(const Eigen::Matrix3d& R) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(R(r, c));
  return v;
}

// models_info.json's entry of the labels' mesh (mm) and its symmetries.
nlohmann::json ModelInfo(const TriMesh& mesh_mm, const ObjectSymmetries& sym) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  const Eigen::Index n = mesh_mm.num_vertices();
  for (Eigen::Index i = 0; i < n; ++i) {
    lo = lo.cwiseMin(mesh_mm.vertex(i));
    hi = hi.cwiseMax(mesh_mm.vertex(i));
  }
  // BOP's diameter: the largest distance between two vertices (on at most 4000 of them).
  const Eigen::Index stride = std::max<Eigen::Index>(1, n / 4000);
  double d2 = 0;
  for (Eigen::Index i = 0; i < n; i += stride)
    for (Eigen::Index j = i + stride; j < n; j += stride) d2 = std::max(d2, (mesh_mm.vertex(i) - mesh_mm.vertex(j)).squaredNorm());
  nlohmann::json m = {{"diameter", std::sqrt(d2)}, {"min_x", lo.x()}, {"min_y", lo.y()}, {"min_z", lo.z()},
                      {"size_x", hi.x() - lo.x()}, {"size_y", hi.y() - lo.y()}, {"size_z", hi.z() - lo.z()}};
  if (!sym.discrete.empty()) {
    m["symmetries_discrete"] = nlohmann::json::array();
    for (const auto& T : sym.discrete) {
      Eigen::Matrix4d M = T.matrix();
      M.block<3, 1>(0, 3) *= 1000.0;
      std::vector<double> v;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) v.push_back(M(r, c));
      m["symmetries_discrete"].push_back(v);
    }
  }
  for (const auto& c : sym.continuous) {
    const Eigen::Vector3d o = 1000.0 * c.offset_m;
    m["symmetries_continuous"].push_back({{"axis", {c.axis.x(), c.axis.y(), c.axis.z()}}, {"offset", {o.x(), o.y(), o.z()}}});
  }
  return m;
}

// Sample `k` as image k of the scene: its scene_camera and scene_gt entries, its depth PNG as it is
// (its unit is depth_scale), its mask as mask_visib and mask, its gray crop as BOP's 3-channel rgb.
void ExportSample(const LabelSample& s, size_t k, const fs::path& manifest, const fs::path& scene,
                  const BopExportOptions& o, nlohmann::json* cams, nlohmann::json* gts) {
  try {
    RequireImages(s);
  } catch (const ValueError& e) {
    throw InputError(manifest, "sample " + s.id + ": " + e.what());
  }
  const PinholeCamera& K = *s.intrinsics;
  const std::string key = std::to_string(k), im = Id6(static_cast<long>(k));
  (*cams)[key] = {{"cam_K", {K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0}}, {"depth_scale", *s.depth_scale * 1000.0}};
  const Eigen::Vector3d t_mm = 1000.0 * s.T_cam_obj.translation();
  (*gts)[key] = nlohmann::json::array(
      {{{"obj_id", o.object}, {"cam_R_m2c", Row9(s.T_cam_obj.linear())}, {"cam_t_m2c", {t_mm.x(), t_mm.y(), t_mm.z()}}}});
  ReadDepthImage(s.path_of(s.depth), K);
  fs::copy_file(s.path_of(s.depth), scene / "depth" / (im + ".png"));
  const cv::Mat mask = ReadMaskImage(s.path_of(s.mask), K) > 127;
  WritePng(scene / "mask_visib" / (im + "_000000.png"), mask);
  WritePng(scene / "mask" / (im + "_000000.png"), mask);
  cv::Mat rgb;
  cv::cvtColor(ReadImageFile(s.path_of(s.gray), cv::IMREAD_GRAYSCALE, "gray"), rgb, cv::COLOR_GRAY2BGR);
  WritePng(scene / "rgb" / (im + ".png"), rgb);
}

// models/obj_<id>.ply (the sample's mesh in mm) and models_info.json with the sample's symmetries.
void WriteModel(const LabelSample& s, const fs::path& manifest, const fs::path& models, int object) {
  ObjectSymmetries sym;
  if (s.extra.contains("symmetries")) {
    try {
      sym = SymmetriesFromJson(s.extra["symmetries"]);
    } catch (const ValueError& e) {
      throw InputError(manifest, "sample " + s.id + ": " + e.what());
    }
  }
  if (s.mesh.empty()) throw InputError(manifest, "sample " + s.id + " names no mesh (models_info.json needs one)");
  TriMesh mesh = LoadMesh(s.path_of(s.mesh));
  mesh.V *= 1000.0;  // BOP models are in mm
  fs::create_directories(models);
  SaveMesh(models / ("obj_" + Id6(object) + ".ply"), mesh);
  WriteJsonFile(models / "models_info.json", {{std::to_string(object), ModelInfo(mesh, sym)}});
}

}  // namespace

std::string BopExportOptions::Check() const {
  if (scene < 0) return "scene must be >= 0";
  if (object < 1) return "object must be >= 1 (BOP obj_id)";
  if (split.empty() || split.find('/') != std::string::npos) return "split must be a folder name";
  return {};
}

BopExportSummary ExportBop(const fs::path& labels_dir, const fs::path& out_dir, const BopExportOptions& o,
                           const ProgressFn& progress) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path manifest = labels_dir / "manifest.jsonl";
  const std::vector<LabelSample> samples = ReadLabelManifest(manifest);
  StagingDir staging(out_dir);
  const fs::path scene = staging.path() / o.split / Id6(o.scene);
  for (const char* sub : {"rgb", "depth", "mask", "mask_visib"}) fs::create_directories(scene / sub);
  nlohmann::json cams = nlohmann::json::object(), gts = nlohmann::json::object();
  std::vector<PinholeCamera> distinct;
  for (size_t k = 0; k < samples.size(); ++k) {
    ExportSample(samples[k], k, manifest, scene, o, &cams, &gts);
    const PinholeCamera& K = *samples[k].intrinsics;
    if (std::none_of(distinct.begin(), distinct.end(), [&](const PinholeCamera& c) {
          return c.fx == K.fx && c.fy == K.fy && c.cx == K.cx && c.cy == K.cy && c.width == K.width && c.height == K.height;
        }))
      distinct.push_back(K);
    Report(progress, k + 1, samples.size(), "export bop");
  }
  WriteJsonFile(scene / "scene_camera.json", cams);
  WriteJsonFile(scene / "scene_gt.json", gts);
  // The dataset's camera.json: the first sample's (BOP keeps one per dataset; the scene's own rule).
  const PinholeCamera& K0 = *samples[0].intrinsics;
  WriteJsonFile(staging.path() / "camera.json", {{"fx", K0.fx}, {"fy", K0.fy}, {"cx", K0.cx}, {"cy", K0.cy},
                                                 {"width", K0.width}, {"height", K0.height},
                                                 {"depth_scale", *samples[0].depth_scale * 1000.0}});
  WriteModel(samples[0], manifest, staging.path() / "models", o.object);
  staging.Commit();

  BopExportSummary sum;
  sum.images = samples.size();
  sum.cameras = distinct.size();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace gf
