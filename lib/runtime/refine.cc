#include "runtime/refine.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "core/rng_streams.h"
#include "core/transform.h"
#include "runtime/align.h"

namespace gf {

void SnapOptions::Serialize(OptionsVisitor* v) {
  v->VisitEnum("method", &method, "center (observed contacts, then depth) or nearest (the paper: grasp point to its nearest cloud point)", kSnapMethodNames);
  v->Visit("min_side_points", &min_side_points, "center: observed contact points needed on each side", AtLeast(1));
  v->Visit("region_slack_m", &region_slack_m, "widens the pads' region in x and z (m)", AtLeast(0));
  v->Visit("contact_band_m", &contact_band_m, "center: points this close to a side's extreme form its contact (m)", Above(0));
  v->Visit("contact_normal_min", &contact_normal_min, "center: a contact point's outward normal . pad direction", InRange(0, 1));
  v->Visit("edge_probe_m", &edge_probe_m, "center: an edge counts as a side when the camera saw empty space this far beyond it (m)", Above(0));
  v->Visit("min_width_m", &min_width_m, "center: contacts closer than this are one surface (m)", AtLeast(0));
  v->Visit("measured_first", &measured_first, "center, srnet refinements: a side's contact from the visible cloud where it shows one");
  v->Visit("palm_clearance_m", &palm_clearance_m, "center: a grasp deeper than this short of the palm moves back (m)", AtLeast(0));
  v->Visit("orient_yaw_range_deg", &orient_yaw_range_deg, "srnet+orient: yaws in [-range, range] about the approach axis (deg)", AtLeast(0));
  v->Visit("orient_yaw_steps", &orient_yaw_steps, "srnet+orient: number of yaws", AtLeast(1));
  v->Visit("orient_tilt_deg", &orient_tilt_deg, "srnet+orient: tilts about the tool x and y axes (deg)", AtLeast(0));
  v->Visit("orient_change_penalty", &orient_change_penalty, "srnet+orient: score penalty per radian of rotation change", AtLeast(0));
  v->Visit("orient_keep_antipodal", &orient_keep_antipodal, "srnet+orient: a collision-free snapped grasp this antipodal is kept", InRange(0, 1));
  v->Visit("orient_min_gain", &orient_min_gain, "srnet+orient: a rotation must beat the snapped grasp's score by this", AtLeast(0));
  v->Visit("orient_seen_empty", &orient_seen_empty, "srnet+orient: a rotation may not put more gripper boxes than the snapped grasp where the camera did not see empty space");
  v->Visit("orient_clearance_m", &orient_clearance_m, "srnet+orient: jaw opening beyond the contacts in the collision test (m)", AtLeast(0));
}

std::string SnapOptions::Check() const { return CheckOptionRanges(*this); }

namespace {

// Cloud points inside an axis-aligned box of the tool frame: their indices into the cloud and their
// tool-frame coordinates.
struct ToolSelection {
  std::vector<Eigen::Index> index;
  std::vector<Eigen::Vector3d> p_tool;
};

ToolSelection SelectInToolBox(const Eigen::Isometry3d& T_tool_cam, const Eigen::MatrixX3d& cloud_cam,
                              const Eigen::Vector3d& lo_tool, const Eigen::Vector3d& hi_tool) {
  ToolSelection s;
  for (Eigen::Index i = 0; i < cloud_cam.rows(); ++i) {
    const Eigen::Vector3d q = T_tool_cam * Eigen::Vector3d(cloud_cam.row(i).transpose());
    if ((q.array() < lo_tool.array()).any() || (q.array() > hi_tool.array()).any()) continue;
    s.index.push_back(i);
    s.p_tool.push_back(q);
  }
  return s;
}

// Where the normals of a cloud come from: given for every point (a reconstruction's), or estimated
// on the selected points alone and turned toward the viewpoint (a visible cloud) or away from the
// whole cloud's centroid.
struct NormalSource {
  const Eigen::MatrixX3d* normals_cam = nullptr;
  std::optional<Eigen::Vector3d> viewpoint_cam;
  Eigen::Vector3d centroid_cam = Eigen::Vector3d::Zero();
};

std::vector<Eigen::Vector3d> ToolNormals(const ToolSelection& sel, const Eigen::MatrixX3d& cloud_cam,
                                         const Eigen::Isometry3d& T_tool_cam, const NormalSource& src) {
  std::vector<Eigen::Vector3d> n_tool(sel.index.size());
  Eigen::MatrixX3d n_cam;
  if (src.normals_cam) {
    n_cam.resize(Eigen::Index(sel.index.size()), 3);
    for (size_t k = 0; k < sel.index.size(); ++k) n_cam.row(Eigen::Index(k)) = src.normals_cam->row(sel.index[k]);
  } else {
    Eigen::MatrixX3d p(Eigen::Index(sel.index.size()), 3);
    for (size_t k = 0; k < sel.index.size(); ++k) p.row(Eigen::Index(k)) = cloud_cam.row(sel.index[k]);
    n_cam = sel.index.size() >= 4 ? EstimateNormals(p) : Eigen::MatrixX3d::Zero(p.rows(), 3);
    for (Eigen::Index k = 0; k < p.rows(); ++k) {
      const Eigen::Vector3d out = src.viewpoint_cam ? Eigen::Vector3d(*src.viewpoint_cam - p.row(k).transpose())
                                                    : Eigen::Vector3d(p.row(k).transpose() - src.centroid_cam);
      if (n_cam.row(k).dot(out) < 0) n_cam.row(k) *= -1;
    }
  }
  for (size_t k = 0; k < sel.index.size(); ++k) n_tool[k] = T_tool_cam.linear() * n_cam.row(Eigen::Index(k)).transpose();
  return n_tool;
}

// The two contacts the closing pads would make, in the tool frame.
struct Contacts {
  bool observed = false;   ///< both sides seen as surfaces facing their pads
  double y_left = 0, y_right = 0;
  std::vector<Eigen::Index> left, right;  ///< cloud indices of each contact's points
  double antipodal = 0;    ///< mean |n . y| over both contacts' facing points
  /// The smaller side's extent across the pad (x), over the pad's width, at most 1: a face under the
  /// pad covers it, an edge or corner (whose estimated normals face the pad too) is a thin line.
  double coverage = 0;
  double Quality() const { return observed ? antipodal * coverage : 0.0; }
};

// The closing region: the pads' extent in x and z (plus slack) about the tool origin, the whole stroke in y.
ToolSelection ClosingRegion(const Eigen::Isometry3d& T_tool_cam, const Eigen::MatrixX3d& cloud_cam,
                            const GripperModel& gr, const SnapOptions& o) {
  const Eigen::Vector3d half(gr.pad_width_m / 2 + o.region_slack_m, gr.stroke_max_m / 2, gr.pad_length_m / 2 + o.region_slack_m);
  return SelectInToolBox(T_tool_cam, cloud_cam, -half, half);
}

// The space between the fingers, from the palm's face (less its clearance) to the fingertips.
ToolSelection BetweenFingers(const Eigen::Isometry3d& T_tool_cam, const Eigen::MatrixX3d& cloud_cam,
                             const GripperModel& gr, const SnapOptions& o) {
  const double hx = gr.pad_width_m / 2 + o.region_slack_m;
  const double z_palm = -gr.pad_length_m / 2 - gr.finger_length_m + o.palm_clearance_m;
  return SelectInToolBox(T_tool_cam, cloud_cam, Eigen::Vector3d(-hx, -gr.stroke_max_m / 2, z_palm),
                         Eigen::Vector3d(hx, gr.stroke_max_m / 2, gr.pad_length_m / 2 + o.region_slack_m));
}

// What confirms a side's extreme that is only the edge of a face toward the palm (a box's top face
// seen from above, its far edge over the side the camera cannot see): the camera saw empty space just
// beyond it. Without an image no edge counts.
struct EdgeCheck {
  const RgbdImage* image = nullptr;
  Eigen::Isometry3d T_cam_tool = Eigen::Isometry3d::Identity();
};

// True when the camera saw no object at `p_tool` pushed `edge_probe_m` outward along the closing axis:
// the ray through that point missed the object's mask, or met the object behind it.
bool SeenEmptyBeyond(const EdgeCheck& e, const Eigen::Vector3d& p_tool, int side, const SnapOptions& o) {
  const Eigen::Vector3d probe_cam = e.T_cam_tool * (p_tool + Eigen::Vector3d(0, side ? o.edge_probe_m : -o.edge_probe_m, 0));
  const auto px = e.image->camera.Pixel(probe_cam);
  if (!px) return false;
  const int row = px->y(), col = px->x();
  // Outside the object's mask the ray missed the object altogether; inside it, the object was seen
  // behind the probe.
  if (e.image->mask.at<uint8_t>(row, col) < 128) return true;
  const uint16_t d = e.image->depth.at<uint16_t>(row, col);
  return d > 0 && d * e.image->depth_scale > probe_cam.z() + o.edge_probe_m;
}

// Each side's contact: the points within the band of its extreme whose normals face its pad, or,
// with `edges`, the confirmed edge of a face toward the palm.
Contacts FindContacts(const ToolSelection& region, const std::vector<Eigen::Vector3d>& n_tool, double pad_width_m,
                      const SnapOptions& o, const EdgeCheck* edges = nullptr) {
  Contacts c;
  if (region.index.empty()) return c;
  double y_min = std::numeric_limits<double>::infinity(), y_max = -y_min;
  for (const auto& p : region.p_tool) {
    y_min = std::min(y_min, p.y());
    y_max = std::max(y_max, p.y());
  }
  c.y_left = y_min;
  c.y_right = y_max;
  std::vector<size_t> face[2], edge[2];  // region entries
  size_t facing_other[2] = {0, 0};       // points in a side's band that face the other pad
  for (size_t k = 0; k < region.index.size(); ++k) {
    const double y = region.p_tool[k].y(), ny = n_tool[k].y();
    // A face toward the palm, not toward either pad (a face's blended normals at its edge face both).
    const bool palm_facing = edges && -n_tool[k].z() >= o.contact_normal_min && std::abs(ny) < o.contact_normal_min;
    // The left pad comes from -y: a surface it touches faces -y.
    const bool at_side[2] = {y <= y_min + o.contact_band_m, y >= y_max - o.contact_band_m};
    const bool facing[2] = {-ny >= o.contact_normal_min, ny >= o.contact_normal_min};
    for (int side = 0; side < 2; ++side) {
      if (!at_side[side]) continue;
      if (facing[side]) face[side].push_back(k);
      else if (palm_facing) edge[side].push_back(k);
      else if (facing[1 - side]) ++facing_other[side];
    }
  }
  double anti = 0;
  size_t used = 0;
  double extent[2] = {0, 0};
  for (int side = 0; side < 2; ++side) {
    std::vector<size_t> pts = face[side];
    if (int(pts.size()) < o.min_side_points && int(edge[side].size()) >= o.min_side_points && edges && edges->image) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (size_t k : edge[side]) mean += region.p_tool[k] / double(edge[side].size());
      if (SeenEmptyBeyond(*edges, mean, side, o)) pts.insert(pts.end(), edge[side].begin(), edge[side].end());
    }
    // A band whose points mostly face the other pad is the other contact's face, thick in the depth
    // noise: a few of its noisy normals (or its rim's, blended toward the palm) face this pad too. Taken
    // for two contacts 4-5 mm apart, it centred correct grasps 26 mm off into a collision (the protocol's
    // potted meat from the 5 deg camera; the demo box at 15 deg with 1.4 mm noise).
    if (pts.size() < facing_other[side]) pts.clear();
    double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
    for (size_t k : pts) {
      (side ? c.right : c.left).push_back(region.index[k]);
      anti += std::abs(n_tool[k].y());
      x_lo = std::min(x_lo, region.p_tool[k].x());
      x_hi = std::max(x_hi, region.p_tool[k].x());
    }
    used += pts.size();
    extent[side] = pts.empty() ? 0 : x_hi - x_lo;
  }
  if (!c.left.empty() && !c.right.empty()) c.coverage = std::min(1.0, std::min(extent[0], extent[1]) / pad_width_m);
  c.observed = int(c.left.size()) >= o.min_side_points && int(c.right.size()) >= o.min_side_points &&
               y_max - y_min >= o.min_width_m;
  if (used) c.antipodal = anti / double(used);
  return c;
}

Eigen::Isometry3d Shift(const Eigen::Isometry3d& T, const Eigen::Vector3d& d_tool) {
  Eigen::Isometry3d out = T;
  out.translation() += T.linear() * d_tool;
  return out;
}

// The depth step along the approach axis: the surface between the pads nearest the palm (between the
// contacts when they are known), searched from the palm's face to a pad length beyond the fingertips.
// The grasp point is the pads' least reach: a grasp whose surface lies behind it (the pads reach
// further over the object) with the palm still clear is left as it is; a shallower one moves in until
// the grasp point is on the surface, one too deep for the palm moves back to it. 0 when no surface
// lies between the pads.
ToolSelection BetweenPads(const Eigen::Isometry3d& T_tool_cam, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr,
                          const SnapOptions& o, const Contacts& c) {
  const double y_lo = c.observed ? c.y_left + o.contact_band_m : -gr.stroke_max_m / 2;
  const double y_hi = c.observed ? c.y_right - o.contact_band_m : gr.stroke_max_m / 2;
  const double hx = gr.pad_width_m / 2 + o.region_slack_m;
  const double z_palm = -gr.pad_length_m / 2 - gr.finger_length_m;
  return SelectInToolBox(T_tool_cam, cloud_cam, Eigen::Vector3d(-hx, y_lo, z_palm),
                         Eigen::Vector3d(hx, y_hi, 1.5 * gr.pad_length_m));
}

bool HasPointsBetweenPads(const Eigen::Isometry3d& T_tool_cam, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr,
                          const SnapOptions& o, const Contacts& c) {
  return !BetweenPads(T_tool_cam, cloud_cam, gr, o, c).index.empty();
}

double DepthStep(const Eigen::Isometry3d& T_tool_cam, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr,
                 const SnapOptions& o, const Contacts& c) {
  const double z_palm = -gr.pad_length_m / 2 - gr.finger_length_m;
  const ToolSelection between = BetweenPads(T_tool_cam, cloud_cam, gr, o, c);
  if (between.index.empty()) return 0;
  double z_surface = std::numeric_limits<double>::infinity();
  for (const auto& p : between.p_tool) z_surface = std::min(z_surface, p.z());
  const double z_grasp = gr.grasp_point_m.z();
  if (z_surface <= z_grasp && z_surface >= z_palm + o.palm_clearance_m) return 0;
  return z_surface - z_grasp;
}

// The paper's snap: the grasp point onto its nearest cloud point, orientation unchanged.
SnapResult SnapNearest(const Eigen::Isometry3d& T_cam_tool, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr) {
  const Eigen::Vector3d g_cam = T_cam_tool * gr.grasp_point_m;
  PointIndex index(cloud_cam);
  const int k = index.Nearest(g_cam);
  const Eigen::Vector3d d_cam = cloud_cam.row(k).transpose() - g_cam;
  SnapResult r;
  r.T_cam_grasp = T_cam_tool;
  r.T_cam_grasp.translation() += d_cam;
  r.moved_m = d_cam.norm();
  r.how = "nearest";
  return r;
}

// The measured part of a cloud that is measured and predicted (the visible cloud beside the
// reconstruction's hidden points), and how its normals are oriented (toward the camera).
struct MeasuredPart {
  const Eigen::MatrixX3d* cloud_cam = nullptr;
  NormalSource normals;
};

// Each side's contact from the measured cloud where it shows one, else from the whole cloud. A
// reconstruction that is too large or slightly misplaced puts points beyond a face the camera saw:
// centring on them moved correct grasps by centimetres (Library + SRNet on the demo boxes, 5 of 200
// views, 30-47 mm). A measurement beats a prediction; the prediction only stands in for a side the
// camera did not see.
Contacts MeasuredFirst(const Contacts& whole, const Contacts& seen, const SnapOptions& o) {
  Contacts c = whole;
  const bool seen_side[2] = {int(seen.left.size()) >= o.min_side_points, int(seen.right.size()) >= o.min_side_points};
  if (seen_side[0]) {
    c.y_left = seen.y_left;
    c.left = seen.left;
  }
  if (seen_side[1]) {
    c.y_right = seen.y_right;
    c.right = seen.right;
  }
  if (seen_side[0] && seen_side[1]) {
    c.antipodal = seen.antipodal;
    c.coverage = seen.coverage;
  }
  c.observed = int(c.left.size()) >= o.min_side_points && int(c.right.size()) >= o.min_side_points &&
               c.y_right - c.y_left >= o.min_width_m;
  return c;
}

// Centring on observed contacts, then depth, then centring again in the region the depth step moved to.
SnapResult SnapCenter(const Eigen::Isometry3d& T_cam_tool, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr,
                      const SnapOptions& o, const NormalSource& normals, const RgbdImage* image,
                      const MeasuredPart* measured = nullptr) {
  Eigen::Isometry3d T = T_cam_tool;
  bool centred = false, any_region = false;
  double width = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::Isometry3d T_tool_cam = T.inverse();
    const ToolSelection region = BetweenFingers(T_tool_cam, cloud_cam, gr, o);
    if (region.index.empty()) continue;
    any_region = true;
    const EdgeCheck edge_check{image, T};
    Contacts c = FindContacts(region, ToolNormals(region, cloud_cam, T_tool_cam, normals), gr.pad_width_m, o, &edge_check);
    if (measured) {
      const ToolSelection seen = BetweenFingers(T_tool_cam, *measured->cloud_cam, gr, o);
      const Contacts seen_c = FindContacts(seen, ToolNormals(seen, *measured->cloud_cam, T_tool_cam, measured->normals),
                                           gr.pad_width_m, o, &edge_check);
      c = MeasuredFirst(c, seen_c, o);
    }
    Eigen::Vector3d d_tool = Eigen::Vector3d::Zero();
    if (c.observed) {
      d_tool.y() = 0.5 * (c.y_left + c.y_right);
      width = c.y_right - c.y_left;
      centred = true;
    }
    // The depth step, too, on the measured surface where the camera saw one between the pads: a
    // reconstruction's points nearer the palm retracted correct grasps by 44 mm (demo gelatin box).
    if (pass == 0) {
      const bool on_measured = measured && HasPointsBetweenPads(T_tool_cam, *measured->cloud_cam, gr, o, c);
      d_tool.z() = DepthStep(T_tool_cam, on_measured ? *measured->cloud_cam : cloud_cam, gr, o, c);
    }
    T = Shift(T, d_tool);
  }
  if (!any_region) return SnapNearest(T_cam_tool, cloud_cam, gr);
  SnapResult r;
  r.T_cam_grasp = T;
  r.moved_m = (T.translation() - T_cam_tool.translation()).norm();
  r.how = centred ? "center" : "center depth";
  r.width_m = width;
  return r;
}

