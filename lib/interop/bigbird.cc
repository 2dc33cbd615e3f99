#include "interop/bigbird.h"

#include <Eigen/Eigenvalues>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ constants only
#include <opencv2/imgproc.hpp>
#include <regex>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/transform.h"
#include "interop/hdf5.h"
#include "io/capture.h"
#include "io/image_decode.h"
#include "io/png_writer.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

// BigBIRD's arrays in the types the importer uses, each checked as it is read.
class H5In {
 public:
  explicit H5In(const fs::path& file) : file_(file) {}
  bool Has(const std::string& key) const { return file_.Has(key); }
  /// A float array whose shape, size-1 dimensions dropped, is rows x cols (cols 1: a vector).
  Eigen::MatrixXd Doubles(const std::string& key, int rows, int cols) const {
    std::vector<uint64_t> dims;
    if (rows > 1) dims.push_back(rows);
    if (cols > 1) dims.push_back(cols);
    const std::vector<double> v = file_.Doubles(key, dims);
    Eigen::MatrixXd m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        v.data(), rows, cols);
    if (!m.allFinite()) throw InputError(file_.path(), key + ": NaN or infinite values");
    return m;
  }
  Eigen::Isometry3d Rigid(const std::string& key) const {
    const Eigen::Matrix4d M = Doubles(key, 4, 4);
    std::string why;
    if (!IsRigid(M, 1e-5, &why)) throw InputError(file_.path(), key + ": not a rigid transform (" + why + ")");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.matrix() = M;
    return NearestRigid(T.linear(), T.translation());
  }
  /// A uint16 image of rows x cols.
  cv::Mat Uint16Image(const std::string& key, int rows, int cols) const {
    cv::Mat m(rows, cols, CV_16U);
    file_.Uint16s(key, {uint64_t(rows), uint64_t(cols)}, m.ptr<uint16_t>());
    return m;
  }

 private:
  Hdf5Reader file_;
};

struct Sensor {
  std::string id;  // "NP1"
  int number = 0;
  PinholeCamera depth_K, rgb_K;
  Eigen::Isometry3d T_rgb_ref, T_ir_ref;  // H_NPi_from_NP5, H_NPi_ir_from_NP5
  double depth_scale_m = 1e-4;          // metres per raw unit
  double bias_raw = 0;
};

PinholeCamera CameraFromK(const Eigen::Matrix3d& K, int width, int height) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = K(0, 0);
  c.fy = K(1, 1);
  c.cx = K(0, 2);
  c.cy = K(1, 2);
  return c;
}

std::string Substitute(std::string key, int number) {
  const auto at = key.find("{i}");
  if (at != std::string::npos) key.replace(at, 3, std::to_string(number));
  return key;
}

// The turntable recovered from the poses (T_ref_obj at each angle): a turn about one axis.
struct Turntable {
  Eigen::Isometry3d T_ref_table = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_table_obj = Eigen::Isometry3d::Identity();  // at turntable_deg = 0
  std::map<int, double> turntable_deg;                             // by file angle
  double misfit_m = 0, misfit_deg = 0;
  int worst_angle = 0;
};

