#include "io/manifest.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/transform.h"

namespace gf {

namespace {

// A manifest's non-blank lines and their line numbers (from 1).
struct ManifestLines {
  std::vector<std::string> text;
  std::vector<size_t> number;
};

ManifestLines ReadManifestLines(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "missing manifest");
  ManifestLines lines;
  std::string line;
  for (size_t n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    lines.text.push_back(std::move(line));
    lines.number.push_back(n);
  }
  return lines;
}

// Line `number` as a sample's JSON into `j`; what is wrong with it otherwise (empty: nothing).
std::string ParseSampleLine(const std::string& text, size_t number, nlohmann::json* j) {
  const std::string at = "line " + std::to_string(number);
  try {
    *j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    return at + " is not JSON";
  }
  if (!j->is_object() || !j->contains("id")) return at + " is not a sample (no id)";
  return {};
}

}  // namespace

std::vector<nlohmann::json> ReadManifest(const std::filesystem::path& file) {
  const ManifestLines lines = ReadManifestLines(file);
  std::vector<nlohmann::json> out(lines.text.size());
  for (size_t i = 0; i < out.size(); ++i)
    if (std::string why = ParseSampleLine(lines.text[i], lines.number[i], &out[i]); !why.empty())
      throw InputError(file, why);
  return out;
}

namespace {
// The keys LabelSample types; every other key goes to `extra`.
const char* const kTypedKeys[] = {"id",          "object",     "camera",  "split",       "turntable_deg",
                                  "gray",        "depth",      "mask",    "depth_scale", "intrinsics",
                                  "T_cam_obj",   "T_cam_grasp", "label12", "T_obj_grasp", "T_robot_cam", "T_cam_table",
                                  "gripper",     "mesh",       "srnet_target"};

std::string OptionalString(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_string()) return {};
  return j[key].get<std::string>();
}
std::optional<double> OptionalNumber(const nlohmann::json& j, const char* key) {
  if (!j.contains(key)) return std::nullopt;
  if (!j[key].is_number()) throw ValueError(std::string(key) + " is not a number");
  return j[key].get<double>();
}
}  // namespace

Eigen::Isometry3d LabelSample::T_cam_table_or_formula() const {
  if (T_cam_table) return *T_cam_table;
  return T_cam_obj * RotZ(-turntable_or_zero() * M_PI / 180);
}