SnapResult Snap(const Eigen::Isometry3d& T_cam_tool, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr,
                const SnapOptions& o, const NormalSource& normals, const RgbdImage* image = nullptr,
                const MeasuredPart* measured = nullptr) {
  if (cloud_cam.rows() == 0) throw WorkError("snapping: the cloud is empty");
  if (o.method == SnapMethod::kNearest) return SnapNearest(T_cam_tool, cloud_cam, gr);
  return SnapCenter(T_cam_tool, cloud_cam, gr, o, normals, image, o.measured_first ? measured : nullptr);
}

// True when a point of `cloud_cam` lies inside a gripper box, the jaws `opening_m` apart.
bool Collides(const Eigen::Isometry3d& T_cam_tool, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gr,
              double opening_m) {
  const auto boxes = GripperBoxes(gr, opening_m);
  std::vector<Eigen::Isometry3d> T_box_tool;
  for (const auto& b : boxes) T_box_tool.push_back(b.T_grasp_box.inverse());
  const Eigen::Isometry3d T_tool_cam = T_cam_tool.inverse();
  for (Eigen::Index i = 0; i < cloud_cam.rows(); ++i) {
    const Eigen::Vector3d q_tool = T_tool_cam * Eigen::Vector3d(cloud_cam.row(i).transpose());
    for (size_t b = 0; b < boxes.size(); ++b)
      if (((T_box_tool[b] * q_tool).cwiseAbs() - boxes[b].half_extents_m).maxCoeff() < 0) return true;
  }
  return false;
}