Turntable FitTurntable(const std::map<int, Eigen::Isometry3d>& T_ref_obj, const fs::path& first_pose_file) {
  if (T_ref_obj.size() < 3) throw InputError(first_pose_file, "fewer than 3 angles: the turntable axis needs 3 poses");
  const int a0 = T_ref_obj.begin()->first;
  const Eigen::Isometry3d& T0 = T_ref_obj.begin()->second;
  // Relative motions M_a = T_ref_obj(a) inv(T_ref_obj(a0)) are turns about the axis: (R_a - I) n = 0.
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Isometry3d> M;
  for (const auto& [a, T] : T_ref_obj) {
    M.push_back(T * T0.inverse());
    const Eigen::Matrix3d D = M.back().linear() - Eigen::Matrix3d::Identity();
    S += D.transpose() * D;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);
  Eigen::Vector3d n = eig.eigenvectors().col(0);
  if (n.dot(T0.linear().col(2)) < 0) n = -n;  // up: the board's own +z side
  // The axis point in the board plane: (I - R_a) p = t_a for every a, and n.p = n.o (o: board origin).
  Eigen::MatrixXd A(3 * M.size() + 1, 3);
  Eigen::VectorXd b(3 * M.size() + 1);
  for (size_t k = 0; k < M.size(); ++k) {
    A.block<3, 3>(3 * k, 0) = Eigen::Matrix3d::Identity() - M[k].linear();
    b.segment<3>(3 * k) = M[k].translation();
  }
  A.row(3 * M.size()) = n.transpose();
  b(3 * M.size()) = n.dot(T0.translation());
  const Eigen::Vector3d p = A.colPivHouseholderQr().solve(b);

  Turntable t;
  Eigen::Vector3d x = T0.linear().col(0) - n * n.dot(T0.linear().col(0));
  if (x.norm() < 1e-6) x = n.unitOrthogonal();
  x.normalize();
  t.T_ref_table.linear().col(0) = x;
  t.T_ref_table.linear().col(1) = n.cross(x);
  t.T_ref_table.linear().col(2) = n;
  t.T_ref_table.translation() = p;
  const Eigen::Isometry3d T_table_obj_a0 = t.T_ref_table.inverse() * T0;
  t.T_table_obj = RotZ(-a0 * M_PI / 180) * T_table_obj_a0;
  for (const auto& [a, T] : T_ref_obj) {
    // The angle of the turn about n, unwrapped to the file's nominal angle.
    const Eigen::Matrix3d R_rel = t.T_ref_table.linear().transpose() * (T * T0.inverse()).linear() * t.T_ref_table.linear();
    double theta = std::atan2(R_rel(1, 0) - R_rel(0, 1), R_rel(0, 0) + R_rel(1, 1)) * 180 / M_PI + a0;
    theta += 360 * std::round((a - theta) / 360);
    t.turntable_deg[a] = theta;
    const Eigen::Isometry3d predicted = t.T_ref_table * RotZ(theta * M_PI / 180) * t.T_table_obj;
    const double dt = (predicted.translation() - T.translation()).norm();
    const double dr = RotationAngle(predicted.linear(), T.linear()) * 180 / M_PI;
    if (dt > t.misfit_m || dr > t.misfit_deg) t.worst_angle = a;
    t.misfit_m = std::max(t.misfit_m, dt);
    t.misfit_deg = std::max(t.misfit_deg, dr);
  }
  return t;
}

// YCB's filter: a reading is dropped when the most different reading in its window (zeros included)
// differs by more than `thresh`; the border the window does not fit is kept, as there.
void FilterDiscontinuities(cv::Mat* depth, int window, int thresh) {
  const int r = window / 2;
  if (depth->rows < window || depth->cols < window) return;
  // The window's minimum and maximum (OpenCV's min/max filters, vectorised) instead of the script's
  // loop over the window: the same readings dropped, at a few per cent of the time.
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(window, window));
  cv::Mat lo, hi;
  cv::erode(*depth, lo, kernel);
  cv::dilate(*depth, hi, kernel);
  for (int v = r; v < depth->rows - r; ++v) {
    uint16_t* row = depth->ptr<uint16_t>(v);
    const uint16_t* lo_row = lo.ptr<uint16_t>(v);
    const uint16_t* hi_row = hi.ptr<uint16_t>(v);
    for (int u = r; u < depth->cols - r; ++u) {
      const int mid = row[u];
      if (mid != 0 && std::max(mid - lo_row[u], hi_row[u] - mid) > thresh) row[u] = 0;
    }
  }
}

std::string FrameName(const std::string& sensor, int angle) { return sensor + "_" + std::to_string(angle); }

fs::path PoseFile(const fs::path& dir, int angle) {
  return dir / "poses" / ("NP5_" + std::to_string(angle) + "_pose.h5");
}

struct Angles {
  std::set<int> all;        // every pose file's angle: all of them go into the axis fit
  std::vector<int> chosen;  // the angles to import
};

