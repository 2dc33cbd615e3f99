// GPD's geometric candidate stage (ten Pas, Gualtieri, Saenko, Platt 2017, "Grasp Pose Detection in
// Point Clouds", section IV), ranked geometrically: GPD's learned classifier is not run here (its weights
// are not obtainable), so candidates are ranked by an antipodal measure instead. Name it so in reports:
// "GPD candidates, geometric ranking".
//
// On the segmented visible cloud of one object (camera frame, metres):
//  1. sample points uniformly, without replacement (the candidate centres);
//  2. at each, a local frame from the normals within `neighbour_radius_m`: M = sum n n^T, the
//     eigenvector of the largest eigenvalue is the surface normal (signed like the normals, toward the
//     camera), of the smallest the curvature axis, and binormal = curvature axis x normal;
//  3. `hand_orientations` hands rotated about the curvature axis by angles in [-90, 90) deg, approaching
//     against the normal: tool z = R(-normal), tool y (closing) = R(binormal), tool x = curvature axis;
//     hands approaching from below the table are dropped;
//  4. each hand, jaws fully open (the stroke's maximum), is pushed forward along its approach from
//     outside the cloud in `push_step_m` steps until a finger, pad or palm would hit a cloud point, the
//     occluded space behind the cloud (a "shadow": points along the camera rays behind the visible
//     points) or the table when known, and keeps the last collision-free step; the fingertips must
//     reach at least `min_depth_m` past the sample;
//  5. the closing region (between the fingers: the pads' width in x, from the fingertips to the palm in
//     z) must hold the object's extent in the closing direction within the stroke; the hand moves
//     along the closing axis to centre between the outermost points there, and is pushed again;
//  6. it is kept when at least `min_points_between` points lie between the pads (the pads' extent in
//     x and z) and neither side's outermost points face the other jaw (that jaw would be inside the
//     object), and scored by the antipodal measure of the contacts between the pads (AntipodalScore
//     below); candidates are sorted best first.
//
// Departures from GPD, all because a single view must stand in for its classifier: GPD computes the
// shadow only for the classifier's images, here it is an obstacle (without it, hands put a jaw inside
// the hidden part of the object); the inward-contact test of step 6 is this project's. In a view that
// shows no face whose normal is a feasible closing axis (a box seen face-on), the best score is near
// 0: the geometric ranking has no antipodal evidence there, where GPD's classifier would judge.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/options.h"
#include "gripper/gripper.h"

namespace gf {

struct GpdOptions {
  /// Cloud points sampled (without replacement; all when the cloud has fewer) as candidate centres,
  /// >= 1. GPD samples 100-500.
  int samples = 100;
  /// Radius of the neighbourhood whose normals define the local frame (m), > 0. GPD: 0.01.
  double neighbour_radius_m = 0.01;
  /// Neighbours used by the per-point normal estimation (PCL, k nearest), >= 3.
  int normal_neighbours = 12;
  /// Hands per sample, rotated about the curvature axis by -90 + 180 k / n deg (k = 0..n-1), >= 1.
  int hand_orientations = 8;
  /// Step by which a hand is pushed forward along its approach (m), > 0. GPD: 0.005.
  double push_step_m = 0.005;
  /// Depth the fingertips must reach past the sample along the approach (m), >= 0. GPD's initial bite.
  double min_depth_m = 0.01;
  /// Cloud points needed between the pads (within the pads' extent in x and z), >= 1.
  int min_points_between = 10;
  /// Half-angle of the friction cone about the closing axis for the antipodal test (deg), in (0, 90).
  double friction_cone_deg = 20.0;
  /// Points within this of the outermost point on each side count as that side's contacts (m), > 0.
  double contact_band_m = 0.003;
  /// A hand is rejected when, on a side, the outermost points between the fingers (within
  /// `contact_band_m`) have an alignment (ContactSides) below this, in [-1, 1]: their surface faces the
  /// other jaw, so this jaw would be behind it, inside the object (a visible face seen between the
  /// jaws with its far side hidden). -1 disables.
  double min_contact_alignment = -0.5;
  /// The gripper boxes are grown by this when tested against cloud points and the table (m), >= 0.
  double collision_margin_m = 0.002;
  /// Free space left on each side of the object's extent within the stroke (m), >= 0.
  double width_clearance_m = 0.005;
  /// Length of the occluded space behind each visible point, along its camera ray, that hands must
  /// not enter (m), >= 0; 0 treats occluded space as free. GPD's "shadow" of a single view.
  double shadow_length_m = 0.08;
  /// Voxel edge of the cloud from which the shadow is cast, and spacing of the shadow's points (m), > 0.
  double shadow_voxel_m = 0.004;
  /// With `up_cam`: hands whose approach points upward by more than this from the table plane are
  /// rejected (deg), in [-90, 90]; 0 allows horizontal and downward approaches only.
  double max_upward_approach_deg = 5.0;
  /// With `up_cam`: the table plane is taken through the lowest cloud point along `up_cam`, and no
  /// gripper box may come closer to it than this (m); the push stops there. >= 0.
  double table_clearance_m = 0.005;