// The gripper's boxes, the jaws `opening_m` apart, that the camera did not see empty: a box counts when
// the ray through one of its corners or its centre met the object `margin_m` or more in front of that
// point (or left the image). The rest of each box lies where the camera saw past it to something farther
// or saw no object at all.
int UnseenBoxes(const Eigen::Isometry3d& T_cam_tool, const GripperModel& gr, double opening_m, const RgbdImage& image,
                double margin_m) {
  int unseen = 0;
  for (const auto& b : GripperBoxes(gr, opening_m)) {
    bool seen_empty = true;
    for (int k = 0; k < 9 && seen_empty; ++k) {
      const Eigen::Vector3d corner = k == 8 ? Eigen::Vector3d::Zero()
                                            : Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
      const Eigen::Vector3d p_cam = T_cam_tool * (b.T_grasp_box * corner.cwiseProduct(b.half_extents_m));
      const auto px = image.camera.Pixel(p_cam);  // none behind the camera or outside the image
      if (!px) {
        seen_empty = false;
        break;
      }
      if (image.mask.at<uint8_t>(px->y(), px->x()) < 128) continue;  // the ray missed the object
      const uint16_t d = image.depth.at<uint16_t>(px->y(), px->x());
      seen_empty = d > 0 && d * image.depth_scale > p_cam.z() - margin_m;
    }
    unseen += seen_empty ? 0 : 1;
  }
  return unseen;
}

