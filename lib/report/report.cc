#include "report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/parallel.h"
#include "gripper/gripper.h"
#include "gripper/gripper_drawing.h"
#include "io/capture.h"
#include "io/grasp_file.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "io/sim_file.h"
#include "render/render.h"

namespace fs = std::filesystem;

namespace gf {

void ReportOptions::Serialize(OptionsVisitor* v) {
  v->Visit("thumbnails", &thumbnails, "capture frames shown per object, evenly spaced", AtLeast(0));
  v->Visit("thumbnail_px", &thumbnail_px, "width of a capture thumbnail (px)", InRange(16, 2000));
  v->Visit("view_px", &view_px, "width of the mesh-and-grasps view (px, 4:3)", InRange(64, 4000));
  v->Visit("view_elevation_deg", &view_elevation_deg, "that view's camera above the table (deg)", InRange(5, 85));
  v->Visit("max_grasps_drawn", &max_grasps_drawn, "planned grasps drawn on the view (the first of grasps.json)",
           AtLeast(0));
  v->Visit("evaluate", &evaluate, "evaluate's output folder; empty: <dataset>/evaluate when it has a report.json");
}

std::string ReportOptions::Check() const { return CheckOptionRanges(*this); }

namespace {

std::string Esc(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Num(double x, const char* format = "%.4g") {
  char b[64];
  std::snprintf(b, sizeof b, format, x);
  return b;
}

// A JSON value as table text: numbers to 4 digits, strings escaped, the rest compact.
std::string Cell(const nlohmann::json& v) {
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return Num(v.get<double>());
  if (v.is_string()) return Esc(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return Esc(v.dump());
}

std::string RatePercent(const nlohmann::json& rate) {
  if (!rate.is_object() || JsonIntOr(rate, "trials", 0) == 0) return "-";
  const auto ci = rate.value("ci95", std::vector<double>{0, 0});
  return Num(100 * rate.value("rate", 0.0), "%.1f") + " <small>[" + Num(100 * ci.at(0), "%.0f") + ", " +
         Num(100 * ci.at(1), "%.0f") + "]</small>";
}

// What the page is made from, found before anything is written.
struct DatasetFiles {
  fs::path root;
  std::vector<std::string> objects;   // in dataset.json's order when present, else by name
  std::optional<fs::path> dataset;    // <root>/dataset (merged labels and validate-labels)
  std::optional<fs::path> evaluation; // evaluate's folder holding report.json
};

bool IsObjectFolder(const fs::path& d) {
  std::error_code ec;
  return fs::is_regular_file(d / "capture/capture.json", ec) || fs::is_regular_file(d / "mesh.ply", ec);
}

DatasetFiles FindDatasetFiles(const fs::path& root, const ReportOptions& o) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(root, "no such folder");
  DatasetFiles f;
  f.root = root;
  if (fs::is_regular_file(root / "dataset/dataset.json", ec)) {
    f.dataset = root / "dataset";
    const nlohmann::json j = ReadJsonFile(root / "dataset/dataset.json");
    WithJsonErrors(root / "dataset/dataset.json", [&] {
      for (const auto& ob : j.at("objects")) f.objects.push_back(ob.at("name").get<std::string>());
    });
  }
  std::set<std::string> listed(f.objects.begin(), f.objects.end());
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(root, ec))
    if (e.is_directory() && IsObjectFolder(e.path()) && !listed.count(e.path().filename().string()))
      found.push_back(e.path().filename().string());
  std::sort(found.begin(), found.end());
  f.objects.insert(f.objects.end(), found.begin(), found.end());
  if (f.objects.empty())
    throw InputError(root, "no objects: no dataset/dataset.json and no <name>/capture/capture.json or <name>/mesh.ply");
  const fs::path eval = o.evaluate.empty() ? root / "evaluate" : fs::path(o.evaluate);
  if (fs::is_regular_file(eval / "report.json", ec)) f.evaluation = eval;
  else if (!o.evaluate.empty()) throw InputError(eval / "report.json", "no such file");
  return f;
}

// Writes `image` as <out>/images/<name> and returns its path relative to the page.
std::string WriteImage(const fs::path& out, const std::string& name, const cv::Mat& image, size_t* count) {
  const fs::path file = out / "images" / name;
  fs::create_directories(file.parent_path());
  WritePng(file, image);
  ++*count;
  return "images/" + name;
}

std::string CopyImage(const fs::path& out, const std::string& name, const fs::path& from, size_t* count) {
  // Decoded and written again, not copied: a file that is not an image stops the report here rather
  // than leaving a broken picture on the page.
  return WriteImage(out, name, ReadImageFile(from, cv::IMREAD_COLOR, "image"), count);
}

std::string KeyValueTable(const nlohmann::json& j) {
  std::string h = "<table class=kv>";
  for (const auto& [k, v] : j.items())
    if (!v.is_object() && !v.is_array()) h += "<tr><th>" + Esc(k) + "</th><td>" + Cell(v) + "</td></tr>";
  return h + "</table>";
}

// Up to `n` capture frames, evenly spaced.
std::string CaptureThumbnails(const std::optional<Capture>& capture, const std::string& name, const fs::path& out,
                              const ReportOptions& o, size_t* count) {
  if (!capture) return "<p class=missing>capture: not run</p>";
  const Capture& c = *capture;
  std::string h = "<h3>Capture</h3><p>" + std::to_string(c.frames.size()) + " frames, " +
                  std::to_string(c.cameras.size()) + " cameras</p><div class=row>";
  const size_t n = std::min<size_t>(o.thumbnails, c.frames.size());
  for (size_t k = 0; k < n; ++k) {
    const CaptureFrame& f = c.frames[k * c.frames.size() / n];
    if (f.rgb.empty()) continue;
    cv::Mat rgb = ReadImageFile(c.path_of(f.rgb), cv::IMREAD_COLOR, "rgb"), small;
    cv::resize(rgb, small, cv::Size(o.thumbnail_px, std::max(1, o.thumbnail_px * rgb.rows / rgb.cols)), 0, 0,
               cv::INTER_AREA);
    const std::string src = WriteImage(out, name + "/capture_" + std::to_string(k) + ".png", small, count);
    h += "<figure><img src=\"" + src + "\" alt=\"" + Esc(f.rgb) + "\"><figcaption>" + Esc(f.camera) + " " +
         Num(f.turntable_deg, "%.0f") + "&deg;</figcaption></figure>";
  }
  return h + "</div>";
}

// A camera that sees the whole mesh, resting as the capture placed it, from `elevation_deg`.
Rig ViewRig(const TriMesh& mesh_table, const ReportOptions& o) {
  const Eigen::AlignedBox3d b = mesh_table.Bounds();
  const double r = std::max(0.01, 0.5 * b.diagonal().norm());
  Rig rig;
  rig.name = "report_view";
  rig.width = o.view_px;
  rig.height = o.view_px * 3 / 4;
  rig.fx = rig.fy = 0.9 * o.view_px;
  rig.cx = 0.5 * (rig.width - 1);
  rig.cy = 0.5 * (rig.height - 1);
  rig.distance_m = 4.0 * r;  // the bounding sphere and the exemplar's gripper inside the vertical field of view
  rig.target_z_m = b.center().z();
  rig.elevations_deg = {o.view_elevation_deg};
  rig.azimuths_deg = {0.0};
  rig.steps = 1;
  rig.min_range_m = 0.001;
  rig.max_range_m = std::max(3.0, 4 * rig.distance_m);
  rig.depth_unit_m = rig.max_range_m / 60000;
  rig.turntable_radius_m = std::max(0.2, 1.2 * r);
  return rig;
}

// The mesh with its planned grasps marked (closing segment and approach stem), green where physics
// lifted, red where not, grey where untried, and the exemplar as the gripper in its part colours.
std::string MeshView(const fs::path& dir, const std::optional<Capture>& capture, const std::string& name,
                     const fs::path& out, const ReportOptions& o, size_t* count) {
  if (!fs::exists(dir / "mesh.ply")) return "<p class=missing>mesh: not run</p>";
  const TriMesh mesh_obj = LoadMesh(dir / "mesh.ply");
  const Eigen::Isometry3d T_table_obj =
      capture ? capture->T_table_obj : PlaceOnTable(mesh_obj, MeshPlacement::kAuto);
  TriMesh mesh_table = mesh_obj;
  for (Eigen::Index i = 0; i < mesh_table.V.rows(); ++i)
    mesh_table.V.row(i) = (T_table_obj * mesh_obj.vertex(i)).transpose();
  RenderOptions ro;
  ro.noise = false;
  ro.shadows = false;
  const Rig rig = ViewRig(mesh_table, o);
  const Renderer renderer(mesh_obj, rig, ro, T_table_obj);
  const double turntable_deg = 30;  // a corner towards the camera: two faces of a box
  cv::Mat view = renderer.RenderFrame(0, turntable_deg, 0, 0).rgb;
  const PinholeCamera& K = renderer.cameras()[0].intrinsics;
  const Eigen::Isometry3d T_cam_obj = renderer.T_cam_obj(0, turntable_deg);

  std::string h = "<h3>Mesh and planned grasps</h3>";
  if (fs::exists(dir / "mesh.json"))
    h += "<details><summary>mesh.json</summary>" + KeyValueTable(ReadJsonFile(dir / "mesh.json")) + "</details>";
  size_t lifted = 0, failed = 0, untried = 0;
  if (fs::exists(dir / "grasps.json")) {
    const GraspFile grasps = ReadGraspFile(dir / "grasps.json");
    const GripperModel gripper = LoadGripper(FindGripperFile(grasps.gripper));
    std::map<size_t, bool> success;
    if (fs::exists(dir / "sim.json")) {
      const SimFile sim = ReadSimFile(dir / "sim.json", grasps.grasps.size());
      for (size_t i = 0; i < sim.results.size(); ++i) success[i] = sim.results[i].success;
    }
    const size_t n = std::min<size_t>(o.max_grasps_drawn, grasps.grasps.size());
    for (size_t i = 0; i < n; ++i) {
      const auto it = success.find(i);
      const cv::Scalar colour = it == success.end() ? cv::Scalar(150, 150, 150)
                                : it->second        ? cv::Scalar(0, 190, 0)
                                                    : cv::Scalar(0, 0, 230);
      (it == success.end() ? untried : it->second ? lifted : failed)++;
      DrawGraspMark(&view, K, T_cam_obj * grasps.grasps[i].T_obj_grasp, grasps.grasps[i].width_m, 0.03, colour, 2);
    }
    if (fs::exists(dir / "exemplar.json")) {
      const ExemplarFile ex = ReadExemplarFile(dir / "exemplar.json");
      DrawGripper(&view, K, T_cam_obj * ex.grasp.T_obj_grasp, gripper, ex.grasp.width_m, 1.0, std::nullopt, 2);
    }
    h += "<p>" + std::to_string(grasps.grasps.size()) + " planned grasps; the first " + std::to_string(n) +
         " drawn: <span class=ok>" + std::to_string(lifted) + " lifted</span>, <span class=bad>" +
         std::to_string(failed) + " failed</span>, " + std::to_string(untried) +
         " not simulated (closing segment and approach stem); the exemplar as the gripper.</p>";
  } else {
    h += "<p class=missing>grasps: not run</p>";
  }
  return h + "<img src=\"" + WriteImage(out, name + "/mesh_grasps.png", view, count) + "\" alt=\"mesh of " +
         Esc(name) + "\">";
}

std::string PhysicsSummary(const fs::path& dir) {
  if (!fs::exists(dir / "sim.json")) return "<p class=missing>sim: not run</p>";
  const nlohmann::json sim = ReadJsonFile(dir / "sim.json");
  return WithJsonErrors(dir / "sim.json", [&] {
    const nlohmann::json& s = sim.at("summary");
    std::string h = "<h3>Physics</h3><p>" + std::to_string(s.at("successes").get<long>()) + " of " +
                    std::to_string(s.at("trials").get<long>()) + " planned grasps lift (" +
                    Num(100 * s.at("success_rate").get<double>(), "%.1f") + "%)";
    if (s.contains("reasons") && !s.at("reasons").empty()) {
      h += "; failures:";
      for (const auto& [why, n] : s.at("reasons").items()) h += " " + Esc(why) + " " + Cell(n);
    }
    return h + "</p>";
  });
}

std::string ExemplarSummary(const fs::path& dir) {
  if (!fs::exists(dir / "exemplar.json")) return "<p class=missing>exemplar: not run</p>";
  const ExemplarFile ex = ReadExemplarFile(dir / "exemplar.json");
  std::string h = "<h3>Exemplar</h3><p>rule <b>" + Esc(ex.rule) + "</b>";
  if (ex.extra.contains("figures") && ex.extra.at("figures").is_object())
    return h + "</p>" + KeyValueTable(ex.extra.at("figures"));
  return h + "</p>";
}

std::string ObjectSection(const DatasetFiles& f, const std::string& name, const fs::path& out, const ReportOptions& o,
                          size_t* count) {
  const fs::path dir = f.root / name;
  std::string h = "<section id=\"obj-" + Esc(name) + "\"><h2>" + Esc(name) + "</h2>";
  // Read once: the thumbnails show its frames, the mesh view rests the mesh as it placed it.
  std::optional<Capture> capture;
  if (fs::exists(dir / "capture/capture.json")) capture = ReadCapture(dir / "capture");
  h += CaptureThumbnails(capture, name, out, o, count);
  h += MeshView(dir, capture, name, out, o, count);
  h += PhysicsSummary(dir);
  h += ExemplarSummary(dir);
  if (fs::exists(dir / "labels/contact_sheet.png"))
    h += "<h3>Labels</h3><img class=sheet src=\"" +
         CopyImage(out, name + "/contact_sheet.png", dir / "labels/contact_sheet.png", count) +
         "\" alt=\"contact sheet of " + Esc(name) + "\">";
  else
    h += "<p class=missing>labels: not run</p>";
  return h + "</section>";
}

std::string DatasetSection(const DatasetFiles& f) {
  if (!f.dataset) return "<p class=missing>dataset (labels merge, validate-labels): not run</p>";
  std::string h = "<section id=dataset><h2>Dataset</h2>";
  const fs::path manifest = *f.dataset / "manifest.jsonl";
  if (fs::exists(manifest)) {
    std::map<std::string, std::map<std::string, size_t>> counts;
    std::set<std::string> splits;
    for (const LabelSample& s : ReadLabelManifest(manifest)) {
      ++counts[s.object][s.split.empty() ? "-" : s.split];
      splits.insert(s.split.empty() ? "-" : s.split);
    }
    h += "<h3>Samples per split</h3><table><tr><th>object</th>";
    for (const auto& sp : splits) h += "<th>" + Esc(sp) + "</th>";
    h += "</tr>";
    for (const auto& [ob, by] : counts) {
      h += "<tr><td>" + Esc(ob) + "</td>";
      for (const auto& sp : splits) h += "<td>" + std::to_string(by.count(sp) ? by.at(sp) : 0) + "</td>";
      h += "</tr>";
    }
    h += "</table>";
  }
  const fs::path validate = *f.dataset / "validate_labels.json";
  if (fs::exists(validate)) {
    const nlohmann::json v = ReadJsonFile(validate);
    h += WithJsonErrors(validate, [&] {
      std::string t = "<h3>validate-labels</h3><table><tr><th>object</th><th>samples</th><th>lift</th><th>%</th>"
                      "<th>consistent</th><th>pose outliers</th><th>distinct grasps</th></tr>";
      for (const auto& ob : v.at("objects")) {
        const bool good = ob.at("consistent").get<bool>() && ob.at("success_rate").get<double>() >= 0.98;
        t += std::string("<tr class=") + (good ? "ok" : "bad") + "><td>" + Cell(ob.at("object")) + "</td><td>" +
             Cell(ob.at("samples")) + "</td><td>" + Cell(ob.at("successes")) + "</td><td>" +
             Num(100 * ob.at("success_rate").get<double>(), "%.1f") + "</td><td>" + Cell(ob.at("consistent")) +
             "</td><td>" + Cell(ob.at("pose_outliers")) + "</td><td>" + Cell(ob.at("distinct_grasps")) + "</td></tr>";
      }
      return t + "</table>";
    });
  } else {
    h += "<p class=missing>validate-labels: not run</p>";
  }
  return h + "</section>";
}

std::string EvaluationSection(const DatasetFiles& f, const fs::path& out, size_t* count) {
  if (!f.evaluation) return "";
  const fs::path file = *f.evaluation / "report.json";
  const nlohmann::json r = ReadJsonFile(file);
  std::string h = "<section id=evaluation><h2>Evaluation: Table III</h2>";
  h += WithJsonErrors(file, [&] {
    const nlohmann::json& t = r.at("table3");
    std::string s = "<p>Grasp success in physics (%, [95% Wilson interval]).</p><table><tr><th>system</th>";
    for (const auto& ob : t.at("objects")) s += "<th>" + Cell(ob) + "</th>";
    s += "<th>total</th></tr>";
    for (const auto& row : t.at("rows")) {
      s += "<tr><td>" + Cell(row.at("system")) + "</td>";
      for (const auto& ob : t.at("objects"))
        s += "<td>" + RatePercent(row.at("per_object").value(ob.get<std::string>(), nlohmann::json())) + "</td>";
      s += "<td>" + RatePercent(row.at("total")) + "</td></tr>";
    }
    return s + "</table>";
  });
  if (fs::exists(*f.evaluation / "table3.png"))
    h += "<img src=\"" + CopyImage(out, "table3.png", *f.evaluation / "table3.png", count) + "\" alt=\"Table III chart\">";
  return h + "</section>";
}

const char* const kStyle =
    "body{font-family:sans-serif;margin:1.5em;color:#222;max-width:1400px}"
    "h2{border-bottom:2px solid #ccc;margin-top:1.5em}table{border-collapse:collapse;margin:.5em 0}"
    "td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}table.kv th{font-weight:normal;color:#555}"
    ".row{display:flex;flex-wrap:wrap;gap:6px}figure{margin:0}figcaption{font-size:80%;color:#555}"
    ".missing{color:#a60}.ok{color:#070}.bad{color:#b00}tr.bad td{background:#fee}img.sheet{max-width:100%}"
    "#image-check{font-size:80%;color:#555}";

// Run by a browser when the page has loaded: says whether every image resolved (the report's test
// reads it from headless Chromium's DOM).
const char* const kImageCheck =
    "<script>window.addEventListener('load',function(){var im=Array.prototype.slice.call(document.images);"
    "var bad=im.filter(function(i){return !i.complete||i.naturalWidth===0;}).map(function(i){return "
    "i.getAttribute('src');});var e=document.getElementById('image-check');e.textContent=bad.length?"
    "'images broken: '+bad.join(' '):'images ok: '+im.length;});</script>";

}  // namespace

ReportResult WriteDatasetReport(const fs::path& dataset, const fs::path& out_dir, const ReportOptions& o, int threads,
                                const ProgressFn& progress) {
  const DatasetFiles files = FindDatasetFiles(dataset, o);
  StagingDir staging(out_dir);
  std::vector<std::string> sections(files.objects.size());
  std::vector<size_t> counts(files.objects.size(), 0);
  size_t done = 0;
  std::mutex mu;
  ParallelFor(files.objects.size(), threads, [&](size_t i) {
    sections[i] = ObjectSection(files, files.objects[i], staging.path(), o, &counts[i]);
    std::lock_guard<std::mutex> lock(mu);
    Report(progress, ++done, files.objects.size(), files.objects[i]);
  });
  ReportResult result;
  result.objects = files.objects.size();
  for (size_t c : counts) result.images += c;
  // Nothing on the page depends on where the dataset lies, so a moved dataset gives the same bytes.
  std::string page = "<!DOCTYPE html>\n<html><head><meta charset=utf-8><title>graspforge dataset report</title><style>" +
                     std::string(kStyle) + "</style></head><body><h1>graspforge dataset report</h1><p>" +
                     std::to_string(files.objects.size()) + " objects:";
  for (const auto& name : files.objects) page += " <a href=\"#obj-" + Esc(name) + "\">" + Esc(name) + "</a>";
  page += "</p><p id=image-check>images not checked (scripts off)</p>";
  page += DatasetSection(files);
  page += EvaluationSection(files, staging.path(), &result.images);
  for (const auto& s : sections) page += s;
  page += kImageCheck;
  page += "</body></html>\n";
  WriteFileAtomic(staging.path() / "index.html", page);
  staging.Commit();
  result.index = out_dir / "index.html";
  result.has_dataset = files.dataset.has_value();
  result.has_evaluation = files.evaluation.has_value();
  return result;
}

}  // namespace gf