// Every poses/NP5_<a>_pose.h5, an unbroken sequence of equal steps; `wanted` empty = all of them.
Angles ReadAngles(const fs::path& dir, const std::vector<int>& wanted) {
  std::error_code ec;
  Angles angles;
  std::set<int>& all = angles.all;
  const std::regex pose_name("NP5_([0-9]+)_pose\\.h5");
  if (fs::is_directory(dir / "poses", ec))
    for (const auto& e : fs::directory_iterator(dir / "poses")) {
      std::smatch m;
      const std::string name = e.path().filename().string();
      if (std::regex_match(name, m, pose_name)) all.insert(std::stoi(m[1]));
    }
  if (all.size() < 3) throw InputError(dir / "poses", "fewer than 3 NP5_<angle>_pose.h5 files");
  const int step = *std::next(all.begin()) - *all.begin();
  for (int k = 0, a = *all.begin(); a <= *all.rbegin(); ++k, a += step)
    if (!all.count(a))
      throw InputError(PoseFile(dir, a), "missing: a gap in the angle sequence (step " + std::to_string(step) + " deg)");
  if (static_cast<int>(all.size()) != (*all.rbegin() - *all.begin()) / step + 1)
    throw InputError(dir / "poses", "angles are not equally spaced");
  for (int a : wanted.empty() ? std::vector<int>(all.begin(), all.end()) : wanted) {
    if (!all.count(a)) throw InputError(PoseFile(dir, a), "missing");
    angles.chosen.push_back(a);
  }
  return angles;
}

// The turntable axis and table plane from every angle's pose, which must all fit one turn.
Turntable ReadTurntable(const fs::path& dir, const std::set<int>& angles, const BigbirdImportOptions& o) {
  std::map<int, Eigen::Isometry3d> T_ref_obj;
  for (int a : angles) T_ref_obj[a] = H5In(PoseFile(dir, a)).Rigid("H_table_from_reference_camera").inverse();
  const Turntable table = FitTurntable(T_ref_obj, PoseFile(dir, *angles.begin()));
  if (table.misfit_m > o.max_pose_misfit_m || table.misfit_deg > o.max_pose_misfit_deg)
    throw InputError(PoseFile(dir, table.worst_angle),
                     "H_table_from_reference_camera: not a turn about the axis of the other poses (" +
                         std::to_string(table.misfit_m * 1000) + " mm, " + std::to_string(table.misfit_deg) + " deg off)");
  return table;
}

// Sensor NP<i> from calibration.h5; its image sizes from its files at `first_angle`.
Sensor ReadSensor(const fs::path& dir, const H5In& calib, const fs::path& calib_file, int i, int first_angle,
                  const BigbirdImportOptions& o) {
  Sensor s;
  s.id = "NP" + std::to_string(i);
  s.number = i;
  const std::string& id = s.id;
  const cv::Mat first = H5In(dir / (FrameName(id, first_angle) + ".h5")).Uint16Image("depth", 480, 640);
  s.depth_K = CameraFromK(calib.Doubles(id + "_depth_K", 3, 3), first.cols, first.rows);
  const fs::path jpg = dir / (FrameName(id, first_angle) + ".jpg");
  const cv::Size rgb_size = ReadImageSize(jpg);
  s.rgb_K = CameraFromK(calib.Doubles(id + "_rgb_K", 3, 3), rgb_size.width, rgb_size.height);
  s.T_rgb_ref = calib.Rigid("H_" + id + "_from_NP5");
  s.T_ir_ref = calib.Rigid("H_" + id + "_ir_from_NP5");
  const double key_scale = o.ignore_depth_scale_key ? 1.0 : calib.Doubles(id + "_ir_depth_scale", 1, 1)(0, 0);
  if (!(key_scale > 0)) throw InputError(calib_file, id + "_ir_depth_scale: must be > 0");
  s.depth_scale_m = key_scale * o.depth_scale_factor;
  if (!o.depth_bias_key.empty()) {
    const std::string key = Substitute(o.depth_bias_key, i);
    if (calib.Has(key)) s.bias_raw = calib.Doubles(key, 1, 1)(0, 0);
  }
  return s;
}

