// Pieces of lib/labels shared by its .cc files and tests; not part of the stage's interface.
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "core/random.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"
#include "labels/labels.h"

namespace gf::internal {

/// What was drawn for one sample.
struct SampleDraw {
  bool augmented = false;
  double pan_deg = 0, tilt_deg = 0, roll_deg = 0;
  double scale = 1;
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  double gain = 1, bias = 0, gray_noise = 0, depth_noise_m = 0;
  uint64_t noise_seed = 0;
  SampleView view;
};

/// Draws a sample view (the unaugmented crop when !augmented) for an object whose mask has the convex
/// hull `hull_source` (source pixels). False when the object would leave the image or pass behind
/// the camera.
bool DrawSampleView(const std::vector<cv::Point>& hull_source, const PinholeCamera& source,
                    const LabelsOptions& options, bool augmented, Rng* rng, SampleDraw* out);
nlohmann::json DrawToJson(const SampleDraw& d, const PinholeCamera& source, int redraws);
/// Gain, bias and noise on masked gray pixels, noise on valid depth pixels (augmented samples only).
void ApplyPhotometric(const SampleDraw& d, double depth_scale_out, cv::Mat* gray, cv::Mat* depth,
                      const cv::Mat& mask);

/// `n` points uniformly distributed (by area) on the mesh surface.
std::vector<Eigen::Vector3f> SampleSurface(const TriMesh& mesh, int n, Rng* rng);

/// Exact point-to-mesh distances (a CGAL AABB tree).
class MeshDistance {
 public:
  explicit MeshDistance(const TriMesh& mesh);
  ~MeshDistance();
  double operator()(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// @throws InputError(exemplar_file) when the exemplar's grasp cannot be on this mesh: no surface
/// between its pads, or (with a known width) the surface under the pads more than `tolerance_m` from
/// the pads' faces at ±width/2 along +y.
void CheckExemplarFitsMesh(const ExemplarFile& exemplar, const std::filesystem::path& exemplar_file,
                           const TriMesh& mesh, const GripperModel& gripper, double tolerance_m);

}  // namespace gf::internal