// A placement's quality on the reconstruction: its contacts, whether it is collision-free against
// both clouds with the jaws just open around them, and that opening.
struct Placement {
  Contacts contacts;
  bool free = false;
  double opening_m = 0;
};

// `against_recon`: the reconstruction's points count as obstacles too (for a rotation to adopt); the
// snapped grasp itself is judged against the measured cloud alone, which a poor reconstruction cannot
// put in its way.
Placement Assess(const Eigen::Isometry3d& T_cam_tool, const Eigen::MatrixX3d& recon_cam, const Eigen::MatrixX3d& visible_cam,
                 const GripperModel& gr, const SnapOptions& o, const NormalSource& normals, bool against_recon) {
  Placement p;
  const Eigen::Isometry3d T_tool_cam = T_cam_tool.inverse();
  const ToolSelection region = ClosingRegion(T_tool_cam, recon_cam, gr, o);
  p.contacts = FindContacts(region, ToolNormals(region, recon_cam, T_tool_cam, normals), gr.pad_width_m, o);
  const double opening = p.contacts.observed ? p.contacts.y_right - p.contacts.y_left + 2 * o.orient_clearance_m : gr.stroke_max_m;
  p.opening_m = std::min(opening, gr.stroke_max_m);
  if (opening > gr.stroke_max_m) return p;
  p.free = !Collides(T_cam_tool, visible_cam, gr, opening) && !(against_recon && Collides(T_cam_tool, recon_cam, gr, opening));
  return p;
}

}  // namespace