// The sensors asked for, or else every one that calibration.h5 and the files at `first_angle` have.
std::vector<Sensor> ReadSensors(const fs::path& dir, int first_angle, const BigbirdImportOptions& o) {
  const fs::path calib_file = dir / "calibration.h5";
  const H5In calib(calib_file);
  std::vector<Sensor> sensors;
  for (int i = 1; i <= 5; ++i) {
    const std::string id = "NP" + std::to_string(i);
    const bool wanted = o.cameras.empty() ? calib.Has(id + "_depth_K") && fs::exists(dir / (FrameName(id, first_angle) + ".h5"))
                                          : std::find(o.cameras.begin(), o.cameras.end(), id) != o.cameras.end();
    if (wanted) sensors.push_back(ReadSensor(dir, calib, calib_file, i, first_angle, o));
  }
  if (sensors.empty()) throw InputError(calib_file, "no sensor with depth files (NP<i>_depth_K and NP<i>_<angle>.h5)");
  return sensors;
}

// The capture's cameras (the depth cameras) and frames, sensor by sensor, without its folder.
Capture CaptureLayout(const std::vector<Sensor>& sensors, const std::vector<int>& angles, const Turntable& table,
                      const BigbirdImportOptions& o) {
  Capture capture;
  capture.depth_scale = o.out_depth_scale;
  capture.T_table_obj = table.T_table_obj;
  for (const auto& s : sensors) {
    CaptureCamera cam;
    cam.id = s.id;
    cam.intrinsics = s.depth_K;
    cam.T_table_cam = table.T_ref_table.inverse() * s.T_ir_ref.inverse();
    capture.cameras.push_back(cam);
  }
  for (const auto& s : sensors)
    for (int a : angles) {
      CaptureFrame f;
      f.camera = s.id;
      f.turntable_deg = table.turntable_deg.at(a);
      const std::string name = FrameName(s.id, a);
      f.rgb = "rgb/" + name + ".png";
      f.depth = "depth/" + name + ".png";
      f.mask = "mask/" + name + ".png";
      capture.frames.push_back(f);
    }
  return capture;
}

struct Job {
  const Sensor* sensor;
  int angle;
};

// One job a frame, in the order of CaptureLayout's frames.
std::vector<Job> Jobs(const std::vector<Sensor>& sensors, const std::vector<int>& angles) {
  std::vector<Job> jobs;
  for (const auto& s : sensors)
    for (int a : angles) jobs.push_back({&s, a});
  return jobs;
}

// Every input exists before any work, so that a missing file names itself first.
void CheckInputsExist(const fs::path& dir, const std::vector<Job>& jobs) {
  std::error_code ec;
  for (const auto& j : jobs) {
    const std::string name = FrameName(j.sensor->id, j.angle);
    for (const fs::path& f : {dir / (name + ".h5"), dir / (name + ".jpg"), dir / "masks" / (name + "_mask.pbm")})
      if (!fs::is_regular_file(f, ec)) throw InputError(f, "no such file");
  }
}

struct FrameInput {
  cv::Mat raw;   // uint16 raw depth, in the depth camera
  cv::Mat rgb;   // in the RGB camera, decoded at 1/rgb_scale of its size
  cv::Mat mask;  // in the RGB camera (full size), black = object
  int rgb_scale = 1;
};

int ReducedColourFlag(int scale) {
  switch (scale) {
    case 2: return cv::IMREAD_REDUCED_COLOR_2;
    case 4: return cv::IMREAD_REDUCED_COLOR_4;
    case 8: return cv::IMREAD_REDUCED_COLOR_8;
    default: return cv::IMREAD_COLOR;
  }
}

