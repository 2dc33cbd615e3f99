#include "objects/objects.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "core/config_files.h"
#include "core/mesh_topology.h"
#include "core/error.h"
#include "core/random.h"
#include "objects/sdf_mesher.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

struct YcbBox {
  const char* name;
  double x_mm, y_mm, z_mm, mass_g;
};
// Published YCB sizes (Calli et al. 2015), standing upright: x thinnest, z height.
constexpr YcbBox kYcbBoxes[] = {
    {"cracker", 60, 158, 210, 411}, {"sugar", 38, 89, 175, 514},        {"pudding", 35, 110, 89, 187},
    {"gelatin", 28, 85, 73, 97},    {"potted_meat", 50, 97, 82, 370},
};
constexpr double kYcbEdgeRadius = 0.003;

const YcbBox& FindYcb(const std::string& name) {
  for (const auto& b : kYcbBoxes)
    if (name == b.name) return b;
  throw ValueError("unknown YCB box '" + name +
                              "' (cracker, sugar, pudding, gelatin, potted_meat)");
}

void FlipIfInsideOut(TriMesh* mesh) {
  if (mesh->SignedVolume() < 0) mesh->F.col(1).swap(mesh->F.col(2));
}

// Grid coordinates along one axis of a rounded box, before the rounding map: uniform on the flat
// part, and tan-spaced in the edge bands so that the mapped points are evenly spaced in angle.
std::vector<double> AxisCoords(double half, double r, double res) {
  std::vector<double> c;
  const double flat = half - r;
  const int n_flat = std::max(1, static_cast<int>(std::ceil(2 * flat / res)));
  const int n_band = r > 0 ? std::max(3, static_cast<int>(std::ceil(0.25 * M_PI * r / res))) : 0;
  for (int j = n_band; j >= 1; --j) c.push_back(-(flat + r * std::tan(0.25 * M_PI * j / n_band)));
  for (int i = 0; i <= n_flat; ++i) c.push_back(-flat + 2 * flat * i / n_flat);
  for (int j = 1; j <= n_band; ++j) c.push_back(flat + r * std::tan(0.25 * M_PI * j / n_band));
  return c;
}

double SmoothMin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
double SmoothMax(double a, double b, double k) { return -SmoothMin(-a, -b, k); }

// Exact distance to a 2D box of half extents (hx, hy) centred at the origin.
double Box2(double x, double y, double hx, double hy) {
  const double dx = std::abs(x) - hx, dy = std::abs(y) - hy;
  return std::hypot(std::max(dx, 0.0), std::max(dy, 0.0)) + std::min(std::max(dx, dy), 0.0);
}

// Implicit meshes put vertices on the surface only within the bisection tolerance; the object frame
// wants the lowest point exactly on z = 0.
TriMesh RestOnTable(TriMesh mesh) {
  mesh.V.col(2).array() -= mesh.V.col(2).minCoeff();
  return mesh;
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw ValueError(what);
}

}  // namespace

std::vector<std::string> YcbBoxNames() {
  std::vector<std::string> names;
  for (const auto& b : kYcbBoxes) names.push_back(b.name);
  return names;
}

Eigen::Vector3d YcbBoxSize(const std::string& name) {
  const auto& b = FindYcb(name);
  return Eigen::Vector3d(b.x_mm, b.y_mm, b.z_mm) * 1e-3;
}

double YcbBoxMassKg(const std::string& name) { return FindYcb(name).mass_g * 1e-3; }

TriMesh MakeYcbBox(const std::string& name) { return MakeRoundedBox(YcbBoxSize(name), kYcbEdgeRadius); }