LabelSample LabelSampleFromJson(const nlohmann::json& j, const std::filesystem::path& dir) {
  if (!j.is_object()) throw ValueError("a sample is a JSON object");
  try {
    LabelSample s;
    s.dir = dir;
    s.id = j.at("id").is_string() ? j.at("id").get<std::string>() : j.at("id").dump();
    s.object = j.at("object").get<std::string>();
    s.camera = OptionalString(j, "camera");
    s.split = OptionalString(j, "split");
    s.turntable_deg = OptionalNumber(j, "turntable_deg");
    s.gray = OptionalString(j, "gray");
    s.depth = OptionalString(j, "depth");
    s.mask = OptionalString(j, "mask");
    s.depth_scale = OptionalNumber(j, "depth_scale");
    if (j.contains("intrinsics")) s.intrinsics = CameraFromJson(j.at("intrinsics"));
    s.T_cam_obj = TransformFromJson(j.at("T_cam_obj"));
    s.T_cam_grasp = TransformFromJson(j.at("T_cam_grasp"));
    if (j.contains("label12")) s.label12 = j.at("label12").get<std::vector<double>>();
    if (j.contains("T_obj_grasp")) s.T_obj_grasp = TransformFromJson(j.at("T_obj_grasp"));
    if (j.contains("T_robot_cam")) s.T_robot_cam = TransformFromJson(j.at("T_robot_cam"));
    if (j.contains("T_cam_table")) s.T_cam_table = TransformFromJson(j.at("T_cam_table"));
    s.gripper = OptionalString(j, "gripper");
    s.mesh = OptionalString(j, "mesh");
    s.srnet_target = OptionalString(j, "srnet_target");
    for (const auto& item : j.items()) {
      const std::string& key = item.key();  // a structured binding cannot be captured before C++20 (clang)
      if (std::find_if(std::begin(kTypedKeys), std::end(kTypedKeys), [&](const char* k) { return key == k; }) ==
          std::end(kTypedKeys))
        s.extra[key] = item.value();
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw ValueError(e.what());
  }
}

nlohmann::json LabelSampleToJson(const LabelSample& s) {
  nlohmann::json j = s.extra.is_object() ? s.extra : nlohmann::json::object();
  j["id"] = s.id;
  j["object"] = s.object;
  auto string = [&](const char* key, const std::string& v) {
    if (!v.empty()) j[key] = v;
  };
  string("camera", s.camera);
  string("split", s.split);
  if (s.turntable_deg) j["turntable_deg"] = *s.turntable_deg;
  string("gray", s.gray);
  string("depth", s.depth);
  string("mask", s.mask);
  if (s.depth_scale) j["depth_scale"] = *s.depth_scale;
  if (s.intrinsics) j["intrinsics"] = CameraToJson(*s.intrinsics);
  j["T_cam_obj"] = TransformToJson(s.T_cam_obj);
  j["T_cam_grasp"] = TransformToJson(s.T_cam_grasp);
  if (!s.label12.empty()) j["label12"] = s.label12;
  if (s.T_obj_grasp) j["T_obj_grasp"] = TransformToJson(*s.T_obj_grasp);
  if (s.T_robot_cam) j["T_robot_cam"] = TransformToJson(*s.T_robot_cam);
  if (s.T_cam_table) j["T_cam_table"] = TransformToJson(*s.T_cam_table);
  string("gripper", s.gripper);
  string("mesh", s.mesh);
  string("srnet_target", s.srnet_target);
  return j;
}

std::vector<LabelSample> ReadLabelManifest(const std::filesystem::path& file, int threads) {
  const ManifestLines lines = ReadManifestLines(file);
  const size_t n = lines.text.size();
  // Each line's error kept where it arose, so that the one reported does not depend on the threads:
  // ReadManifest's (not JSON, no id) before LabelSampleFromJson's, the first line of each.
  std::vector<LabelSample> out(n);
  std::vector<std::string> not_a_sample(n), bad_sample(n);
  constexpr size_t kChunk = 256;
  ParallelFor((n + kChunk - 1) / kChunk, threads, [&](size_t c) {
    for (size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      nlohmann::json j;
      not_a_sample[i] = ParseSampleLine(lines.text[i], lines.number[i], &j);
      if (!not_a_sample[i].empty()) continue;
      try {
        out[i] = LabelSampleFromJson(j, file.parent_path());
      } catch (const ValueError& e) {
        bad_sample[i] = "sample " + std::to_string(i + 1) + " (" + j.at("id").dump() + "): " + e.what();
      }
    }
  });
  for (const auto* errors : {&not_a_sample, &bad_sample})
    for (const std::string& why : *errors)
      if (!why.empty()) throw InputError(file, why);
  if (out.empty()) throw InputError(file, "no samples");
  return out;
}

void WriteManifest(const std::filesystem::path& file, const std::vector<LabelSample>& samples, int threads) {
  // Chunks of lines on the threads, joined in order: a merged dataset's manifest is 108,000 lines,
  // and on one thread their JSON was a fifth of a merge.
  constexpr size_t kChunk = 256;
  std::vector<std::string> chunks((samples.size() + kChunk - 1) / kChunk);
  ParallelFor(chunks.size(), threads, [&](size_t c) {
    for (size_t i = c * kChunk; i < std::min(samples.size(), (c + 1) * kChunk); ++i)
      chunks[c] += LabelSampleToJson(samples[i]).dump() + "\n";
  });
  size_t bytes = 0;
  for (const auto& chunk : chunks) bytes += chunk.size();
  std::string text;
  text.reserve(bytes);
  for (const auto& chunk : chunks) text += chunk;
  WriteFileAtomic(file, text);
}

void RequireImages(const LabelSample& s) {
  for (const auto& [key, missing] : {std::pair<const char*, bool>{"gray", s.gray.empty()},
                                     {"depth", s.depth.empty()},
                                     {"mask", s.mask.empty()},
                                     {"depth_scale", !s.depth_scale},
                                     {"intrinsics", !s.intrinsics}})
    if (missing) throw ValueError("sample " + s.id + " has no " + key);
}

}  // namespace gf