// A BigBIRD mask as OpenCV's grayscale read gives it (black 0 = object, white 255). Binary PBM (P4, what
// BigBIRD ships) is unpacked here with a table, 8 pixels a byte: OpenCV's PxM decoder took ~5% of the
// import; anything else (ASCII P1, another format) goes to OpenCV. Empty when unreadable.
cv::Mat ReadMask(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  size_t at = 0;
  // The header: "P4", then width and height as whitespace-separated decimals (comments from '#' to the
  // end of a line), then one whitespace character before the packed rows.
  auto skip_space = [&] {
    while (at < bytes.size()) {
      if (bytes[at] == '#') {
        while (at < bytes.size() && bytes[at] != '\n') ++at;
      } else if (std::isspace(static_cast<unsigned char>(bytes[at]))) {
        ++at;
      } else {
        break;
      }
    }
  };
  auto number = [&]() -> long {
    skip_space();
    long v = 0;
    size_t digits = 0;
    while (at < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[at])) && digits < 7) {
      v = 10 * v + (bytes[at++] - '0');
      ++digits;
    }
    return digits ? v : -1;
  };
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '4') return DecodeWithOpenCv(bytes, cv::IMREAD_GRAYSCALE);
  at = 2;
  const long w = number(), h = number();
  if (w <= 0 || h <= 0 || at >= bytes.size() || !std::isspace(static_cast<unsigned char>(bytes[at]))) return {};
  ++at;
  const size_t stride = (size_t(w) + 7) / 8;
  if (bytes.size() - at < stride * size_t(h)) return {};
  static const auto kUnpacked = [] {
    std::array<std::array<uint8_t, 8>, 256> t{};
    for (int b = 0; b < 256; ++b)
      for (int k = 0; k < 8; ++k) t[b][k] = (b >> (7 - k)) & 1 ? 0 : 255;  // PBM: 1 = black
    return t;
  }();
  cv::Mat mask(int(h), int(w), CV_8U);
  std::vector<uint8_t> row(stride * 8);
  for (int y = 0; y < h; ++y) {
    const auto* packed = reinterpret_cast<const uint8_t*>(bytes.data() + at + size_t(y) * stride);
    for (size_t i = 0; i < stride; ++i) std::memcpy(&row[8 * i], kUnpacked[packed[i]].data(), 8);
    std::memcpy(mask.ptr<uint8_t>(y), row.data(), size_t(w));
  }
  return mask;
}

// One frame's depth, colour and mask, checked against the sensor's image sizes.
FrameInput ReadFrame(const fs::path& dir, const Sensor& s, const std::string& name, int rgb_scale) {
  FrameInput in;
  in.raw = H5In(dir / (name + ".h5")).Uint16Image("depth", s.depth_K.height, s.depth_K.width);
  const fs::path jpg = dir / (name + ".jpg");
  {
    std::ifstream file(jpg, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    if (!bytes.empty()) in.rgb = DecodeWithOpenCv(bytes, ReducedColourFlag(rgb_scale));
  }
  in.rgb_scale = rgb_scale;
  if (in.rgb.empty()) throw InputError(jpg, "cannot be read as an image");
  // The DCT-scaled decode is ceil(size / scale) (and a PNG or other non-JPEG file under .jpg, which
  // OpenCV resizes by area, the same).
  const int rgb_w = (s.rgb_K.width + rgb_scale - 1) / rgb_scale, rgb_h = (s.rgb_K.height + rgb_scale - 1) / rgb_scale;
  if (in.rgb.cols != rgb_w || in.rgb.rows != rgb_h) throw InputError(jpg, "size differs from the camera's first image");
  const fs::path mask_file = dir / "masks" / (name + "_mask.pbm");
  in.mask = ReadMask(mask_file);
  if (in.mask.empty()) throw InputError(mask_file, "cannot be read as an image");
  if (in.mask.cols != s.rgb_K.width || in.mask.rows != s.rgb_K.height)
    throw InputError(mask_file, std::to_string(in.mask.cols) + "x" + std::to_string(in.mask.rows) +
                                    ", but the RGB image is " + std::to_string(s.rgb_K.width) + "x" +
                                    std::to_string(s.rgb_K.height));
  return in;
}

// A depth pixel's point seen from the RGB camera, at the nearest RGB pixel.
class RgbLookup {
 public:
  RgbLookup(const Sensor& s, const FrameInput& in)
      : s_(s), T_rgb_ir_(s.T_rgb_ref * s.T_ir_ref.inverse()), rgb_(in.rgb), mask_(in.mask), rgb_scale_(in.rgb_scale) {}
  /// Whether depth pixel (u, v) at depth z (m) lands on the object; its colour into `colour` (if
  /// given) whenever it lands in the image.
  bool OnMask(double u, double v, double z, cv::Vec3b* colour) const {
    const Eigen::Vector3d p_rgb = T_rgb_ir_ * s_.depth_K.Backproject(u, v, z);
    if (p_rgb.z() <= 0) return false;
    const Eigen::Vector2d px = s_.rgb_K.Project(p_rgb);
    // Nearest pixel; floor(x + 0.5) is lround for every x that lands in the image, and far cheaper.
    const int x = static_cast<int>(std::floor(px.x() + 0.5)), y = static_cast<int>(std::floor(px.y() + 0.5));
    if (x < 0 || y < 0 || x >= mask_.cols || y >= mask_.rows) return false;
    // The reduced decode's pixel that holds full-size pixel (x, y).
    if (colour) *colour = rgb_.at<cv::Vec3b>(y / rgb_scale_, x / rgb_scale_);
    return mask_.at<uint8_t>(y, x) < 128;
  }

 private:
  const Sensor& s_;
  const Eigen::Isometry3d T_rgb_ir_;
  const cv::Mat& rgb_;
  const cv::Mat& mask_;
  const int rgb_scale_;
};

// The nearest and farthest readings in a `window` square around each pixel; no reading around: 65535
// nearest, 0 farthest.
void ReadingRange(const cv::Mat& raw, int window, cv::Mat* near_raw, cv::Mat* far_raw) {
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(window, window));
  cv::Mat none_far = raw.clone();
  none_far.setTo(65535, raw == 0);
  cv::erode(none_far, *near_raw, kernel);
  cv::dilate(raw, *far_raw, kernel);
}