TriMesh MakeRoundedBox(const Eigen::Vector3d& size_m, double r, double res) {
  Require((size_m.array() > 0).all() && size_m.allFinite(), "box size must be positive");
  Require(r >= 0 && r < 0.5 * size_m.minCoeff(), "edge radius must be in [0, smallest extent / 2)");
  Require(res > 0, "resolution must be positive");
  const Eigen::Vector3d half = 0.5 * size_m;
  std::array<std::vector<double>, 3> coords;
  for (int a = 0; a < 3; ++a) coords[a] = AxisCoords(half[a], r, res);
  // Vertices are keyed by their grid indices, so faces sharing an edge share its vertices exactly.
  std::unordered_map<uint64_t, int> index;
  std::vector<Eigen::Vector3d> verts;
  std::vector<Eigen::Vector3i> faces;
  auto vertex = [&](const std::array<int, 3>& ijk) {
    const uint64_t key = (uint64_t(ijk[0]) << 42) | (uint64_t(ijk[1]) << 21) | uint64_t(ijk[2]);
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    Eigen::Vector3d p(coords[0][ijk[0]], coords[1][ijk[1]], coords[2][ijk[2]]);
    const Eigen::Vector3d inner = half.array() - r;
    const Eigen::Vector3d c = p.cwiseMax(-inner).cwiseMin(inner);
    const Eigen::Vector3d d = p - c;
    if (r > 0 && d.norm() > 0) p = c + r * d.normalized();
    verts.push_back(p);
    index.emplace(key, static_cast<int>(verts.size()) - 1);
    return static_cast<int>(verts.size()) - 1;
  };
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const int nb = static_cast<int>(coords[b].size()), nc = static_cast<int>(coords[c].size());
    for (int s : {0, 1}) {
      const int ia = s ? static_cast<int>(coords[a].size()) - 1 : 0;
      for (int i = 0; i + 1 < nb; ++i) {
        for (int j = 0; j + 1 < nc; ++j) {
          std::array<int, 4> q;
          const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
          for (int k = 0; k < 4; ++k) {
            std::array<int, 3> ijk;
            ijk[a] = ia;
            ijk[b] = i + di[k];
            ijk[c] = j + dj[k];
            q[k] = vertex(ijk);
          }
          // (b, c) counter-clockwise is outward for the +a face (e_b x e_c = e_a).
          if (s) {
            faces.emplace_back(q[0], q[1], q[2]);
            faces.emplace_back(q[0], q[2], q[3]);
          } else {
            faces.emplace_back(q[0], q[2], q[1]);
            faces.emplace_back(q[0], q[3], q[2]);
          }
        }
      }
    }
  }
  TriMesh mesh;
  mesh.V.resize(verts.size(), 3);
  for (size_t i = 0; i < verts.size(); ++i) mesh.V.row(i) = (verts[i] + Eigen::Vector3d(0, 0, half.z())).transpose();
  mesh.F.resize(faces.size(), 3);
  for (size_t i = 0; i < faces.size(); ++i) mesh.F.row(i) = faces[i].transpose();
  return mesh;
}

TriMesh MakeCylinder(double radius_m, double height_m, double r, double res) {
  Require(radius_m > 0 && height_m > 0, "cylinder radius and height must be positive");
  Require(r >= 0 && r < radius_m && r < 0.5 * height_m, "edge radius must be < radius and < height / 2");
  Require(res > 0, "resolution must be positive");
  // Profile (rho, z) from the bottom centre out, up the side and back in to the top centre; revolved.
  std::vector<Eigen::Vector2d> profile;
  auto line = [&](Eigen::Vector2d a, Eigen::Vector2d b, bool include_end) {
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / res)));
    for (int i = 0; i < n + (include_end ? 1 : 0); ++i) profile.push_back(a + (b - a) * double(i) / n);
  };
  auto arc = [&](Eigen::Vector2d centre, double from, double to) {
    const int n = std::max(4, static_cast<int>(std::ceil(std::abs(to - from) * r / res)));
    for (int i = 0; i < n; ++i) {
      const double t = from + (to - from) * i / n;
      profile.push_back(centre + r * Eigen::Vector2d(std::cos(t), std::sin(t)));
    }
  };
  const double R = radius_m, H = height_m;
  line({0, 0}, {R - r, 0}, false);
  if (r > 0) arc({R - r, r}, -0.5 * M_PI, 0);
  line({R, r}, {R, H - r}, false);
  if (r > 0) arc({R - r, H - r}, 0, 0.5 * M_PI);
  line({R - r, H}, {0, H}, true);
  const int n_theta = std::max(24, static_cast<int>(std::ceil(2 * M_PI * R / res)));
  const int n_ring = static_cast<int>(profile.size()) - 2;  // rings between the two poles
  TriMesh mesh;
  mesh.V.resize(2 + n_ring * n_theta, 3);
  mesh.V.row(0) << 0, 0, 0;
  mesh.V.row(1) << 0, 0, H;
  auto vid = [&](int ring, int t) { return 2 + ring * n_theta + (t % n_theta); };
  for (int k = 0; k < n_ring; ++k) {
    const auto& q = profile[k + 1];
    for (int t = 0; t < n_theta; ++t) {
      const double phi = 2 * M_PI * t / n_theta;
      mesh.V.row(vid(k, t)) << q.x() * std::cos(phi), q.x() * std::sin(phi), q.y();
    }
  }
  std::vector<Eigen::Vector3i> faces;
  for (int t = 0; t < n_theta; ++t) {
    faces.emplace_back(0, vid(0, t + 1), vid(0, t));
    faces.emplace_back(1, vid(n_ring - 1, t), vid(n_ring - 1, t + 1));
    for (int k = 0; k + 1 < n_ring; ++k) {
      faces.emplace_back(vid(k, t), vid(k, t + 1), vid(k + 1, t + 1));
      faces.emplace_back(vid(k, t), vid(k + 1, t + 1), vid(k + 1, t));
    }
  }
  mesh.F.resize(faces.size(), 3);
  for (size_t i = 0; i < faces.size(); ++i) mesh.F.row(i) = faces[i].transpose();
  FlipIfInsideOut(&mesh);
  return mesh;
}

