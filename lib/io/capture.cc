#include "io/capture.h"

#include <libdeflate.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_ constants only
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/transform.h"
#include "io/image_decode.h"
#include "io/png_reader.h"
#include "io/png_writer.h"

namespace fs = std::filesystem;

namespace gf {

const CaptureCamera& Capture::camera(const std::string& id) const {
  for (const auto& c : cameras)
    if (c.id == id) return c;
  throw InputError(dir / "capture.json", "no camera '" + id + "'");
}

Eigen::Isometry3d Capture::T_cam_obj(const CaptureFrame& frame) const {
  if (frame.T_cam_obj) return *frame.T_cam_obj;
  return camera(frame.camera).T_table_cam.inverse() * RotZ(frame.turntable_deg * M_PI / 180.0) *
         T_table_obj;
}

Eigen::Isometry3d Capture::T_table_cam(const CaptureFrame& frame) const {
  if (!frame.T_cam_obj) return camera(frame.camera).T_table_cam;
  return RotZ(frame.turntable_deg * M_PI / 180.0) * T_table_obj * frame.T_cam_obj->inverse();
}

bool Capture::has_frame_poses() const {
  return std::any_of(frames.begin(), frames.end(), [](const CaptureFrame& f) { return f.T_cam_obj.has_value(); });
}

Capture ReadCapture(const fs::path& dir_or_file) {
  const fs::path file = fs::is_directory(dir_or_file) ? dir_or_file / "capture.json" : dir_or_file;
  const nlohmann::json j = ReadJsonFile(file);
  Capture c;
  c.dir = file.parent_path();
  WithJsonErrors(file, [&] {
    if (!j.is_object()) throw ValueError("capture.json must be a JSON object");
    c.depth_scale = j.value("depth_scale", 0.001);
    if (!(c.depth_scale > 0) || !std::isfinite(c.depth_scale))
      throw ValueError("depth_scale must be a positive number");
    if (j.contains("T_table_obj")) {
      try {
        c.T_table_obj = TransformFromJson(j["T_table_obj"]);
      } catch (const ValueError& e) {
        throw ValueError(std::string("T_table_obj: ") + e.what());
      }
    }
    for (const auto& jc : j.at("cameras")) {
      CaptureCamera cam;
      cam.id = jc.at("id").get<std::string>();
      try {
        cam.intrinsics = CameraFromJson(jc);
        cam.T_table_cam = TransformFromJson(jc.at("T_table_cam"));
      } catch (const ValueError& e) {
        throw ValueError("camera '" + cam.id + "': " + e.what());
      }
      for (const auto& other : c.cameras)
        if (other.id == cam.id) throw ValueError("camera '" + cam.id + "' listed twice");
      c.cameras.push_back(cam);
    }
    if (c.cameras.empty()) throw ValueError("no cameras");
    for (const auto& jf : j.at("frames")) {
      CaptureFrame f;
      const std::string which = "frame " + std::to_string(c.frames.size());
      f.camera = jf.at("camera").get<std::string>();
      f.turntable_deg = jf.at("turntable_deg").get<double>();
      if (!std::isfinite(f.turntable_deg)) throw ValueError("non-finite turntable_deg");
      if (jf.contains("T_cam_obj")) {
        try {
          f.T_cam_obj = TransformFromJson(jf["T_cam_obj"]);
        } catch (const ValueError& e) {
          throw ValueError(which + " (" + jf.value("depth", std::string()) + "): T_cam_obj: " + e.what());
        }
      }
      f.rgb = jf.value("rgb", "");
      f.depth = jf.at("depth").get<std::string>();
      f.mask = jf.value("mask", "");
      bool known = false;
      for (const auto& cam : c.cameras) known = known || cam.id == f.camera;
      if (!known) throw ValueError("frame refers to unknown camera '" + f.camera + "'");
      c.frames.push_back(f);
    }
    if (c.frames.empty()) throw ValueError("no frames");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() != "depth_scale" && it.key() != "T_table_obj" && it.key() != "cameras" &&
          it.key() != "frames")
        c.extra[it.key()] = it.value();
    }
  });
  return c;
}

nlohmann::json CaptureToJson(const Capture& c) {
  nlohmann::json j = c.extra;
  j["depth_scale"] = c.depth_scale;
  j["T_table_obj"] = TransformToJson(c.T_table_obj);
  j["cameras"] = nlohmann::json::array();
  for (const auto& cam : c.cameras) {
    nlohmann::json jc = CameraToJson(cam.intrinsics);
    jc["id"] = cam.id;
    jc["T_table_cam"] = TransformToJson(cam.T_table_cam);
    j["cameras"].push_back(jc);
  }
  j["frames"] = nlohmann::json::array();
  for (const auto& f : c.frames) {
    nlohmann::json jf = {{"camera", f.camera}, {"turntable_deg", f.turntable_deg}, {"depth", f.depth}};
    if (!f.rgb.empty()) jf["rgb"] = f.rgb;
    if (!f.mask.empty()) jf["mask"] = f.mask;
    if (f.T_cam_obj) jf["T_cam_obj"] = TransformToJson(*f.T_cam_obj);
    j["frames"].push_back(jf);
  }
  return j;
}

void WriteCapture(const Capture& capture) {
  WriteJsonFile(capture.dir / "capture.json", CaptureToJson(capture));
}