struct FrameOutput {
  cv::Mat depth, mask, rgb;  // all in the depth camera
};

// Depth in the capture's unit, and each depth pixel's mask (255 = object) and colour from the RGB camera.
FrameOutput ConvertFrame(const FrameInput& in, const Sensor& s, const BigbirdImportOptions& o) {
  const cv::Mat& raw = in.raw;
  const RgbLookup rgb(s, in);
  FrameOutput out;
  out.depth = cv::Mat(raw.size(), CV_16U, cv::Scalar(0));
  out.mask = cv::Mat(raw.size(), CV_8U, cv::Scalar(0));
  out.rgb = cv::Mat(raw.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  // Pixels without a reading (grazing faces, shadows) take the mask when the nearest and farthest
  // readings around them (a fill_window square) both land on the object in the RGB mask: then the
  // pixel's own surface, which lies in between on a smooth object, does too.
  cv::Mat near_raw, far_raw;
  if (o.fill_window > 0) ReadingRange(raw, o.fill_window, &near_raw, &far_raw);
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      const int r = raw.at<uint16_t>(v, u);
      if (r == 0 && o.fill_window > 0) {
        const int lo = near_raw.at<uint16_t>(v, u), hi = far_raw.at<uint16_t>(v, u);
        if (hi == 0 || lo == 65535) continue;
        if (rgb.OnMask(u, v, (lo - s.bias_raw) * s.depth_scale_m, &out.rgb.at<cv::Vec3b>(v, u)) &&
            rgb.OnMask(u, v, (hi - s.bias_raw) * s.depth_scale_m, nullptr))
          out.mask.at<uint8_t>(v, u) = 255;
        continue;
      }
      if (r == 0) continue;
      const double z = (r - s.bias_raw) * s.depth_scale_m;
      if (!(z > 0)) continue;
      out.depth.at<uint16_t>(v, u) = static_cast<uint16_t>(std::min(65535.0, std::round(z / o.out_depth_scale)));
      if (rgb.OnMask(u, v, z, &out.rgb.at<cv::Vec3b>(v, u))) out.mask.at<uint8_t>(v, u) = 255;
    }
  return out;
}

// One frame read, filtered, converted and written under `staging`.
void ImportFrame(const fs::path& dir, const fs::path& staging, const Job& job, const BigbirdImportOptions& o) {
  const Sensor& s = *job.sensor;
  const std::string name = FrameName(s.id, job.angle);
  FrameInput in = ReadFrame(dir, s, name, o.rgb_decode_scale);
  if (o.discontinuity_raw > 0) FilterDiscontinuities(&in.raw, o.discontinuity_window, o.discontinuity_raw);
  const FrameOutput out = ConvertFrame(in, s, o);
  WritePngStaged(staging / "depth" / (name + ".png"), out.depth);  // staging: a StagingDir
  WritePngStaged(staging / "mask" / (name + ".png"), out.mask);
  WritePngStaged(staging / "rgb" / (name + ".png"), out.rgb);
}