SnapResult SnapGrasp(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam, const GripperModel& gripper,
                     const SnapOptions& o, const std::optional<Eigen::Vector3d>& viewpoint_cam, const RgbdImage* image) {
  if (cloud_cam.rows() == 0) throw WorkError("snapping: the cloud is empty");
  NormalSource normals;
  normals.viewpoint_cam = viewpoint_cam;
  normals.centroid_cam = cloud_cam.colwise().mean().transpose();
  return Snap(T_cam_grasp, cloud_cam, gripper, o, normals, image);
}

SnapResult SnapGraspMeasuredFirst(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& measured_cam,
                                  const Eigen::MatrixX3d& predicted_cam, const GripperModel& gripper,
                                  const SnapOptions& o, const RgbdImage* image) {
  Eigen::MatrixX3d cloud_cam(predicted_cam.rows() + measured_cam.rows(), 3);
  cloud_cam << predicted_cam, measured_cam;
  if (cloud_cam.rows() == 0) throw WorkError("snapping: the cloud is empty");
  NormalSource normals;
  normals.centroid_cam = cloud_cam.colwise().mean().transpose();
  MeasuredPart measured{&measured_cam, {}};
  measured.normals.viewpoint_cam = Eigen::Vector3d::Zero();  // seen from the camera's origin
  return Snap(T_cam_grasp, cloud_cam, gripper, o, normals, image, &measured);
}

