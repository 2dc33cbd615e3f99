#include "runtime/refine.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "core/error.h"
#include "core/random.h"
#include "core/transform.h"
#include "runtime/align.h"

namespace gf {

void SnapOptions::Serialize(OptionsVisitor* v) {
  v->Visit("grasp_point_tool", &grasp_point_tool, "the grasp point in the tool frame (m); default the tool origin");
  v->Visit("min_side_points", &min_side_points, "cloud points needed in the closing region per side, >= 1");
  v->Visit("region_slack_m", &region_slack_m, "widens the pads' region in x and z (m), >= 0");
  v->Visit("orient_yaw_range_deg", &orient_yaw_range_deg, "srnet+orient: yaws in [-range, range] about the approach axis (deg)");
  v->Visit("orient_yaw_steps", &orient_yaw_steps, "srnet+orient: number of yaws, >= 1");
  v->Visit("orient_tilt_deg", &orient_tilt_deg, "srnet+orient: tilts about the tool x and y axes (deg), >= 0");
  v->Visit("orient_change_penalty", &orient_change_penalty, "srnet+orient: score penalty per radian of rotation change, >= 0");
}

std::string SnapOptions::Check() const {
  if (!grasp_point_tool.allFinite()) return "snap.grasp_point_tool must be finite";
  if (min_side_points < 1) return "snap.min_side_points must be >= 1";
  if (!(region_slack_m >= 0)) return "snap.region_slack_m must be >= 0";
  if (orient_yaw_steps < 1 || !(orient_yaw_range_deg >= 0) || !(orient_tilt_deg >= 0) || !(orient_change_penalty >= 0))
    return "snap.orient_* must be >= 0 (yaw steps >= 1)";
  return "";
}

namespace {

struct Contacts {
  bool found = false;
  double y_min = 0, y_max = 0;
  std::vector<Eigen::Index> left, right;  ///< points near each extreme
};

// Points of the closing region in the frame of the grasp point (tool axes).
Contacts FindContacts(const Eigen::Isometry3d& T_cam_grasp, const Eigen::Vector3d& g_tool,
                      const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr, const SnapOptions& o) {
  const Eigen::Isometry3d T_grasp_cam = T_cam_grasp.inverse();
  const double hx = gr.pad_width_m / 2 + o.region_slack_m, hz = gr.pad_length_m / 2 + o.region_slack_m;
  const double hy = gr.stroke_max_m / 2;
  Contacts c;
  c.y_min = 1e9;
  c.y_max = -1e9;
  std::vector<std::pair<Eigen::Index, double>> in;
  for (Eigen::Index i = 0; i < cloud_cam.rows(); ++i) {
    const Eigen::Vector3d q = T_grasp_cam * Eigen::Vector3d(cloud_cam.row(i).transpose()) - g_tool;
    if (std::abs(q.x()) > hx || std::abs(q.z()) > hz || std::abs(q.y()) > hy) continue;
    in.emplace_back(i, q.y());
    c.y_min = std::min(c.y_min, q.y());
    c.y_max = std::max(c.y_max, q.y());
  }
  if (int(in.size()) < 2 * o.min_side_points) return c;
  const double band = 0.002;
  for (const auto& [i, y] : in) {
    if (y <= c.y_min + band) c.left.push_back(i);
    if (y >= c.y_max - band) c.right.push_back(i);
  }
  c.found = true;
  return c;
}

Eigen::Isometry3d Shift(const Eigen::Isometry3d& T, const Eigen::Vector3d& d_tool) {
  Eigen::Isometry3d out = T;
  out.translation() += T.linear() * d_tool;
  return out;
}

}  // namespace

SnapResult SnapGrasp(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam,
                     const GripperModel& gripper, const SnapOptions& o) {
  if (cloud_cam.rows() == 0) throw WorkError("snapping: the cloud is empty");
  SnapResult r;
  const Contacts c = FindContacts(T_cam_grasp, o.grasp_point_tool, cloud_cam, gripper, o);
  if (c.found) {
    const double mid = 0.5 * (c.y_min + c.y_max);
    r.T_cam_grasp = Shift(T_cam_grasp, Eigen::Vector3d(0, mid, 0));
    r.moved_m = std::abs(mid);
    r.how = "contacts";
    r.width_m = c.y_max - c.y_min;
    return r;
  }
  const Eigen::Vector3d g_cam = T_cam_grasp * o.grasp_point_tool;
  PointIndex index(cloud_cam);
  const int k = index.Nearest(g_cam);
  const Eigen::Vector3d d_cam = cloud_cam.row(k).transpose() - g_cam;
  r.T_cam_grasp = T_cam_grasp;
  r.T_cam_grasp.translation() += d_cam;
  r.moved_m = d_cam.norm();
  r.how = "nearest";
  return r;
}

SnapResult SnapGraspOriented(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam,
                             const Eigen::MatrixX3d& normals_cam, const GripperModel& gripper, const SnapOptions& o) {
  if (cloud_cam.rows() == 0) throw WorkError("snapping: the cloud is empty");
  // Bring the proposal onto the cloud first, so that the rotations are searched about a grasp point
  // that has the object between the jaws.
  const SnapResult start = SnapGrasp(T_cam_grasp, cloud_cam, gripper, o);
  const Eigen::Vector3d g_tool = o.grasp_point_tool;
  double best_score = -1e9;
  SnapResult best = start;
  best.how = "orient";
  const double clearance = 0.005;
  const std::vector<std::pair<double, double>> tilts{
      {0, 0}, {o.orient_tilt_deg, 0}, {-o.orient_tilt_deg, 0}, {0, o.orient_tilt_deg}, {0, -o.orient_tilt_deg}};
  for (int yi = 0; yi < o.orient_yaw_steps; ++yi) {
    const double yaw = o.orient_yaw_steps == 1 ? 0.0
                                               : (-o.orient_yaw_range_deg + 2 * o.orient_yaw_range_deg * yi / (o.orient_yaw_steps - 1)) * M_PI / 180;
    for (const auto& [tx, ty] : tilts) {
      const Eigen::Matrix3d dR = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(tx * M_PI / 180, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(ty * M_PI / 180, Eigen::Vector3d::UnitY()))
                                     .toRotationMatrix();
      // Rotate about the grasp point.
      Eigen::Isometry3d T = start.T_cam_grasp;
      const Eigen::Vector3d g_cam = T * g_tool;
      T.linear() = start.T_cam_grasp.linear() * dR;
      T.translation() = g_cam - T.linear() * g_tool;
      const Contacts c = FindContacts(T, g_tool, cloud_cam, gripper, o);
      if (!c.found || c.left.empty() || c.right.empty()) continue;
      const double width = c.y_max - c.y_min;
      if (width + 2 * clearance > gripper.stroke_max_m) continue;
      const double mid = 0.5 * (c.y_min + c.y_max);
      const Eigen::Isometry3d Tc = Shift(T, Eigen::Vector3d(0, mid, 0));
      const Eigen::Vector3d y_cam = Tc.linear().col(1);
      double anti = 0;
      for (auto i : c.left) anti += std::abs(normals_cam.row(i).dot(y_cam)) / (2.0 * c.left.size());
      for (auto i : c.right) anti += std::abs(normals_cam.row(i).dot(y_cam)) / (2.0 * c.right.size());
      // Collision: no cloud point inside a gripper box with the jaws just open around the contacts.
      const auto boxes = GripperBoxes(gripper, width + 2 * clearance);
      const Eigen::Isometry3d T_grasp_cam = (Tc * Eigen::Translation3d(g_tool)).inverse();
      int hits = 0;
      for (Eigen::Index i = 0; i < cloud_cam.rows() && hits == 0; ++i) {
        const Eigen::Vector3d q = T_grasp_cam * Eigen::Vector3d(cloud_cam.row(i).transpose());
        for (const auto& b : boxes) {
          const Eigen::Vector3d qb = b.T_grasp_box.inverse() * q;
          if ((qb.cwiseAbs() - b.half_extents_m).maxCoeff() < 0) {
            ++hits;
            break;
          }
        }
      }
      if (hits) continue;
      const double angle = Eigen::AngleAxisd(dR).angle();
      const double s = anti - o.orient_change_penalty * angle;
      if (s > best_score) {
        best_score = s;
        best.T_cam_grasp = Tc;
        best.antipodal = anti;
        best.width_m = width;
        best.rotated_rad = angle;
      }
    }
  }
  best.moved_m = (best.T_cam_grasp * g_tool - T_cam_grasp * g_tool).norm();
  if (best_score <= -1e9) {  // no collision-free antipodal placement: keep the plain snap
    SnapResult r = start;
    r.how = start.how + " (orient found no collision-free placement)";
    return r;
  }
  return best;
}

Eigen::Isometry3d NaiveProposal(const Eigen::MatrixX3d& visible_cam, const Eigen::Isometry3d& T_cam_table,
                                double height_m, double offset_m, uint64_t seed) {
  if (visible_cam.rows() == 0) throw WorkError("naive proposal: the visible cloud is empty");
  const Eigen::Isometry3d T_table_cam = T_cam_table.inverse();
  Eigen::MatrixX3d p(visible_cam.rows(), 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) = (T_table_cam * Eigen::Vector3d(visible_cam.row(i).transpose())).transpose();
  const Eigen::Vector2d c = p.leftCols<2>().colwise().mean().transpose();
  const Eigen::MatrixX2d d = p.leftCols<2>().rowwise() - c.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(d.transpose() * d);
  const Eigen::Vector2d minor = es.eigenvectors().col(0);
  Rng rng(seed, {0x4e41495645ULL});
  const double ox = rng.Uniform(-offset_m, offset_m), oy = rng.Uniform(-offset_m, offset_m);
  Eigen::Isometry3d T_table_grasp = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d z(0, 0, -1), y(minor.x(), minor.y(), 0);
  T_table_grasp.linear() << y.cross(z), y, z;
  T_table_grasp.translation() = Eigen::Vector3d(c.x() + ox, c.y() + oy, height_m);
  return T_cam_table * T_table_grasp;
}

}  // namespace gf