namespace {

const unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

// Why `bytes` (a whole PNG) would make libpng fail, or "" when its chunk structure is sound. libpng
// reports such failures on stderr itself before OpenCV returns an empty image; checked here first, the
// reason is ours. CRCs cover a corrupt byte anywhere; ~0.1 ms for a 300 KB depth image.
std::string PngDefect(const std::vector<unsigned char>& bytes) {
  size_t at = 8;
  bool first = true;
  while (true) {
    if (at + 8 > bytes.size())
      return first ? "truncated PNG (no IHDR chunk)" : "truncated PNG (ends at byte " + std::to_string(bytes.size()) +
                                                            " before its IEND chunk)";
    const uint32_t length = BigEndian32(&bytes[at]);
    const std::string type(reinterpret_cast<const char*>(&bytes[at + 4]), 4);
    if (first && type != "IHDR") return "corrupt PNG (the first chunk is not IHDR)";
    if (length > bytes.size() || at + 12 + size_t(length) > bytes.size())
      return "truncated PNG (its " + type + " chunk at byte " + std::to_string(at) + " runs past the end, byte " +
             std::to_string(bytes.size()) + ")";
    const uint32_t crc = libdeflate_crc32(0, &bytes[at + 4], 4 + size_t(length));
    if (crc != BigEndian32(&bytes[at + 8 + length]))
      return "corrupt PNG (CRC mismatch in its " + type + " chunk at byte " + std::to_string(at) + ")";
    if (type == "IEND") return "";
    at += 12 + size_t(length);
    first = false;
  }
}

}  // namespace

cv::Mat ReadImageFile(const fs::path& file, int imread_flags, const std::string& what) {
  const std::string unreadable = what.empty() ? "unreadable image" : "unreadable " + what + " image";
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, unreadable + ": cannot open");
  // Read in one call, by the file's size (istreambuf_iterator's byte at a time was 2% of fuse).
  std::error_code ec;
  const uintmax_t size = fs::file_size(file, ec);
  if (ec || !fs::is_regular_file(file, ec)) throw InputError(file, unreadable + ": not a regular file");
  std::vector<unsigned char> bytes(size);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)) ||
      in.peek() != std::char_traits<char>::eof())
    throw InputError(file, unreadable + ": cannot read");
  // imdecode asserts on no bytes (a cv::Exception, not an empty Mat).
  if (bytes.empty()) throw InputError(file, unreadable + ": empty file");
  // imdecode picks its decoder by the bytes, and some of Debian's (GDCM's DICOM reader) abort the process on
  // bad input; ours are PNG (every capture image) and JPEG (a camera's gray frame), nothing else.
  const bool png = bytes.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, bytes.begin());
  const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
  if (!png && !jpeg) throw InputError(file, unreadable + ": not a PNG or JPEG image");
  if (png)
    if (const std::string defect = PngDefect(bytes); !defect.empty()) throw InputError(file, unreadable + ": " + defect);
  cv::Mat m;
  const std::string_view view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (png && DecodePngFast(view, imread_flags, &m)) return m;
  std::string opencv_error;  // a decoder's own assertion on bytes it cannot take
  m = DecodeWithOpenCv(view, imread_flags, &opencv_error);
  if (!opencv_error.empty()) throw InputError(file, unreadable + ": " + opencv_error);
  if (m.empty()) throw InputError(file, unreadable);
  return m;
}

namespace {
cv::Mat ReadImage(const fs::path& file, int flags, int type, const char* what, const PinholeCamera& cam) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, std::string("missing ") + what + " image");
  cv::Mat m = ReadImageFile(file, flags, what);
  if (m.type() != type) throw InputError(file, std::string(what) + " image has the wrong pixel type");
  if (m.cols != cam.width || m.rows != cam.height)
    throw InputError(file, std::string(what) + " image is " + std::to_string(m.cols) + "x" +
                               std::to_string(m.rows) + " but the camera is " + std::to_string(cam.width) +
                               "x" + std::to_string(cam.height));
  return m;
}
}  // namespace

cv::Mat ReadDepthImage(const fs::path& file, const PinholeCamera& camera) {
  return ReadImage(file, cv::IMREAD_ANYDEPTH, CV_16U, "16-bit depth", camera);
}
cv::Mat ReadMaskImage(const fs::path& file, const PinholeCamera& camera) {
  return ReadImage(file, cv::IMREAD_GRAYSCALE, CV_8U, "mask", camera);
}
cv::Mat ReadColorImage(const fs::path& file, const PinholeCamera& camera) {
  return ReadImage(file, cv::IMREAD_COLOR, CV_8UC3, "colour", camera);
}

void WritePng(const fs::path& file, const cv::Mat& image) {
  // One encoder for every PNG we write: libpng's took a fifth of segment's CPU on its masks alone.
  WritePngFast(file, image);
}

void CheckRgbMatchesDepth(const Capture& capture, const CaptureFrame& f, const cv::Mat& depth) {
  if (f.rgb.empty()) return;
  const fs::path rgb_file = capture.path_of(f.rgb);
  const cv::Size s = ReadImageSize(rgb_file);
  if (s.width != depth.cols || s.height != depth.rows)
    throw InputError(rgb_file, "RGB image is " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                                   " but its depth image " + f.depth + " is " + std::to_string(depth.cols) + "x" +
                                   std::to_string(depth.rows));
}

cv::Size ReadImageSize(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "missing image");
  std::ifstream in(file, std::ios::binary);
  unsigned char head[24] = {0};
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() == 24 && std::equal(kPng, kPng + 8, head)) {
    if (std::string(reinterpret_cast<char*>(head + 12), 4) != "IHDR")
      throw InputError(file, "unreadable image: corrupt PNG header");
    auto be32 = [&](int at) {
      return (int(head[at]) << 24) | (int(head[at + 1]) << 16) | (int(head[at + 2]) << 8) | int(head[at + 3]);
    };
    const int w = be32(16), h = be32(20);
    if (w <= 0 || h <= 0) throw InputError(file, "unreadable image: corrupt PNG header");
    return {w, h};
  }
  return ReadImageFile(file, cv::IMREAD_UNCHANGED, "").size();
}

}  // namespace gf