  void Serialize(OptionsVisitor* v);
  /// Empty when valid, else the reason.
  std::string Check() const;
};

struct GpdCandidate {
  Eigen::Isometry3d T_cam_grasp = Eigen::Isometry3d::Identity();  ///< tool pose, jaws open at the stroke's maximum
  double score = 0;        ///< antipodal score in [0, 2] (AntipodalScore)
  int points_between = 0;  ///< cloud points between the pads
  double width_m = 0;      ///< extent of the cloud between the fingers along the closing axis (m)
};

struct GpdResult {
  std::vector<GpdCandidate> candidates;  ///< best first (highest score; ties in generation order)
  int sampled = 0;         ///< candidate centres sampled
  int hands = 0;           ///< hands evaluated (sampled x hand_orientations)
  int collision_free = 0;  ///< hands that reached `min_depth_m` without collision
};

/// GPD's geometric candidate stage on `visible_cam` (n x 3, camera frame, metres; the segmented object's
/// visible cloud, camera at the origin), ranked by antipodal score. `up_cam` (optional): the table
/// normal in the camera frame (unit), to reject hands approaching from below the table and hands that
/// would hit it. Deterministic for a seed (the samples are drawn from Rng(seed, {HashString("gpd")})).
/// @throws UsageError for invalid options; WorkError when the cloud has fewer than
/// max(10, min_points_between) points or no candidate survives.
GpdResult GpdCandidates(const Eigen::MatrixX3d& visible_cam, const GripperModel& gripper, const GpdOptions& options,
                        uint64_t seed, const std::optional<Eigen::Vector3d>& up_cam = std::nullopt);

/// The contacts of a hand on each side (tool frame: +y closing): the given cloud points (those between
/// the pads for the score, between the fingers for the inward-contact test) within a band of the
/// outermost points between the fingers on that side.
struct ContactSides {
  int count[2] = {0, 0};  ///< contacts touched by the pad at -y (side 0) and at +y (side 1)
  /// Per side, the unit mean of the contacts' normals dotted with d, the direction from the jaws'
  /// middle toward that side's pad (d = -y for side 0, +y for side 1): 1 when the surface faces its
  /// pad squarely, < 0 when it faces the other pad (the pad is then behind it, inside the object).
  double alignment[2] = {0, 0};
};

/// The contacts of `points_tool` (n x 3, cloud points between the jaws, tool frame) with unit
/// `normals_tool` (n x 3, pointing out of the object): points within `band_m` of `y_min` (side 0) or
/// of `y_max` (side 1), the outermost points between the fingers along y.
ContactSides FindContactSides(const Eigen::MatrixX3d& points_tool, const Eigen::MatrixX3d& normals_tool, double y_min,
                              double y_max, double band_m);

/// The antipodal score: the sum over both sides of max(0, (alignment - cos c) / (1 - cos c)), c the
/// friction cone's half-angle; a side scores 1 when its contacts' mean normal lies along the closing
/// axis, 0 when it lies outside the friction cone or the side has no contact. In [0, 2]: a single view
/// of a convex object shows at most one face of an antipodal pair, so there the score is at most 1.
double AntipodalScore(const ContactSides& sides, double friction_cone_deg);

}  // namespace gf
