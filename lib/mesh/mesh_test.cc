#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>

#include "core/error.h"
#include "core/random.h"

namespace gf {
namespace {

double Mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }

// A cloud on the sides and top of a box standing on z = 0 (the underside unseen), with noise.
OrientedCloud BoxCloud(const Eigen::Vector3d& size, double spacing, double noise, uint64_t seed) {
  std::vector<Eigen::Vector3d> p, n;
  Rng rng(seed);
  const Eigen::Vector3d h = size / 2;
  auto face = [&](int axis, double sign) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    const double lo_a = -h[a], hi_a = h[a];
    const double lo_b = b == 2 ? 0.0 : -h[b], hi_b = b == 2 ? size.z() : h[b];
    const double lo_a2 = a == 2 ? 0.0 : lo_a, hi_a2 = a == 2 ? size.z() : hi_a;
    for (double u = lo_a2; u <= hi_a2; u += spacing)
      for (double v = lo_b; v <= hi_b; v += spacing) {
        Eigen::Vector3d x;
        x[axis] = axis == 2 ? (sign > 0 ? size.z() : 0.0) : sign * h[axis];
        x[a] = u;
        x[b] = v;
        Eigen::Vector3d nn = Eigen::Vector3d::Zero();
        nn[axis] = sign;
        x += nn * rng.Normal(0, noise);
        p.push_back(x);
        n.push_back(nn);
      }
  };
  face(0, 1), face(0, -1), face(1, 1), face(1, -1), face(2, 1);
  OrientedCloud c;
  c.points.resize(static_cast<Eigen::Index>(p.size()), 3);
  c.normals.resize(static_cast<Eigen::Index>(p.size()), 3);
  for (size_t i = 0; i < p.size(); ++i) {
    c.points.row(static_cast<Eigen::Index>(i)) = p[i].transpose();
    c.normals.row(static_cast<Eigen::Index>(i)) = n[i].transpose();
  }
  return c;
}

// A cup: outer wall, rim, inner wall and inner floor (a cavity open at the top), underside unseen.
OrientedCloud CupCloud(double r_out, double wall, double height, double floor, double spacing) {
  std::vector<Eigen::Vector3d> p, n;
  const double r_in = r_out - wall;
  for (double a = 0; a < 2 * M_PI; a += spacing / r_out) {
    const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
    for (double z = 0; z <= height; z += spacing) {
      p.push_back(radial * r_out + Eigen::Vector3d(0, 0, z));
      n.push_back(radial);
      if (z >= floor) {
        p.push_back(radial * r_in + Eigen::Vector3d(0, 0, z));
        n.push_back(-radial);
      }
    }
    for (double r = r_in; r <= r_out; r += spacing) {
      p.push_back(radial * r + Eigen::Vector3d(0, 0, height));
      n.push_back(Eigen::Vector3d::UnitZ());
    }
  }
  for (double x = -r_in; x <= r_in; x += spacing)
    for (double y = -r_in; y <= r_in; y += spacing)
      if (x * x + y * y < r_in * r_in) {
        p.push_back({x, y, floor});
        n.push_back(Eigen::Vector3d::UnitZ());
      }
  OrientedCloud c;
  c.points.resize(static_cast<Eigen::Index>(p.size()), 3);
  c.normals.resize(static_cast<Eigen::Index>(p.size()), 3);
  for (size_t i = 0; i < p.size(); ++i) {
    c.points.row(static_cast<Eigen::Index>(i)) = p[i].transpose();
    c.normals.row(static_cast<Eigen::Index>(i)) = n[i].transpose();
  }
  return c;
}

TriMesh UnitCube(bool soup, bool open) {
  TriMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  if (open) m.F.conservativeResize(10, 3);
  if (soup) {
    TriMesh s;
    s.V.resize(3 * m.F.rows(), 3);
    s.F.resize(m.F.rows(), 3);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        s.V.row(3 * f + k) = m.V.row(m.F(f, k));
        s.F(f, k) = static_cast<int>(3 * f + k);
      }
    return s;
  }
  return m;
}

TEST(MeshOptions, DefaultsAreValid) { EXPECT_EQ(MeshOptions{}.Check(), ""); }

TEST(MeshOptions, RejectsBadValues) {
  MeshOptions o;
  o.voxel_m = 0;
  EXPECT_NE(o.Check(), "");
  o = {};
  o.faces = 5;
  EXPECT_NE(o.Check(), "");
}

