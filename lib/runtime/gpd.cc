#include "runtime/gpd.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_set>

#include "core/error.h"
#include "core/random.h"
#include "runtime/align.h"

namespace gf {

void GpdOptions::Serialize(OptionsVisitor* v) {
  v->Visit("samples", &samples, "cloud points sampled as candidate centres", AtLeast(1));
  v->Visit("neighbour_radius_m", &neighbour_radius_m, "radius of the normals defining the local frame (m)", Above(0));
  v->Visit("normal_neighbours", &normal_neighbours, "k nearest neighbours of the per-point normal estimation", AtLeast(3));
  v->Visit("hand_orientations", &hand_orientations, "hands per sample, rotated about the curvature axis in [-90, 90) deg", AtLeast(1));
  v->Visit("push_step_m", &push_step_m, "step of the hand pushed forward along its approach (m)", Above(0));
  v->Visit("min_depth_m", &min_depth_m, "depth the fingertips must reach past the sample (m)", AtLeast(0));
  v->Visit("min_points_between", &min_points_between, "cloud points needed between the pads", AtLeast(1));
  v->Visit("friction_cone_deg", &friction_cone_deg, "half-angle of the friction cone of the antipodal test (deg)", InRangeOpen(0, 90));
  v->Visit("contact_band_m", &contact_band_m, "points this close to the outermost on a side are its contacts (m)", Above(0));
  v->Visit("min_contact_alignment", &min_contact_alignment,
           "hands with a side whose contacts face the other pad below this alignment are rejected", InRange(-1, 1));
  v->Visit("collision_margin_m", &collision_margin_m, "growth of the gripper boxes tested against cloud points (m)", AtLeast(0));
  v->Visit("width_clearance_m", &width_clearance_m, "free space on each side of the object within the stroke (m)", AtLeast(0));
  v->Visit("shadow_length_m", &shadow_length_m, "occluded space behind each visible point that hands must not enter (m); 0 off", AtLeast(0));
  v->Visit("shadow_voxel_m", &shadow_voxel_m, "voxel edge of the cloud casting the shadow and spacing of its points (m)", Above(0));
  v->Visit("max_upward_approach_deg", &max_upward_approach_deg,
           "with the table normal: largest upward tilt of the approach from the table plane (deg)", InRange(-90, 90));
  v->Visit("table_clearance_m", &table_clearance_m,
           "with the table normal: gap kept between the gripper and the table through the lowest point (m)", AtLeast(0));
}

std::string GpdOptions::Check() const { return CheckOptionRanges(*this); }

ContactSides FindContactSides(const Eigen::MatrixX3d& points_tool, const Eigen::MatrixX3d& normals_tool, double y_min,
                              double y_max, double band_m) {
  Eigen::Vector3d mean[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  ContactSides sides;
  for (Eigen::Index i = 0; i < points_tool.rows(); ++i) {
    const double y = points_tool(i, 1);
    for (int side : {0, 1}) {
      if (side == 0 ? y > y_min + band_m : y < y_max - band_m) continue;
      mean[side] += normals_tool.row(i).transpose();
      ++sides.count[side];
    }
  }
  for (int side : {0, 1})
    if (mean[side].norm() > 1e-12) sides.alignment[side] = (side == 0 ? -1 : 1) * mean[side].normalized().y();
  return sides;
}

double AntipodalScore(const ContactSides& sides, double friction_cone_deg) {
  const double cos_cone = std::cos(friction_cone_deg * M_PI / 180);
  double score = 0;
  for (int side : {0, 1})
    if (sides.count[side] > 0) score += std::max(0.0, (sides.alignment[side] - cos_cone) / (1 - cos_cone));
  return score;
}

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// GPD's local reference frame at a sample (camera frame).
struct LocalFrame {
  Eigen::Vector3d sample, normal, binormal, curvature_axis;
};

/// The gripper's geometry as the hand search uses it: boxes at the full opening (tool frame, axis
/// aligned), grown by the collision margin, and the regions between the jaws.
struct HandGeometry {
  std::vector<Eigen::Vector3d> centres, halves;  ///< boxes tested against cloud points (grown)
  std::vector<Eigen::Vector3d> corners;          ///< corners of the boxes grown by the table clearance
  double x_reach = 0;       ///< largest |x| of a grown box: points farther from the hand's x = 0 plane never collide
  double y_reach = 0;       ///< largest |y| of a grown box
  double front_z = 0;       ///< the front of the foremost grown box
  double tip_z = 0;         ///< the fingertips (front of the pads) in the tool frame
  double palm_front_z = 0;  ///< front of the palm in the tool frame
  double pad_half_x = 0, pad_half_z = 0;
  double inner_half_y = 0;  ///< half the distance between the finger links' inner faces
  double open_m = 0;        ///< the opening at which hands are searched (the stroke's maximum)
};

HandGeometry MakeHandGeometry(const GripperModel& gripper, const GpdOptions& o) {
  HandGeometry h;
  h.open_m = gripper.stroke_max_m;
  for (const GripperBox& b : GripperBoxes(gripper, h.open_m)) {
    // GripperBoxes are axis aligned in the tool frame.
    const Eigen::Vector3d c = b.T_grasp_box.translation();
    const Eigen::Vector3d half = b.half_extents_m + Eigen::Vector3d::Constant(o.collision_margin_m);
    h.centres.push_back(c);
    h.halves.push_back(half);
    h.x_reach = std::max(h.x_reach, std::abs(c.x()) + half.x());
    h.y_reach = std::max(h.y_reach, std::abs(c.y()) + half.y());
    h.front_z = std::max(h.front_z, c.z() + half.z());
    const Eigen::Vector3d table_half = b.half_extents_m + Eigen::Vector3d::Constant(o.table_clearance_m);
    for (int k = 0; k < 8; ++k)
      h.corners.push_back(c + Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1).cwiseProduct(table_half));
  }
  h.pad_half_x = 0.5 * gripper.pad_width_m;
  h.pad_half_z = 0.5 * gripper.pad_length_m;
  h.tip_z = h.pad_half_z;
  h.palm_front_z = -h.pad_half_z - gripper.finger_length_m;
  h.inner_half_y = 0.5 * h.open_m + gripper.pad_thickness_m;
  return h;
}

/// Unit normals of `points` pointing toward the camera at the origin.
Eigen::MatrixX3d CameraFacingNormals(const Eigen::MatrixX3d& points, int k) {
  Eigen::MatrixX3d normals = EstimateNormals(points, k);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    if (normals.row(i).dot(-points.row(i)) < 0) normals.row(i) *= -1;
  return normals;
}

/// GPD's shadow of a single view: points along the camera ray behind each visible point (one per
/// `voxel` cell of the cloud), from one voxel to `length` behind it, one per voxel cell of the shadow.
/// Occluded space may hold the object, so hands must not enter it. Empty when `length` is 0.
Eigen::MatrixX3d ShadowPoints(const Eigen::MatrixX3d& points, double voxel, double length) {
  auto key = [voxel](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = (p / voxel).array().floor();
    return (int64_t(c.x()) & 0x1fffff) | (int64_t(c.y()) & 0x1fffff) << 21 | (int64_t(c.z()) & 0x1fffff) << 42;
  };
  std::unordered_set<int64_t> casters, cells;
  std::vector<Eigen::Vector3d> shadow;
  for (Eigen::Index i = 0; i < points.rows() && length > 0; ++i) {
    const Eigen::Vector3d p = points.row(i).transpose();
    if (!casters.insert(key(p)).second) continue;
    const Eigen::Vector3d ray = p.normalized();
    for (double s = voxel; s <= length + 1e-12; s += voxel) {
      const Eigen::Vector3d q = p + s * ray;
      if (cells.insert(key(q)).second) shadow.push_back(q);
    }
  }
  Eigen::MatrixX3d out(Eigen::Index(shadow.size()), 3);
  for (size_t k = 0; k < shadow.size(); ++k) out.row(Eigen::Index(k)) = shadow[k].transpose();
  return out;
}

/// `count` distinct indices in [0, n), uniformly (a partial Fisher-Yates shuffle).
std::vector<Eigen::Index> SampleIndices(Eigen::Index n, int count, Rng* rng) {
  std::vector<Eigen::Index> idx(n);
  std::iota(idx.begin(), idx.end(), Eigen::Index(0));
  const Eigen::Index m = std::min<Eigen::Index>(count, n);
  for (Eigen::Index i = 0; i < m; ++i) std::swap(idx[i], idx[i + Eigen::Index(rng->Index(n - i))]);
  idx.resize(m);
  return idx;
}

/// GPD's frame at points.row(i): eigenvectors of M = sum n n^T over the normals within `radius`.
LocalFrame EstimateLocalFrame(const Eigen::MatrixX3d& points, const Eigen::MatrixX3d& normals, Eigen::Index i,
                              double radius) {
  LocalFrame f;
  f.sample = points.row(i).transpose();
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
  const double r2 = radius * radius;
  const Eigen::VectorXd d2 = (points.rowwise() - f.sample.transpose()).rowwise().squaredNorm();
  for (Eigen::Index j = 0; j < points.rows(); ++j) {
    if (d2[j] > r2) continue;
    const Eigen::Vector3d n = normals.row(j).transpose();
    M += n * n.transpose();
    mean_normal += n;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(M);  // eigenvalues ascending
  f.curvature_axis = eig.eigenvectors().col(0).normalized();
  f.normal = eig.eigenvectors().col(2).normalized();
  if (f.normal.dot(mean_normal) < 0) f.normal = -f.normal;
  f.binormal = f.curvature_axis.cross(f.normal);
  return f;
}

/// The hand's axes (columns x, y, z of R_cam_tool) rotated by `angle` about the curvature axis:
/// approach z = R(-normal), closing y = R(binormal), x = y x z = the curvature axis.
Eigen::Matrix3d HandAxes(const LocalFrame& f, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d R;
  R.col(1) = c * f.binormal - s * f.normal;
  R.col(2) = -c * f.normal - s * f.binormal;
  R.col(0) = R.col(1).cross(R.col(2));
  return R;
}

/// Cloud points near a sample in hand coordinates (rows: R^T (p - sample)), with their cloud indices.
struct HandPoints {
  Eigen::MatrixX3d q;
  std::vector<Eigen::Index> index;
};

/// The largest depth t (fingertips this far past the sample along the approach, the tool origin at
/// sample + R (0, y_offset, t - tip_z)) reached by sweeping the open hand forward from outside the
/// cloud with no point inside a (grown) gripper box: the smallest t at which some box meets a point,
/// or `limit` when that is smaller.
double SweepLimit(const HandPoints& hp, const HandGeometry& h, double y_offset, double limit) {
  const auto qx = hp.q.col(0), qy = hp.q.col(1), qz = hp.q.col(2);
  for (Eigen::Index i = 0; i < hp.q.rows(); ++i) {
    const double z = qz[i] + h.tip_z;
    if (z - h.front_z >= limit) continue;  // no box front reaches it before the limit
    const double x = qx[i], y = qy[i] - y_offset;
    if (std::abs(y) >= h.y_reach) continue;
    for (size_t b = 0; b < h.centres.size(); ++b) {
      const Eigen::Vector3d& c = h.centres[b];
      const Eigen::Vector3d& e = h.halves[b];
      if (std::abs(x - c.x()) >= e.x() || std::abs(y - c.y()) >= e.y()) continue;
      limit = std::min(limit, z - c.z() - e.z());  // the box's front reaches the point
    }
  }
  return limit;
}

/// With a table: the largest depth at which every box corner stays above the table plane (`height`:
/// the sample's height above it), +inf when the approach does not descend.
double TableLimit(const Eigen::Matrix3d& R, const HandGeometry& h, const Eigen::Vector3d& up, double height,
                  double y_offset) {
  const double descent = -up.dot(R.col(2));
  if (descent <= 1e-9) return kInfinity;
  double limit = kInfinity;
  for (const Eigen::Vector3d& corner : h.corners) {
    const Eigen::Vector3d at_zero = corner + Eigen::Vector3d(0, y_offset, -h.tip_z);
    limit = std::min(limit, (height + up.dot(R * at_zero)) / descent);
  }
  return limit;
}

/// Whether every box corner clears the table at depth t.
bool ClearsTable(const Eigen::Matrix3d& R, const HandGeometry& h, const Eigen::Vector3d& up, double height,
                 double y_offset, double t) {
  for (const Eigen::Vector3d& corner : h.corners)
    if (height + up.dot(R * (corner + Eigen::Vector3d(0, y_offset, t - h.tip_z))) < 0) return false;
  return true;
}

/// The last push step before `limit`: min_depth + k step < limit, or nullopt when none.
std::optional<double> LastFreeStep(double limit, const GpdOptions& o, double max_depth) {
  limit = std::min(limit, max_depth);
  if (!(limit > o.min_depth_m)) return std::nullopt;
  const double k = std::ceil((limit - o.min_depth_m) / o.push_step_m) - 1;
  return o.min_depth_m + std::max(0.0, k) * o.push_step_m;
}

/// The cloud between the jaws of a hand at depth t: extent along y of the closing region (between the
/// fingers), and the points between the pads.
struct Closing {
  int points = 0;  ///< points between the fingers
  double y_min = kInfinity, y_max = -kInfinity;
  std::vector<Eigen::Index> fingers;  ///< rows of HandPoints between the fingers
  std::vector<Eigen::Index> pads;     ///< rows of HandPoints between the pads
};

Closing ClosingRegion(const HandPoints& hp, const HandGeometry& h, double y_offset, double t) {
  Closing c;
  for (Eigen::Index i = 0; i < hp.q.rows(); ++i) {
    const double x = hp.q(i, 0), y = hp.q(i, 1) - y_offset, z = hp.q(i, 2) - t + h.tip_z;
    if (std::abs(x) >= h.pad_half_x || std::abs(y) >= h.inner_half_y || z <= h.palm_front_z || z >= h.tip_z) continue;
    ++c.points;
    c.fingers.push_back(i);
    c.y_min = std::min(c.y_min, y);
    c.y_max = std::max(c.y_max, y);
    if (std::abs(z) < h.pad_half_z) c.pads.push_back(i);
  }
  return c;
}

/// Whether the object's extent between the fingers fits the stroke with clearance on both sides.
bool FitsStroke(const Closing& c, const GripperModel& gripper, const GpdOptions& o) {
  if (c.points == 0) return false;
  const double width = c.y_max - c.y_min;
  return width + 2 * o.width_clearance_m <= gripper.stroke_max_m && width >= gripper.stroke_min_m;
}

/// Everything one hand search needs besides the hand.
struct SearchContext {
  const Eigen::MatrixX3d& normals;
  const GripperModel& gripper;
  const GpdOptions& o;
  const HandGeometry& h;
  std::optional<Eigen::Vector3d> up;
  double height = 0;  ///< the sample's height above the table plane, with `up`
};

/// The collision-free depth of the hand at `y_offset`, or nullopt.
std::optional<double> PushHand(const HandPoints& hp, const HandPoints& shadow, const Eigen::Matrix3d& R,
                               const SearchContext& s, double y_offset) {
  double limit = SweepLimit(shadow, s.h, y_offset, SweepLimit(hp, s.h, y_offset, kInfinity));
  if (s.up) limit = std::min(limit, TableLimit(R, s.h, *s.up, s.height, y_offset));
  const double max_depth = s.h.tip_z - s.h.palm_front_z;  // the palm's front at the sample
  const auto t = LastFreeStep(limit, s.o, max_depth);
  if (t && s.up && !ClearsTable(R, s.h, *s.up, s.height, y_offset, *t)) return std::nullopt;
  return t;
}

/// The contacts (FindContactSides) among `rows` of `hp`, with the tool origin at `o_hand`.
ContactSides ToolContacts(const HandPoints& hp, const Eigen::Matrix3d& R, const SearchContext& s,
                          const Eigen::Vector3d& o_hand, const std::vector<Eigen::Index>& rows, const Closing& c) {
  Eigen::MatrixX3d p_tool(rows.size(), 3), n_tool(rows.size(), 3);
  for (size_t k = 0; k < rows.size(); ++k) {
    p_tool.row(k) = hp.q.row(rows[k]) - o_hand.transpose();
    n_tool.row(k) = (R.transpose() * s.normals.row(hp.index[rows[k]]).transpose()).transpose();
  }
  return FindContactSides(p_tool, n_tool, c.y_min, c.y_max, s.o.contact_band_m);
}

/// One hand of GPD's search: push, centre between the outermost points, push again, test and score.
/// `hp` and `shadow` hold the cloud and its shadow in the hand's coordinates. `collision_free` counts
/// hands whose first push succeeds.
std::optional<GpdCandidate> EvaluateHand(const LocalFrame& f, const HandPoints& hp, const HandPoints& shadow,
                                         const Eigen::Matrix3d& R, const SearchContext& s, int* collision_free) {
  const auto t0 = PushHand(hp, shadow, R, s, 0.0);
  if (!t0) return std::nullopt;
  ++*collision_free;
  const Closing first = ClosingRegion(hp, s.h, 0.0, *t0);
  if (!FitsStroke(first, s.gripper, s.o)) return std::nullopt;
  const double y_offset = 0.5 * (first.y_min + first.y_max);
  const auto t = PushHand(hp, shadow, R, s, y_offset);
  if (!t) return std::nullopt;
  const Closing c = ClosingRegion(hp, s.h, y_offset, *t);
  if (!FitsStroke(c, s.gripper, s.o) || int(c.pads.size()) < s.o.min_points_between) return std::nullopt;
  if (std::max(-c.y_min, c.y_max) > 0.5 * s.h.open_m - s.o.width_clearance_m) return std::nullopt;

  const Eigen::Vector3d o_hand(0, y_offset, *t - s.h.tip_z);  // tool origin in hand coordinates
  // A jaw is behind a visible surface when that side's outermost points face the other jaw; the
  // score counts the contacts between the pads.
  const ContactSides outermost = ToolContacts(hp, R, s, o_hand, c.fingers, c);
  for (int side : {0, 1})
    if (outermost.count[side] > 0 && outermost.alignment[side] < s.o.min_contact_alignment) return std::nullopt;
  const ContactSides sides = ToolContacts(hp, R, s, o_hand, c.pads, c);
  GpdCandidate cand;
  cand.T_cam_grasp.linear() = R;
  cand.T_cam_grasp.translation() = f.sample + R * o_hand;
  cand.score = AntipodalScore(sides, s.o.friction_cone_deg);
  cand.points_between = int(c.pads.size());
  cand.width_m = c.y_max - c.y_min;
  return cand;
}

/// Cloud points within `x_reach` of the plane through the sample normal to the curvature axis (the
/// only ones a hand rotated about that axis can touch), relative to the sample.
HandPoints SlabAround(const Eigen::MatrixX3d& points, const LocalFrame& f, double x_reach) {
  HandPoints slab;
  std::vector<Eigen::Index> keep;
  const Eigen::VectorXd x = points * f.curvature_axis;
  const double x0 = f.sample.dot(f.curvature_axis);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    if (std::abs(x[i] - x0) < x_reach) keep.push_back(i);
  slab.q.resize(Eigen::Index(keep.size()), 3);
  for (int c = 0; c < 3; ++c)
    for (size_t k = 0; k < keep.size(); ++k) slab.q(Eigen::Index(k), c) = points(keep[k], c) - f.sample[c];
  slab.index = std::move(keep);
  return slab;
}

}  // namespace

GpdResult GpdCandidates(const Eigen::MatrixX3d& visible_cam, const GripperModel& gripper, const GpdOptions& o,
                        uint64_t seed, const std::optional<Eigen::Vector3d>& up_cam) {
  if (auto why = o.Check(); !why.empty()) throw UsageError("gpd options: " + why);
  const Eigen::Index min_points = std::max(10, o.min_points_between);
  if (visible_cam.rows() < min_points)
    throw WorkError("gpd: the visible cloud has " + std::to_string(visible_cam.rows()) + " points, fewer than " +
                    std::to_string(min_points));
  const Eigen::MatrixX3d normals = CameraFacingNormals(visible_cam, o.normal_neighbours);
  const Eigen::MatrixX3d shadow = ShadowPoints(visible_cam, o.shadow_voxel_m, o.shadow_length_m);
  const HandGeometry h = MakeHandGeometry(gripper, o);
  std::optional<Eigen::Vector3d> up;
  double table_height = 0;
  if (up_cam) {
    up = up_cam->normalized();
    table_height = (visible_cam * *up).minCoeff();
  }
  const double max_up = std::sin(o.max_upward_approach_deg * M_PI / 180);

  Rng rng(seed, {HashString("gpd")});
  GpdResult result;
  for (const Eigen::Index i : SampleIndices(visible_cam.rows(), o.samples, &rng)) {
    ++result.sampled;
    const LocalFrame f = EstimateLocalFrame(visible_cam, normals, i, o.neighbour_radius_m);
    // The slab is rotated into each hand's coordinates; x (the curvature axis) is shared by all.
    const HandPoints slab = SlabAround(visible_cam, f, h.x_reach);
    const HandPoints shadow_slab = SlabAround(shadow, f, h.x_reach);
    SearchContext s{normals, gripper, o, h, up, up ? up->dot(f.sample) - table_height : 0.0};
    HandPoints hp{Eigen::MatrixX3d(slab.q.rows(), 3), slab.index};
    HandPoints hp_shadow{Eigen::MatrixX3d(shadow_slab.q.rows(), 3), shadow_slab.index};
    for (int k = 0; k < o.hand_orientations; ++k) {
      ++result.hands;
      const Eigen::Matrix3d R = HandAxes(f, (-90.0 + 180.0 * k / o.hand_orientations) * M_PI / 180);
      if (up && up->dot(R.col(2)) > max_up) continue;  // approaching from below the table
      hp.q.noalias() = slab.q * R;
      hp_shadow.q.noalias() = shadow_slab.q * R;
      if (auto cand = EvaluateHand(f, hp, hp_shadow, R, s, &result.collision_free)) result.candidates.push_back(*cand);
    }
  }
  if (result.candidates.empty())
    throw WorkError("gpd: no collision-free hand with the object between its fingers among " +
                    std::to_string(result.hands) + " hands at " + std::to_string(result.sampled) + " samples");
  std::stable_sort(result.candidates.begin(), result.candidates.end(),
                   [](const GpdCandidate& a, const GpdCandidate& b) { return a.score > b.score; });
  return result;
}

}  // namespace gf
