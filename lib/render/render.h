// Synthetic turntable captures with known truth: a rig of depth cameras (Intel RealSense D435-like)
// around a turntable, Embree ray casting, the D435 depth noise and dropout model, shaded RGB, and the
// DESIGN.md capture layout plus truth/ (true masks and the true mesh).
//
// Depth model (per camera): axial noise applied in disparity, so that RMS(z) ~= z^2 * s / (f * B)
// (subpixel s, focal length f in pixels, baseline B); no reading (0) at grazing incidence, where the
// right imager cannot see the point (stereo shadow), beyond max_range_m or nearer than min_range_m;
// then quantised to depth_unit_m in a 16-bit PNG.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/camera.h"
#include "core/mesh.h"
#include "core/options.h"
#include "core/progress.h"
#include "io/capture.h"
#include "io/mesh_io.h"
#include "io/rig.h"

namespace gf {

/// Whether render rests the mesh on the turntable, centred (RenderOptions::place).
enum class MeshPlacement { kAuto, kAlways, kNever };
inline constexpr EnumNames<MeshPlacement, 3> kMeshPlacementNames{
    {{MeshPlacement::kAuto, "auto"}, {MeshPlacement::kAlways, "always"}, {MeshPlacement::kNever, "never"}}};

struct RenderOptions {
  std::string rig = "turntable_3x_d435";  ///< rig name (configs/rigs/) or path
  int steps = 0;                ///< turntable steps to render (0 = the rig's); fewer for quick tests
  double turntable_step_deg = 0;  ///< step (0 = the rig's)
  bool noise = true;            ///< D435 noise (false: exact depth, still quantised and dropped out)
  bool shadows = true;          ///< no reading where the right imager's view is blocked
  /// Placement of the mesh on the turntable: "auto" moves it to rest on z = 0 centred on the axis
  /// only when it does not already (lowest point off z = 0 by > 1 mm, or bounding-box centre > 5 cm
  /// off the axis); "always"; "never". The move is recorded as T_table_obj, so the object frame stays
  /// the mesh file's.
  MeshPlacement place = MeshPlacement::kAuto;
  bool write_rgb = true;
  /// Object name written to capture.json ("object"); the command defaults it to the mesh file's stem.
  std::string object;
  MeshLoadOptions mesh;  ///< how `--mesh` files are read (scale, up)

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// Images of one frame.
struct FrameImages {
  cv::Mat depth;       ///< CV_16U, depth_unit_m per unit, 0 = no reading
  cv::Mat depth_true;  ///< CV_32F, exact depth (m) of the first hit, 0 where nothing is hit
  cv::Mat rgb;         ///< CV_8UC3 (BGR)
  cv::Mat mask_true;   ///< CV_8U, 255 where the object is the first hit
};

/// Renders frames of a mesh on the turntable. Thread-safe: RenderFrame may be called concurrently.
class Renderer {
 public:
  /// `mesh_obj` in the object frame; T_table_obj places it on the turntable (at angle 0).
  Renderer(const TriMesh& mesh_obj, const Rig& rig, const RenderOptions& options,
           const Eigen::Isometry3d& T_table_obj = Eigen::Isometry3d::Identity());
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const std::vector<CaptureCamera>& cameras() const;
  /// T_cam_obj at turntable angle `turntable_deg` (DESIGN.md).
  Eigen::Isometry3d T_cam_obj(int camera, double turntable_deg) const;
  /// Noise is drawn from Rng(seed, {camera, step index, tile}), so a frame is the same whichever
  /// thread renders it.
  FrameImages RenderFrame(int camera, double turntable_deg, uint64_t seed, uint64_t step_index) const;
  /// Same, into `out`, reusing its buffers when they have the right size.
  void RenderFrame(int camera, double turntable_deg, uint64_t seed, uint64_t step_index, FrameImages* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct RenderResult {
  std::filesystem::path capture_dir;
  size_t frames = 0;
  size_t triangles = 0;
  double seconds = 0;
  double valid_depth_fraction = 0;   ///< pixels with a reading, over all frames
  double object_pixel_fraction = 0;  ///< pixels where the object is the first hit
  Eigen::Isometry3d T_table_obj = Eigen::Isometry3d::Identity();
};

/// Where `options.place` puts the mesh (identity when it stays).
Eigen::Isometry3d PlaceOnTable(const TriMesh& mesh_obj, MeshPlacement place);

/// Renders every frame of the rig and writes the capture folder `out_dir` (capture.json, rgb/,
/// depth/, truth/mask/, truth/mesh.ply), built in a staging folder and moved into place only when
/// complete. capture.json's frames carry no mask (segmentation writes them); truth masks are listed
/// under "truth". @throws WorkError / Error on failure; the previous `out_dir` survives.
RenderResult RenderCapture(const TriMesh& mesh_obj, const Rig& rig, const RenderOptions& options,
                           const std::filesystem::path& out_dir, uint64_t seed, int threads,
                           const ProgressFn& progress = {}, const StagedFilesFn& add_files = {});

}  // namespace gf