// Every frame, in parallel; the first error (in time) is rethrown once all have ended.
void ImportFrames(const fs::path& dir, const fs::path& staging, const std::vector<Job>& jobs,
                  const BigbirdImportOptions& o, int threads) {
  std::mutex error_mutex;
  std::exception_ptr first_error;
  ParallelFor(jobs.size(), threads, [&](size_t k) {
    try {
      ImportFrame(dir, staging, jobs[k], o);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error) first_error = std::current_exception();
    }
  });
  if (first_error) std::rethrow_exception(first_error);
}

// capture.json's record of where the capture came from and how it was read.
nlohmann::json ImportRecord(const fs::path& dir, const BigbirdImportOptions& o, const Turntable& table) {
  return {{"format", "bigbird"},
          {"dir", dir.string()},
          {"depth_scale_factor", o.depth_scale_factor},
          {"ignore_depth_scale_key", o.ignore_depth_scale_key},
          {"depth_bias_key", o.depth_bias_key},
          {"discontinuity_raw", o.discontinuity_raw},
          {"discontinuity_window", o.discontinuity_window},
          {"masks", "RGB masks sampled at each depth pixel's point"},
          {"fill_window", o.fill_window},
          {"rgb_decode_scale", o.rgb_decode_scale},
          {"axis_misfit_m", table.misfit_m},
          {"axis_misfit_deg", table.misfit_deg}};
}

}  // namespace

std::string BigbirdImportOptions::Check() const {
  for (const auto& c : cameras)
    if (!std::regex_match(c, std::regex("NP[1-5]"))) return "cameras must be NP1..NP5, not '" + c + "'";
  for (int a : angles)
    if (a < 0 || a >= 360) return "angles must be in [0, 360)";
  // A repeated sensor or angle would write one frame twice under one file name.
  if (std::set<std::string>(cameras.begin(), cameras.end()).size() != cameras.size()) return "cameras repeat";
  if (std::set<int>(angles.begin(), angles.end()).size() != angles.size()) return "angles repeat";
  if (!(depth_scale_factor > 0) || !std::isfinite(depth_scale_factor)) return "depth_scale_factor must be > 0";
  if (discontinuity_raw < 0) return "discontinuity_raw must be >= 0 (0 = off)";
  if (discontinuity_window < 3 || discontinuity_window % 2 == 0) return "discontinuity_window must be odd and >= 3";
  if (!(max_pose_misfit_m > 0 && max_pose_misfit_deg > 0)) return "the pose misfit bounds must be > 0";
  if (fill_window < 0 || (fill_window > 0 && fill_window % 2 == 0)) return "fill_window must be 0 or odd";
  if (!(out_depth_scale > 0 && out_depth_scale <= 0.01)) return "out_depth_scale must be in (0, 0.01]";
  if (rgb_decode_scale != 1 && rgb_decode_scale != 2 && rgb_decode_scale != 4 && rgb_decode_scale != 8)
    return "rgb_decode_scale must be 1, 2, 4 or 8";
  return {};
}

BigbirdImportSummary ImportBigbird(const fs::path& dir, const fs::path& out_dir, const BigbirdImportOptions& o,
                                   int threads) {
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "no such folder");

  const Angles angles = ReadAngles(dir, o.angles);
  const Turntable table = ReadTurntable(dir, angles.all, o);
  const std::vector<Sensor> sensors = ReadSensors(dir, angles.chosen[0], o);
  Capture capture = CaptureLayout(sensors, angles.chosen, table, o);
  const std::vector<Job> jobs = Jobs(sensors, angles.chosen);
  CheckInputsExist(dir, jobs);

  StagingDir staging(out_dir);
  for (const char* sub : {"rgb", "depth", "mask"}) fs::create_directories(staging.path() / sub);
  ImportFrames(dir, staging.path(), jobs, o, threads);
  capture.dir = staging.path();
  capture.extra["object"] = dir.filename().string();
  capture.extra["imported_from"] = ImportRecord(dir, o, table);
  WriteCapture(capture);
  staging.Commit();

  BigbirdImportSummary sum;
  sum.frames = jobs.size();
  for (const auto& s : sensors) sum.cameras.push_back(s.id);
  sum.angles = angles.chosen.size();
  sum.axis_misfit_m = table.misfit_m;
  sum.axis_misfit_deg = table.misfit_deg;
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace gf
