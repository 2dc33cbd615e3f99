#include "objects/objects.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "core/config_files.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace gf {
namespace {

void ExpectWatertight(const TriMesh& mesh, const std::string& what) {
  const MeshCheck c = CheckMesh(mesh);
  EXPECT_TRUE(c.closed) << what << ": " << c.boundary_edges << " boundary, " << c.non_manifold_edges
                        << " non-manifold edges";
  EXPECT_TRUE(c.oriented) << what;
  EXPECT_EQ(c.components, 1u) << what;
  EXPECT_GT(c.volume_m3, 0) << what;
  EXPECT_GE(mesh.num_faces(), 1000) << what;
  EXPECT_LE(mesh.num_faces(), 60000) << what;
  const auto box = mesh.Bounds();
  EXPECT_NEAR(box.min().z(), 0.0, 1e-6) << what << " rests on z = 0";
  EXPECT_LT(std::abs(box.center().y()), 0.002) << what << " centred on the z axis";
}

// The volume of a closed mesh measured independently of TriMesh::SignedVolume: an n x n grid of
// vertical rays through the bounding box (offset by an irrational fraction of a cell, so no ray meets
// an edge), each crossing adding +z where the surface faces up and -z where it faces down.
double RayColumnVolume(const TriMesh& mesh, int n) {
  const auto box = mesh.Bounds();
  const double dx = box.sizes().x() / n, dy = box.sizes().y() / n;
  double sum = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertex(mesh.F(f, 0)), b = mesh.vertex(mesh.F(f, 1)), c = mesh.vertex(mesh.F(f, 2));
    const double area2 = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (area2 == 0) continue;  // vertical: no ray crosses it
    const double lo_x = std::min({a.x(), b.x(), c.x()}), hi_x = std::max({a.x(), b.x(), c.x()});
    const double lo_y = std::min({a.y(), b.y(), c.y()}), hi_y = std::max({a.y(), b.y(), c.y()});
    const double off = 0.5 * (std::sqrt(5.0) - 1);
    for (int i = int(std::floor((lo_x - box.min().x()) / dx - off)); (i + off) * dx + box.min().x() <= hi_x; ++i) {
      const double x = box.min().x() + (i + off) * dx;
      if (x < lo_x) continue;
      for (int j = int(std::floor((lo_y - box.min().y()) / dy - off)); (j + off) * dy + box.min().y() <= hi_y; ++j) {
        const double y = box.min().y() + (j + off) * dy;
        if (y < lo_y) continue;
        // Barycentric coordinates of (x, y) in the triangle's xy projection.
        const double u = ((b.x() - x) * (c.y() - y) - (c.x() - x) * (b.y() - y)) / area2;
        const double v = ((c.x() - x) * (a.y() - y) - (a.x() - x) * (c.y() - y)) / area2;
        const double w = 1 - u - v;
        if (u < 0 || v < 0 || w < 0) continue;
        const double z = u * a.z() + v * b.z() + w * c.z();
        sum += (area2 > 0 ? z : -z);  // counter-clockwise seen from +z: faces up
      }
    }
  }
  return sum * dx * dy;
}

TEST(Objects, YcbBoxesAreWatertightWithPublishedSizes) {
  // Published YCB sizes and masses (Calli et al. 2015), standing upright: x thinnest, z height. Written
  // here, not read from the library's table, so a wrong entry there fails.
  const std::map<std::string, std::pair<Eigen::Vector3d, double>> published = {
      {"cracker", {{0.060, 0.158, 0.210}, 0.411}}, {"sugar", {{0.038, 0.089, 0.175}, 0.514}},
      {"pudding", {{0.035, 0.110, 0.089}, 0.187}}, {"gelatin", {{0.028, 0.085, 0.073}, 0.097}},
      {"potted_meat", {{0.050, 0.097, 0.082}, 0.370}}};
  ASSERT_EQ(YcbBoxNames().size(), published.size());
  for (const auto& name : YcbBoxNames()) {
    ASSERT_EQ(published.count(name), 1u) << name;
    const TriMesh mesh = MakeYcbBox(name);
    ExpectWatertight(mesh, name);
    const Eigen::Vector3d size = published.at(name).first;
    EXPECT_TRUE(YcbBoxSize(name).isApprox(size, 1e-12)) << name << ": " << YcbBoxSize(name).transpose();
    EXPECT_NEAR(YcbBoxMassKg(name), published.at(name).second, 1e-12) << name;
    EXPECT_TRUE(mesh.Bounds().sizes().isApprox(size, 1e-9)) << name << ": " << mesh.Bounds().sizes().transpose();
    EXPECT_LT(std::abs(mesh.Bounds().center().x()), 1e-9);
    // A box with 3 mm rounded edges: volume of the box less the edge and corner material.
    const double r = 0.003;
    const double a = size.x(), b = size.y(), c = size.z();
    const double expected = a * b * c - (4 - M_PI) * r * r * (a + b + c - 6 * r) - (8 - 4.0 / 3 * M_PI) * r * r * r;
    EXPECT_NEAR(mesh.SignedVolume(), expected, 0.003 * expected) << name;
  }
  EXPECT_THROW(MakeYcbBox("banana"), ValueError);
}