SnapResult SnapGraspOriented(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& recon_cam,
                             const Eigen::MatrixX3d& recon_normals_cam, const Eigen::MatrixX3d& visible_cam,
                             const GripperModel& gr, const SnapOptions& o, bool measured_first,
                             const RgbdImage* image) {
  if (recon_cam.rows() == 0) throw WorkError("snapping: the cloud is empty");
  NormalSource normals;
  normals.normals_cam = &recon_normals_cam;
  // The visible cloud's normals once, turned toward the camera: each of the rotations below snaps
  // again, and estimating them in every closing region made srnet+orient six times slower.
  Eigen::MatrixX3d visible_normals_cam;
  MeasuredPart measured_part{&visible_cam, {}};
  if (measured_first && visible_cam.rows() > 0) {
    visible_normals_cam = EstimateNormals(visible_cam);
    for (Eigen::Index i = 0; i < visible_cam.rows(); ++i)
      if (visible_normals_cam.row(i).dot(visible_cam.row(i)) > 0) visible_normals_cam.row(i) *= -1;
    measured_part.normals.normals_cam = &visible_normals_cam;
  }
  const MeasuredPart* measured = measured_first ? &measured_part : nullptr;
  // Step 1: the plain snap, and how good it already is.
  const SnapResult snapped = Snap(T_cam_grasp, recon_cam, gr, o, normals, nullptr, measured);
  const Placement here = Assess(snapped.T_cam_grasp, recon_cam, visible_cam, gr, o, normals, false);
  SnapResult kept = snapped;
  kept.how = "orient kept";
  kept.antipodal = here.contacts.antipodal;
  if (here.free && here.contacts.Quality() >= o.orient_keep_antipodal) return kept;
  const double score_here = here.free ? here.contacts.Quality() : -1.0;
  // A rotation may not put more of the gripper where only the reconstruction says there is room than
  // the snapped grasp has there: a reconstruction aligned a quarter turn off made room for a jaw inside
  // the box's hidden depth (docs/runtime.md).
  const bool check_seen = o.orient_seen_empty && image;
  const int unseen_here = check_seen ? UnseenBoxes(snapped.T_cam_grasp, gr, here.opening_m, *image, o.edge_probe_m) : 0;

  // Step 2: rotations about the grasp point, each snapped again and assessed.
  const Eigen::Vector3d g_tool = gr.grasp_point_m;
  const std::vector<std::pair<double, double>> tilts{
      {0, 0}, {o.orient_tilt_deg, 0}, {-o.orient_tilt_deg, 0}, {0, o.orient_tilt_deg}, {0, -o.orient_tilt_deg}};
  double best_score = -std::numeric_limits<double>::infinity();
  SnapResult best;
  for (int yi = 0; yi < o.orient_yaw_steps; ++yi) {
    const double yaw_deg = o.orient_yaw_steps == 1 ? 0.0 : -o.orient_yaw_range_deg + 2 * o.orient_yaw_range_deg * yi / (o.orient_yaw_steps - 1);
    for (const auto& [tx, ty] : tilts) {
      if (yaw_deg == 0 && tx == 0 && ty == 0) continue;  // the snapped grasp itself
      const Eigen::Matrix3d dR = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(tx * M_PI / 180, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(ty * M_PI / 180, Eigen::Vector3d::UnitY()))
                                     .toRotationMatrix();
      Eigen::Isometry3d T = snapped.T_cam_grasp;
      const Eigen::Vector3d g_cam = T * g_tool;
      T.linear() = snapped.T_cam_grasp.linear() * dR;
      T.translation() = g_cam - T.linear() * g_tool;
      const SnapResult cand = Snap(T, recon_cam, gr, o, normals, nullptr, measured);
      const double angle = RotationAngle(cand.T_cam_grasp.linear(), snapped.T_cam_grasp.linear());
      const Placement pl = Assess(cand.T_cam_grasp, recon_cam, visible_cam, gr, o, normals, true);
      if (!pl.free || !pl.contacts.observed) continue;
      if (check_seen && UnseenBoxes(cand.T_cam_grasp, gr, pl.opening_m, *image, o.edge_probe_m) > unseen_here) continue;
      const double score = pl.contacts.Quality() - o.orient_change_penalty * angle;
      if (score > best_score) {
        best_score = score;
        best = cand;
        best.antipodal = pl.contacts.antipodal;
        best.width_m = pl.contacts.y_right - pl.contacts.y_left;
        best.rotated_rad = angle;
      }
    }
  }
  // Step 3: adopt a rotation only when it is clearly better than the snapped grasp.
  if (!(best_score >= score_here + o.orient_min_gain)) return kept;
  best.how = "orient";
  best.moved_m = (best.T_cam_grasp * g_tool - T_cam_grasp * g_tool).norm();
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
  Rng rng(seed, {stream::kNaiveProposal});
  const double ox = rng.Uniform(-offset_m, offset_m), oy = rng.Uniform(-offset_m, offset_m);
  Eigen::Isometry3d T_table_grasp = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d z(0, 0, -1), y(minor.x(), minor.y(), 0);
  T_table_grasp.linear() << y.cross(z), y, z;
  T_table_grasp.translation() = Eigen::Vector3d(c.x() + ox, c.y() + oy, height_m);
  return T_cam_table * T_table_grasp;
}

}  // namespace gf
