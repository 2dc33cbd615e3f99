// graspforge report: one static HTML page per dataset (a recipe's OUT folder) with its images, for a
// person to check a dataset at a glance before training on it: per object the capture, the mesh with
// its planned grasps coloured by their physics outcome, the exemplar, the labels' contact sheet; per
// dataset the split counts, validate-labels' table and evaluate's Table III with its chart.
#pragma once

#include <filesystem>
#include <string>

#include "core/options.h"
#include "core/progress.h"

namespace gf {

struct ReportOptions {
  int thumbnails = 6;          ///< capture frames shown per object, evenly spaced over the capture
  int thumbnail_px = 200;      ///< their width (px)
  int view_px = 480;           ///< width of the mesh-and-grasps view (px; 4:3)
  double view_elevation_deg = 35;  ///< that view's camera above the table
  int max_grasps_drawn = 30;   ///< planned grasps drawn on it (the first ones of grasps.json)
  /// evaluate's output folder (report.json, table3.png); empty: `<dataset>/evaluate` when it has one.
  std::string evaluate;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct ReportResult {
  std::filesystem::path index;  ///< the page, `<out>/index.html`
  size_t objects = 0;
  size_t images = 0;            ///< image files written beside it
  bool has_dataset = false;     ///< `<dataset>/dataset/` (merged labels, validate-labels) was found
  bool has_evaluation = false;
};

/// Writes `out_dir` (index.html and images/), built in a staging folder and moved into place only when
/// complete. Objects are `<dataset>/<name>/` folders holding capture/capture.json or mesh.ply, in
/// dataset/dataset.json's order when present; a stage an object has not reached yet is shown as not
/// run. @throws InputError naming the file for a missing dataset folder, one without objects, or a
/// malformed file of a stage.
ReportResult WriteDatasetReport(const std::filesystem::path& dataset, const std::filesystem::path& out_dir,
                                const ReportOptions& options, int threads, const ProgressFn& progress = {});

}  // namespace gf