// configs/objects/ycb_masses.yaml (datasets/ycb-real's masses, by YCB's folder names) agrees with the
// procedural boxes' published masses: one dataset, one mass, whichever route made the object.
TEST(Objects, YcbMassesConfigAgreesWithTheBoxes) {
  const YAML::Node masses = YAML::LoadFile(ConfigFilePath("objects", "ycb_masses").string());
  const std::map<std::string, std::string> folder = {{"cracker", "003_cracker_box"},
                                                     {"sugar", "004_sugar_box"},
                                                     {"pudding", "008_pudding_box"},
                                                     {"gelatin", "009_gelatin_box"},
                                                     {"potted_meat", "010_potted_meat_can"}};
  for (const auto& name : YcbBoxNames()) {
    ASSERT_TRUE(masses[folder.at(name)]) << folder.at(name);
    EXPECT_NEAR(masses[folder.at(name)].as<double>(), YcbBoxMassKg(name), 1e-12) << name;
  }
  for (const auto& kv : masses) {
    const double kg = kv.second.as<double>();
    EXPECT_TRUE(kg > 0.001 && kg < 5) << kv.first.as<std::string>() << ": " << kg << " kg";
  }
}

TEST(Objects, CylinderIsWatertight) {
  const TriMesh can = MakeCylinder(0.033, 0.12, 0.002);
  ExpectWatertight(can, "can");
  EXPECT_NEAR(can.Bounds().sizes().x(), 0.066, 1e-4);
  EXPECT_NEAR(can.Bounds().sizes().z(), 0.12, 1e-9);
  EXPECT_NEAR(can.SignedVolume(), M_PI * 0.033 * 0.033 * 0.12, 0.02 * M_PI * 0.033 * 0.033 * 0.12);
}

TEST(Objects, DefaultMugIsWatertightWiderThanTheGripperWithACavity) {
  const auto t0 = std::chrono::steady_clock::now();
  const TriMesh mug = MakeMug();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ExpectWatertight(mug, "mug");
  const Eigen::Vector3d size = mug.Bounds().sizes();
  EXPECT_NEAR(size.y(), 0.090, 0.001) << "body diameter";
  EXPECT_GT(size.x(), 0.125) << "handle sticks out along +x";
  EXPECT_NEAR(size.z(), 0.100, 0.0005);
  // Much less volume than a solid cylinder: the cavity is hollow.
  const double solid = M_PI * 0.045 * 0.045 * 0.1;
  EXPECT_LT(mug.SignedVolume(), 0.45 * solid);
  EXPECT_GT(mug.SignedVolume(), 0.2 * solid);
  std::printf("mug: %ld faces, %.2f s, volume %.1f cm^3\n", long(mug.num_faces()), s, mug.SignedVolume() * 1e6);
}

TEST(Objects, ShoeIsWatertightAndOpen) {
  const TriMesh shoe = MakeShoe();
  ExpectWatertight(shoe, "shoe");
  const Eigen::Vector3d size = shoe.Bounds().sizes();
  EXPECT_NEAR(size.x(), 0.26, 0.002);
  EXPECT_NEAR(size.y(), 0.095, 0.002);
  EXPECT_GT(size.z(), 0.10);  // the heel collar, lowered by the rounded top and the mouth
  EXPECT_LE(size.z(), 0.12 + 1e-4);
  std::printf("shoe: %ld faces, volume %.1f cm^3\n", long(shoe.num_faces()), shoe.SignedVolume() * 1e6);
}