TEST(Mesh, BoxCloudGivesWatertightAccurateModel) {
  const Eigen::Vector3d size(0.06, 0.09, 0.12);
  const OrientedCloud c = BoxCloud(size, 0.0015, 0.0003, 7);
  MeshOptions o;
  o.mass_kg = 0.5;
  const MeshResult r = BuildMesh(c, o, 2);
  EXPECT_TRUE(r.topology.watertight());
  EXPECT_TRUE(r.topology.manifold);
  EXPECT_EQ(r.topology.components, 1u);
  EXPECT_FALSE(r.alpha_wrapped);
  const double volume = size.prod();
  EXPECT_NEAR(r.mass.volume_m3, volume, 0.03 * volume);
  EXPECT_LT((r.mass.center_of_mass - Eigen::Vector3d(0, 0, size.z() / 2)).norm(), 0.002);
  EXPECT_NEAR(r.mass.mass_kg, 0.5, 1e-9);
  EXPECT_NEAR(r.bounds.min().z(), 0.0, 1e-4);  // stands on its flat base
  // Chamfer against the true box sides and top.
  const std::vector<double> d = DistancesToMesh(r.mesh, c.points, 2);
  EXPECT_LT(Mean(d), 0.0015);
  const auto json = MeshResultToJson(r);
  EXPECT_TRUE(json["watertight"].get<bool>());
  EXPECT_EQ(json["inertia"].size(), 3u);
}

TEST(Mesh, CupKeepsItsCavity) {
  const double r_out = 0.04, wall = 0.005, height = 0.09, floor = 0.008;
  const OrientedCloud c = CupCloud(r_out, wall, height, floor, 0.0015);
  const MeshResult r = BuildMesh(c, {}, 2);
  EXPECT_TRUE(r.topology.watertight());
  const double r_in = r_out - wall;
  const double volume = M_PI * (r_out * r_out * height - r_in * r_in * (height - floor));
  EXPECT_NEAR(r.mass.volume_m3, volume, 0.06 * volume);
  const std::vector<double> d = DistancesToMesh(r.mesh, c.points, 2);
  EXPECT_LT(Mean(d), 0.0015);
}

TEST(Mesh, DecimationKeepsWatertightnessAndShape) {
  const Eigen::Vector3d size(0.05, 0.05, 0.08);
  const OrientedCloud c = BoxCloud(size, 0.0015, 0.0002, 3);
  MeshOptions o;
  o.faces = 2000;
  const MeshResult r = BuildMesh(c, o, 2);
  EXPECT_FALSE(r.decimation_reverted);
  EXPECT_LE(r.mesh.num_faces(), 2200);
  EXPECT_TRUE(r.topology.watertight());
  EXPECT_NEAR(r.mass.volume_m3, size.prod(), 0.03 * size.prod());
}

TEST(Mesh, TooFewPointsIsAnInputErrorNamingTheSource) {
  OrientedCloud c;
  c.points = Eigen::MatrixX3d::Random(10, 3);
  c.normals = Eigen::MatrixX3d::Random(10, 3);
  try {
    BuildMesh(c, {}, 1, {}, "tiny.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tiny.ply"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("too few points"), std::string::npos);
  }
}

TEST(MeshTopology, SoupIsMergedAndOpenMeshIsRepaired) {
  EXPECT_TRUE(CheckMeshTopology(UnitCube(false, false)).watertight());
  // A triangle soup is not closed as given; repair merges it.
  TriMesh soup = UnitCube(true, false);
  EXPECT_FALSE(CheckMeshTopology(soup).closed);
  RepairMesh(&soup, 0.05, 0.01);
  EXPECT_TRUE(CheckMeshTopology(soup).watertight());
  EXPECT_EQ(soup.num_vertices(), 8);
  TriMesh open = UnitCube(true, true);
  EXPECT_FALSE(CheckMeshTopology(open).closed);
  const RepairReport rep = RepairMesh(&open, 0.05, 0.01);
  EXPECT_EQ(rep.holes_filled, 1u);
  EXPECT_TRUE(CheckMeshTopology(open).watertight());
  EXPECT_NEAR(open.SignedVolume(), 1.0, 1e-9);
}

TEST(DistancesToMesh, AnalyticCube) {
  Eigen::MatrixX3d p(3, 3);
  p << 0.5, 0.5, 0.5, 2, 0.5, 0.5, 0.5, 0.5, -0.25;
  const auto d = DistancesToMesh(UnitCube(false, false), p, 1);
  EXPECT_NEAR(d[0], 0.5, 1e-12);
  EXPECT_NEAR(d[1], 1.0, 1e-12);
  EXPECT_NEAR(d[2], 0.25, 1e-12);
}

TEST(SampleSurface, UniformByArea) {
  Eigen::MatrixX3d p, n;
  SampleSurface(UnitCube(false, false), 6000, 1, &p, &n);
  const int top = static_cast<int>((p.col(2).array() > 0.999).count());
  EXPECT_NEAR(top, 1000, 120);
  EXPECT_NEAR(n.rowwise().norm().minCoeff(), 1.0, 1e-9);
}

}  // namespace
}  // namespace gf