TriMesh MakeMug(const MugParams& m) {
  const double R = m.outer_radius_m, H = m.height_m, w = m.wall_m, b = m.bottom_m, e = m.edge_radius_m;
  Require(R > 0 && H > 0 && w > 0 && b > 0 && w < R && b < H, "mug body sizes must be positive and fit");
  Require(e >= 0 && e < 0.5 * std::min(w, b), "mug edge radius must be < half the wall and bottom");
  Require(m.handle_tube_m > 0 && m.handle_radius_m > m.handle_tube_m, "handle tube must be thinner than the handle");
  Require(m.handle_offset_m >= 0 && m.handle_offset_m < m.handle_radius_m, "handle offset must be in [0, handle radius)");
  Require(m.handle_radius_m * 2 < H, "the handle must fit the body height");
  Require(m.resolution_m > 0, "resolution must be positive");
  const Eigen::Vector3d handle_centre(R + m.handle_offset_m, 0, 0.5 * H);
  const double clip_x = R - 0.5 * w;  // the handle ends inside the wall, never in the cavity
  internal::Sdf sdf = [=](const Eigen::Vector3d& p) {
    const double rho = std::hypot(p.x(), p.y());
    // Revolved 2D profile: bottom plate and wall, rounded by e, filleted where they meet.
    const double plate = Box2(rho, p.z() - 0.5 * b, R - e, 0.5 * b - e) - e;
    const double wall = Box2(rho - (R - 0.5 * w), p.z() - 0.5 * H, 0.5 * w - e, 0.5 * H - e) - e;
    // A hard union: a smooth one would bulge the outer bottom edge where both fields are near zero.
    const double body = std::min(plate, wall);
    const Eigen::Vector3d q = p - handle_centre;
    const double ring = std::hypot(std::hypot(q.x(), q.z()) - m.handle_radius_m, q.y()) - m.handle_tube_m;
    const double handle = std::max(ring, clip_x - p.x());
    return SmoothMin(body, handle, 0.4 * w);
  };
  internal::ImplicitMeshParams params;
  params.inside_point = Eigen::Vector3d(0, 0, 0.5 * b);
  params.bound_radius_m = 1.2 * std::hypot(R + m.handle_offset_m + m.handle_radius_m + m.handle_tube_m, H);
  params.facet_size_m = m.resolution_m;
  params.distance_m = std::min(0.0003, 0.1 * w);
  TriMesh mesh = internal::MeshImplicit(sdf, params);
  if (m.handle_azimuth_deg != 0) {
    Eigen::Isometry3d T_obj_mug = Eigen::Isometry3d::Identity();
    T_obj_mug.linear() = Eigen::AngleAxisd(m.handle_azimuth_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    mesh.Transform(T_obj_mug);
  }
  return RestOnTable(std::move(mesh));
}

TriMesh MakeShoe(const ShoeParams& s) {
  const double L = s.length_m, W = s.width_m, st = s.sole_m, hh = s.heel_height_m, th = s.toe_height_m;
  const double wall = s.wall_m;
  Require(L > W && W > 0 && st > 0 && wall > 0, "shoe sizes must be positive and longer than wide");
  Require(th > st + 2 * wall && hh >= th, "shoe heights must exceed the sole and rise to the heel");
  Require(s.mouth_width_m > 0 && s.mouth_width_m < W - 4 * wall, "mouth must be narrower than the upper");
  Require(s.mouth_length_m > 0 && s.mouth_length_m < 0.6 * L, "mouth must be shorter than 0.6 x length");
  Require(s.resolution_m > 0, "resolution must be positive");
  Require(s.collar_m >= 0, "collar depth must not be negative");
  const double inset = 0.003;  // the upper sits slightly inside the sole's outline
  const double top_round = std::min(0.025, 0.4 * (W * 0.5 - inset));
  const double mouth_cx = -0.5 * L + 2 * wall + inset + 0.5 * s.mouth_length_m;
  const double mouth_z = st + 0.75 * (th - st);
  internal::Sdf sdf = [=](const Eigen::Vector3d& p) {
    // Footprint: a stadium (capsule) of length L and width W.
    auto footprint = [&](double half_w) {
      const double half_len = 0.5 * L - 0.5 * W;
      const double dx = std::max(std::abs(p.x()) - half_len, 0.0);
      return std::hypot(dx, p.y()) - half_w;
    };
    const double sole_round = std::min(0.004, 0.45 * st);
    const double d_sole = footprint(0.5 * W - sole_round);
    const double sole = std::hypot(std::max(d_sole, 0.0), std::max(std::abs(p.z() - 0.5 * st) - (0.5 * st - sole_round), 0.0)) +
                        std::min(std::max(d_sole, std::abs(p.z() - 0.5 * st) - (0.5 * st - sole_round)), 0.0) - sole_round;
    // Upper: the footprint extruded up to a height falling linearly from heel to toe, with a
    // rounded top.
    const double t = std::clamp((p.x() + 0.5 * L) / L, 0.0, 1.0);
    const double top = hh + (th - hh) * t;
    const double du = footprint(0.5 * W - inset) + top_round;
    const double dz = p.z() - top + top_round;
    const double upper_outer = std::max(
        std::hypot(std::max(du, 0.0), std::max(dz, 0.0)) + std::min(std::max(du, dz), 0.0) - top_round,
        0.5 * st - p.z());
    // Round the mouth (from the heel to the mouth's front) the inside stops collar_m below the top:
    // above that only the mouth is open, through the collar's padding.
    const double collar_bottom = std::max(mouth_z, top - s.collar_m);
    const double collar = std::min(p.z() - collar_bottom, mouth_cx + 0.5 * s.mouth_length_m - p.x());
    const double inner = std::max({upper_outer + wall, st - p.z(), s.collar_m > 0 ? collar : -1.0});
    const double mouth_r = std::hypot((p.x() - mouth_cx) / (0.5 * s.mouth_length_m), p.y() / (0.5 * s.mouth_width_m));
    const double mouth = std::max((mouth_r - 1.0) * 0.5 * s.mouth_width_m, mouth_z - p.z());
    const double cavity = SmoothMin(inner, mouth, 0.5 * wall);
    const double upper = SmoothMax(upper_outer, -cavity, 0.4 * wall);
    return SmoothMin(sole, upper, 0.5 * wall);
  };
  internal::ImplicitMeshParams params;
  params.inside_point = Eigen::Vector3d(0, 0, 0.5 * st);
  params.bound_radius_m = 1.2 * std::hypot(0.5 * L, hh);
  params.facet_size_m = s.resolution_m;
  params.distance_m = std::min(0.0004, 0.1 * wall);
  return RestOnTable(internal::MeshImplicit(sdf, params));
}

// ---------------------------------------------------------------- specs

std::map<std::string, double> FamilyDefaults(const std::string& family) {
  if (family == "ycb_box") return {};
  if (family == "box") return {{"size_x_m", 0.05}, {"size_y_m", 0.1}, {"size_z_m", 0.15}, {"edge_radius_m", 0.003}, {"resolution_m", 0.004}};
  if (family == "cylinder")
    return {{"radius_m", 0.033}, {"height_m", 0.12}, {"edge_radius_m", 0.002}, {"resolution_m", 0.004}};
  if (family == "mug") {
    MugParams m;
    return {{"outer_radius_m", m.outer_radius_m}, {"height_m", m.height_m}, {"wall_m", m.wall_m},
            {"bottom_m", m.bottom_m}, {"handle_radius_m", m.handle_radius_m}, {"handle_tube_m", m.handle_tube_m},
            {"handle_offset_m", m.handle_offset_m}, {"handle_azimuth_deg", m.handle_azimuth_deg},
            {"edge_radius_m", m.edge_radius_m},
            {"resolution_m", m.resolution_m}};
  }
  if (family == "shoe") {
    ShoeParams s;
    return {{"length_m", s.length_m}, {"width_m", s.width_m}, {"sole_m", s.sole_m},
            {"heel_height_m", s.heel_height_m}, {"toe_height_m", s.toe_height_m}, {"wall_m", s.wall_m},
            {"mouth_length_m", s.mouth_length_m}, {"mouth_width_m", s.mouth_width_m}, {"collar_m", s.collar_m},
            {"resolution_m", s.resolution_m}};
  }
  throw ValueError("unknown family '" + family + "' (ycb_box, box, cylinder, mug, shoe)");
}

namespace {
std::vector<double> ReadRange(const YAML::Node& node, const std::string& what) {
  std::vector<double> v;
  if (node.IsScalar()) {
    v.push_back(node.as<double>());
  } else if (node.IsSequence()) {
    for (const auto& x : node) v.push_back(x.as<double>());
  } else {
    throw ValueError(what + ": expects a number or [lo, hi]");
  }
  if (v.empty() || v.size() > 2) throw ValueError(what + ": expects a number or [lo, hi]");
  for (double x : v)
    if (!std::isfinite(x)) throw ValueError(what + ": not a finite number");
  if (v.size() == 2 && v[1] < v[0]) throw ValueError(what + ": range [lo, hi] with hi < lo");
  return v;
}

double Draw(const std::vector<double>& range, uint64_t seed, const std::string& object, int index,
            const std::string& key) {
  if (range.size() == 1 || range[0] == range[1]) return range[0];
  Rng rng(seed, {HashString(object), static_cast<uint64_t>(index), HashString(key)});
  return rng.Uniform(range[0], range[1]);
}
}  // namespace

std::vector<ObjectSpec> LoadObjectSpecs(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "no such object spec file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("malformed YAML: ") + e.what());
  }
  if (!root.IsSequence() || root.size() == 0)
    throw InputError(file, "expects a non-empty list of objects {name, family, ...}");
  std::vector<ObjectSpec> specs;
  std::set<std::string> names;
  try {
    for (size_t i = 0; i < root.size(); ++i) {
      const YAML::Node& n = root[i];
      const std::string where = "object " + std::to_string(i);
      if (!n.IsMap()) throw ValueError(where + ": expects a map");
      for (const auto& kv : n) {
        const auto key = kv.first.as<std::string>();
        static const std::set<std::string> known = {"name", "family", "category", "parameters", "mass_kg", "count"};
        if (!known.count(key)) throw ValueError(where + ": unknown key '" + key + "'");
      }
      ObjectSpec s;
      if (!n["name"] || !n["family"]) throw ValueError(where + ": needs name and family");
      s.name = n["name"].as<std::string>();
      s.family = n["family"].as<std::string>();
      const auto defaults = FamilyDefaults(s.family);
      if (s.name.empty() || s.name.find_first_of("/\\ ") != std::string::npos)
        throw ValueError(where + ": name must be a non-empty file stem");
      if (!names.insert(s.name).second) throw ValueError(where + ": duplicate name " + s.name);
      if (s.family == "ycb_box") FindYcb(s.name);
      s.category = n["category"] ? n["category"].as<std::string>() : s.family;
      if (n["count"]) s.count = n["count"].as<int>();
      if (s.count < 1 || s.count > 10000) throw ValueError(s.name + ": count must be in [1, 10000]");
      if (n["mass_kg"]) {
        s.mass_kg = ReadRange(n["mass_kg"], s.name + ": mass_kg");
        if (s.mass_kg[0] <= 0) throw ValueError(s.name + ": mass_kg must be positive");
      } else if (s.family != "ycb_box") {
        throw ValueError(s.name + ": needs mass_kg");
      }
      if (n["parameters"]) {
        if (!n["parameters"].IsMap()) throw ValueError(s.name + ": parameters must be a map");
        for (const auto& kv : n["parameters"]) {
          const auto key = kv.first.as<std::string>();
          if (!defaults.count(key))
            throw ValueError(s.name + ": family " + s.family + " has no parameter '" + key + "'");
          s.parameters[key] = ReadRange(kv.second, s.name + ": " + key);
        }
      }
      specs.push_back(std::move(s));
    }
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("bad value: ") + e.what());
  } catch (const ValueError& e) {
    throw InputError(file, e.what());
  }
  return specs;
}