TEST(Objects, SpecFilesGiveWatertightObjectsVariedBySeed) {
  const auto specs = LoadObjectSpecs(FindObjectSpecFile("families"));
  ASSERT_EQ(specs.size(), 4u);
  for (const auto& spec : specs) {
    const GeneratedObject a = MakeObject(spec, 1, 0), b = MakeObject(spec, 1, 0);
    const GeneratedObject c = MakeObject(spec, 2, 0), d = MakeObject(spec, 1, 1);
    EXPECT_EQ(a.name, spec.name + "_000");
    EXPECT_EQ(d.name, spec.name + "_001");
    EXPECT_TRUE(a.mesh.V.isApprox(b.mesh.V)) << spec.name << ": same seed, same mesh";
    EXPECT_NE(a.parameters, c.parameters) << spec.name << ": another seed, other parameters";
    EXPECT_NE(a.parameters, d.parameters) << spec.name << ": another instance, other parameters";
    for (const auto* o : {&a, &c, &d}) {
      ExpectWatertight(o->mesh, o->name);
      EXPECT_GT(o->mass_kg, 0);
      EXPECT_EQ(o->category, spec.category);
      // volume_m3 against the ray-column quadrature on 200 x 200 rays (relative differences measured over
      // these 12 objects: 2.7e-5 .. 4.4e-3, the largest on a shoe; allowed 1e-2, about 2x that).
      const double v = RayColumnVolume(o->mesh, 200);
      EXPECT_NEAR(o->volume_m3, v, 1e-2 * v) << o->name;
    }
  }
  const auto ycb = LoadObjectSpecs(FindObjectSpecFile("ycb_boxes"));
  ASSERT_EQ(ycb.size(), 5u);
  const GeneratedObject sugar = MakeObject(ycb[1], 0);
  EXPECT_EQ(sugar.name, "sugar");
  EXPECT_NEAR(sugar.mass_kg, 0.514, 1e-12);
  EXPECT_TRUE(sugar.size_m.isApprox(Eigen::Vector3d(0.038, 0.089, 0.175), 1e-9));
}

TEST(Objects, BadSpecFilesNameTheFileAndTheReason) {
  const std::string dir = ::testing::TempDir();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"- {name: a, family: box, mass_kg: 0.1, colour: red}\n", "unknown key 'colour'"},
      {"- {name: a, family: blob, mass_kg: 0.1}\n", "unknown family"},
      {"- {name: a, family: box, mass_kg: 0.1, parameters: {size_q_m: 1}}\n", "no parameter 'size_q_m'"},
      {"- {name: a, family: box, mass_kg: 0.1, parameters: {size_x_m: [0.2, 0.1]}}\n", "hi < lo"},
      {"- {name: a, family: box}\n", "needs mass_kg"},
      {"- {name: banana, family: ycb_box}\n", "unknown YCB box"},
      {"name: a\n", "list of objects"},
      {"- {name: a, family: box, mass_kg: [0.1, \n", "malformed YAML"},
  };
  int i = 0;
  for (const auto& [text, reason] : cases) {
    const std::string file = dir + "/spec" + std::to_string(i++) + ".yaml";
    std::ofstream(file) << text;
    try {
      LoadObjectSpecs(file);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(LoadObjectSpecs(dir + "/none.yaml"), InputError);
}

TEST(Objects, MeshCheckFindsHolesAndFlips) {
  TriMesh box = MakeRoundedBox({0.05, 0.05, 0.05}, 0.0, 0.02);
  EXPECT_TRUE(CheckMesh(box).oriented);
  TriMesh flipped = box;
  std::swap(flipped.F(0, 1), flipped.F(0, 2));
  EXPECT_TRUE(CheckMesh(flipped).closed);
  EXPECT_FALSE(CheckMesh(flipped).oriented);
  TriMesh open = box;
  open.F.conservativeResize(open.F.rows() - 1, 3);
  EXPECT_FALSE(CheckMesh(open).closed);
  EXPECT_EQ(CheckMesh(open).boundary_edges, 3u);
}

TEST(Objects, CommandWritesMeshesAndJson) {
  const std::string out = (testing::TempDir("objects_cli") / "out").string();
  ASSERT_EQ(testing::RunGraspforge("objects --quiet --out " + out).code, 0);
  for (const auto& name : YcbBoxNames()) {
    std::ifstream j(out + "/" + name + ".json");
    EXPECT_TRUE(j.good()) << name;
    const TriMesh mesh = LoadMesh(out + "/" + name + ".ply");
    ExpectWatertight(mesh, name + ".ply");
    EXPECT_TRUE(mesh.Bounds().sizes().isApprox(YcbBoxSize(name), 1e-6));
  }
  EXPECT_EQ(testing::RunGraspforge("objects --quiet --spec /nonexistent.yaml --out " + out + "2").code, 3);
}

}  // namespace
}  // namespace gf