fs::path FindObjectSpecFile(const std::string& name_or_path) { return FindConfigFile("objects", name_or_path, "object spec"); }

GeneratedObject MakeObject(const ObjectSpec& spec, uint64_t seed, int index) {
  GeneratedObject o;
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "_%03d", index);
  o.name = spec.count > 1 ? spec.name + suffix : spec.name;
  o.family = spec.family;
  o.category = spec.category.empty() ? spec.family : spec.category;
  auto p = FamilyDefaults(spec.family);
  for (const auto& [key, range] : spec.parameters) p[key] = Draw(range, seed, spec.name, index, key);
  o.parameters = p;
  if (spec.family == "ycb_box") {
    o.mesh = MakeYcbBox(spec.name);
    o.mass_kg = spec.mass_kg.empty() ? YcbBoxMassKg(spec.name) : Draw(spec.mass_kg, seed, spec.name, index, "mass_kg");
  } else {
    if (spec.mass_kg.empty()) throw ValueError(spec.name + ": needs mass_kg");
    o.mass_kg = Draw(spec.mass_kg, seed, spec.name, index, "mass_kg");
    if (spec.family == "box") {
      o.mesh = MakeRoundedBox({p["size_x_m"], p["size_y_m"], p["size_z_m"]}, p["edge_radius_m"], p["resolution_m"]);
    } else if (spec.family == "cylinder") {
      o.mesh = MakeCylinder(p["radius_m"], p["height_m"], p["edge_radius_m"], p["resolution_m"]);
    } else if (spec.family == "mug") {
      MugParams m;
      m.outer_radius_m = p["outer_radius_m"];
      m.height_m = p["height_m"];
      m.wall_m = p["wall_m"];
      m.bottom_m = p["bottom_m"];
      m.handle_radius_m = p["handle_radius_m"];
      m.handle_tube_m = p["handle_tube_m"];
      m.handle_offset_m = p["handle_offset_m"];
      m.handle_azimuth_deg = p["handle_azimuth_deg"];
      m.edge_radius_m = p["edge_radius_m"];
      m.resolution_m = p["resolution_m"];
      o.mesh = MakeMug(m);
    } else if (spec.family == "shoe") {
      ShoeParams s;
      s.length_m = p["length_m"];
      s.width_m = p["width_m"];
      s.sole_m = p["sole_m"];
      s.heel_height_m = p["heel_height_m"];
      s.toe_height_m = p["toe_height_m"];
      s.wall_m = p["wall_m"];
      s.mouth_length_m = p["mouth_length_m"];
      s.mouth_width_m = p["mouth_width_m"];
      s.collar_m = p["collar_m"];
      s.resolution_m = p["resolution_m"];
      o.mesh = MakeShoe(s);
    }
  }
  const auto box = o.mesh.Bounds();
  o.size_m = box.sizes();
  o.volume_m3 = o.mesh.SignedVolume();
  return o;
}

MeshCheck CheckMesh(const TriMesh& mesh) {
  MeshCheck c;
  const EdgeTopology e = CountEdges(mesh);
  c.boundary_edges = e.boundary_edges;
  c.non_manifold_edges = e.non_manifold_edges;
  c.closed = e.closed();
  c.oriented = e.oriented();
  c.components = CountComponents(mesh);
  c.volume_m3 = mesh.SignedVolume();
  return c;
}

}  // namespace gf
