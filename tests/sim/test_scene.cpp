// Scenes: sampling is reproducible and physically sensible, files round-trip, bad input is named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>

#include "pivot/sim/scene.hpp"

namespace pivot::sim {
namespace {

std::string tmp_path(const std::string& name) {
  return std::string(PIVOT_TEST_SCRATCH_DIR) + "/" + name;
}

// Corners of an object's box in S.
std::vector<Eigen::Vector3d> corners_S(const Scene& s, const SceneObject& o) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Isometry3d X_SO = s.shelf.X_WS().inverse() * o.X_WO;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1 ? 0.5 : -0.5) * o.dimensions.x(),
                            (i & 2 ? 0.5 : -0.5) * o.dimensions.y(),
                            (i & 4 ? 0.5 : -0.5) * o.dimensions.z());
    out.push_back(X_SO * c);
  }
  return out;
}

TEST(Scene, SamplingIsReproducible) {
  Scene a, b, c;
  ASSERT_TRUE(sample_scene(7, {}, a).is_ok());
  ASSERT_TRUE(sample_scene(7, {}, b).is_ok());
  ASSERT_TRUE(sample_scene(8, {}, c).is_ok());
  EXPECT_EQ(scene_to_json(a), scene_to_json(b));
  EXPECT_NE(scene_to_json(a), scene_to_json(c));
}

// Over many seeds: every object rests on the floor, inside the shelf, and near a wall when asked.
TEST(Scene, SampledObjectsRestInsideTheShelf) {
  int near_wall = 0, corner = 0;
  for (std::uint64_t seed = 0; seed < 300; ++seed) {
    SamplerOptions opt;
    opt.placements = {seed % 3 == 0   ? Placement::kMiddle
                      : seed % 3 == 1 ? Placement::kNearWall
                                      : Placement::kCorner};
    Scene s;
    const Status st = sample_scene(seed, opt, s);
    ASSERT_TRUE(st.is_ok()) << "seed " << seed << ": " << st.message();
    ASSERT_EQ(s.objects.size(), 1u);
    const SceneObject& o = s.objects[0];
    const auto cs = corners_S(s, o);
    double zmin = 1e9, xmin = 1e9, xmax = -1e9, ymax = -1e9, ymin = 1e9;
    for (const auto& c : cs) {
      zmin = std::min(zmin, c.z()), xmin = std::min(xmin, c.x()), xmax = std::max(xmax, c.x());
      ymin = std::min(ymin, c.y()), ymax = std::max(ymax, c.y());
    }
    EXPECT_NEAR(zmin, 0.0, 1e-9) << "seed " << seed;  // resting on the floor's top
    const double L = s.shelf.inner_length, D = s.shelf.depth;
    EXPECT_GE(xmin, -L / 2 - 1e-9);
    EXPECT_LE(xmax, L / 2 + 1e-9);
    EXPECT_GE(ymin, -1e-9);
    EXPECT_LE(ymax, D + 1e-9);
    const double to_side = std::min(xmin + L / 2, L / 2 - xmax);
    const double to_back = s.shelf.variant == ShelfVariant::kNoBackWall ? 1e9 : D - ymax;
    const double mid = s.shelf.variant == ShelfVariant::kMiddleWall
                           ? std::min(std::abs(xmin), std::abs(xmax)) - s.shelf.wall_thickness / 2
                           : 1e9;
    const double nearest = std::min({to_side, to_back, mid});
    if (seed % 3 == 1) near_wall += nearest < 0.011;
    if (seed % 3 == 2)
      corner += (std::min(to_side, mid) < 0.011 &&
                 (to_back < 0.011 || s.shelf.variant == ShelfVariant::kNoBackWall));
    if (seed % 3 == 0) {
      EXPECT_GT(nearest, 0.029) << "middle placement touches a wall, seed " << seed;
    }
    EXPECT_EQ(s.cameras.size(), 3u);
    EXPECT_GE(o.scale.minCoeff(), 0.6);
    EXPECT_LE(o.scale.maxCoeff(), 1.3);
  }
  EXPECT_EQ(near_wall, 100);
  EXPECT_EQ(corner, 100);
}

TEST(Scene, FileRoundTrip) {
  Scene s;
  ASSERT_TRUE(sample_scene(3, {}, s).is_ok());
  const std::string path = tmp_path("scene_roundtrip.json");
  ASSERT_TRUE(save_scene(s, path).is_ok());
  Scene t;
  const Status st = load_scene(path, t);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_EQ(t.seed, s.seed);
  EXPECT_EQ(t.shelf.variant, s.shelf.variant);
  EXPECT_DOUBLE_EQ(t.shelf.depth, s.shelf.depth);
  EXPECT_NEAR(t.shelf.yaw, s.shelf.yaw, 1e-15);
  ASSERT_EQ(t.objects.size(), 1u);
  EXPECT_TRUE(t.objects[0].X_WO.isApprox(s.objects[0].X_WO, 1e-12));
  EXPECT_EQ(t.objects[0].dimensions, s.objects[0].dimensions);
  ASSERT_EQ(t.cameras.size(), 3u);
  EXPECT_TRUE(t.cameras[2].X_WCam.isApprox(s.cameras[2].X_WCam, 1e-12));
  EXPECT_EQ(t.robot.q, s.robot.q);
}

// Each bad field gets a message naming it.
void expect_bad(const std::function<void(nlohmann::json&)>& edit, const std::string& phrase) {
  Scene s;
  ASSERT_TRUE(sample_scene(5, {}, s).is_ok());
  nlohmann::json j = nlohmann::json::parse(scene_to_json(s));
  edit(j);
  Scene out;
  const Status st = scene_from_json(j.dump(), out);
  ASSERT_FALSE(st.is_ok()) << "accepted: " << phrase;
  EXPECT_NE(st.message().find(phrase), std::string::npos) << st.message();
}

TEST(Scene, BadFilesNameTheField) {
  using nlohmann::json;
  expect_bad([](json& j) { j["shelf"]["depth"] = -0.19; },
             "shelf.depth must be positive, got -0.19");
  expect_bad([](json& j) { j["objects"][0]["name"] = "banana"; },
             "objects[0].name: unknown object \"banana\"");
  expect_bad([](json& j) { j["objects"][0]["mass"] = "heavy"; },
             "objects[0].mass must be a number");
  expect_bad([](json& j) { j["objects"][0]["dimensions"][1] = 0.0; },
             "objects[0].dimensions[1] must be positive");
  expect_bad([](json& j) { j["shelf"]["variant"] = "attic"; },
             "shelf.variant: unknown variant \"attic\"");
  expect_bad([](json& j) { j["objects"][0]["pose"]["quaternion_xyzw"][3] = 2.0; },
             "objects[0].pose.quaternion_xyzw must have unit norm");
  expect_bad([](json& j) { j["cameras"][1].erase("fx"); }, "cameras[1].fx is missing");
  expect_bad([](json& j) { j["shelf"].erase("height"); }, "shelf.height is missing");
  Scene out;
  EXPECT_NE(scene_from_json("{not json", out).message().find("not JSON"), std::string::npos);
  EXPECT_NE(
      scene_from_json("{\"shelf\": {\"depth\": 1e999}}", out).message().find("number overflow"),
      std::string::npos);
  EXPECT_NE(load_scene("/nonexistent/scene.json", out).message().find("cannot open scene file"),
            std::string::npos);
  // NaN cannot be written in JSON, but a scene built in code can hold one.
  Scene s;
  ASSERT_TRUE(sample_scene(5, {}, s).is_ok());
  s.shelf.height = NAN;
  EXPECT_NE(validate_scene(s).message().find("shelf.height is not a finite number"),
            std::string::npos);
}

// Every number is bounded before it can reach Embree, the kinematics or OSMesa; counts and image
// sizes are bounded by what a run can do.
TEST(Scene, NumbersAndCountsAreBounded) {
  using nlohmann::json;
  expect_bad([](json& j) { j["cameras"][0]["cx"] = 1e300; },
             "cameras[0].cx is 1e+300, outside [-320, 640]");
  expect_bad([](json& j) { j["cameras"][1]["cy"] = -1e300; },
             "cameras[1].cy is -1e+300, outside [-240, 480]");
  expect_bad([](json& j) { j["cameras"][0]["fx"] = 1e-300; },
             "cameras[0].fx is 1e-300, outside [1, 1e+06]");
  expect_bad([](json& j) { j["cameras"][0]["width"] = 16384; },
             "cameras[0].width is 16384, not a whole number of pixels from 1 to 4096");
  expect_bad([](json& j) { j["cameras"][0]["width"] = 320.7; },
             "cameras[0].width is 320.69999999999999, not a whole number of pixels");
  expect_bad([](json& j) { j["cameras"][0]["name"] = ""; },
             "cameras[0].name must be 1 to 64 letters, digits, '_' or '-'");
  expect_bad([](json& j) { j["cameras"][0]["name"] = "a\nb"; },
             "cameras[0].name must be 1 to 64 letters, digits, '_' or '-'");
  expect_bad([](json& j) { j["cameras"][1]["name"] = j["cameras"][0]["name"]; },
             "cameras[1].name \"front\" is also cameras[0]'s");
  expect_bad([](json& j) { j["objects"][0]["scale"][0] = 9223372036854775808.0; },
             "objects[0].scale[0] is 9.22337e+18, more than the 100 a scene allows");
  expect_bad([](json& j) { j["objects"][0]["mass"] = 1e9; },
             "objects[0].mass is 1e+09, more than the 10000 a scene allows");
  expect_bad([](json& j) { j["shelf"]["depth"] = 1e6; },
             "shelf.depth is 1e+06, more than the 10 a scene allows");
  expect_bad([](json& j) { j["objects"][0]["pose"]["position"][0] = 1e200; },
             "objects[0].pose.position[0] is 1e+200, outside [-100, 100]");
  expect_bad([](json& j) { j["robot"]["q"][2] = 1e30; },
             "robot.q[2] is 1e+30, outside [-100, 100]");
  expect_bad(
      [](json& j) {
        j["cameras"] = json::array({j["cameras"][0]}), j["cameras"][0]["name"] = "c0";
        for (int i = 1; i < 17; ++i) {
          j["cameras"].push_back(j["cameras"][0]);
          j["cameras"][i]["name"] = "c" + std::to_string(i);
        }
      },
      "scene.cameras has 17 cameras; a scene holds at most 16");
  expect_bad(
      [](json& j) {
        for (int i = 0; i < 64; ++i) j["objects"].push_back(j["objects"][0]);
      },
      "scene.objects has 65 objects; a scene holds at most 64");
}

// Files that aborted the process in Embree, crashed OSMesa or ran for minutes
// (../shared/regressions/scene, scene-files, urdf).
TEST(Scene, RegressionSceneFiles) {
  const std::string dir = std::string(PIVOT_SHARED_DIR) + "/regressions/";
  if (!std::ifstream(dir + "scene-files/cx_huge.json"))
    GTEST_SKIP() << "regression inputs not found at " << dir << " (a user's clone)";
  const std::pair<const char*, const char*> cases[] = {
      {"scene-files/cx_huge.json", "cameras[0].cx is 1e+300, outside [-320, 640]"},
      {"scene-files/fx_tiny.json", "cameras[0].fx is 1e-300, outside [1, 1e+06]"},
      {"scene-files/cam_16384.json",
       "cameras[0].width is 16384, not a whole number of pixels from 1 to 4096"},
      {"scene-files/cams_500.json", "scene.cameras has 500 cameras; a scene holds at most 16"},
      {"scene-files/objs_3000_apart.json",
       "scene.objects has 3000 objects; a scene holds at most 64"},
      {"scene/embree-abort-case_35/scene.json", "cameras[1].cy is -1e+300, outside [-240, 480]"},
      {"scene/urdf-cycle-hang-case_74/scene.json",
       "objects[0].scale[0] is 9.22337e+18, more than the 100 a scene allows"},
  };
  for (const auto& [file, want] : cases) {
    Scene s;
    EXPECT_EQ(load_scene(dir + file, s).message(), dir + file + ": " + want);
  }
  // The URDF cases load (the scene is fine) and name their robot beside the scene file.
  for (const char* file : {"urdf/scene_cycle.json", "urdf/scene_deep_xml.json"}) {
    Scene s;
    ASSERT_TRUE(load_scene(dir + file, s).is_ok()) << file;
    EXPECT_EQ(s.robot.urdf.rfind(dir + "urdf/", 0), 0u) << s.robot.urdf;
  }
}

// A relative robot.urdf is the scene file's folder's first, then the data folder's.
TEST(Scene, RelativeUrdfIsResolvedBesideTheSceneFile) {
  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/scene_relative_urdf";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir + "/my_robot.urdf");
  Scene s;
  ASSERT_TRUE(sample_scene(5, {}, s).is_ok());
  s.robot.urdf = "my_robot.urdf";
  ASSERT_TRUE(save_scene(s, dir + "/scene.json").is_ok());
  Scene t;
  ASSERT_TRUE(load_scene(dir + "/scene.json", t).is_ok());
  EXPECT_EQ(t.robot.urdf, "my_robot.urdf");  // nothing beside it: left for the data folder
  std::ofstream(dir + "/my_robot.urdf") << "<robot/>";
  ASSERT_TRUE(load_scene(dir + "/scene.json", t).is_ok());
  EXPECT_EQ(t.robot.urdf, std::filesystem::absolute(dir + "/my_robot.urdf").lexically_normal());
  EXPECT_EQ(load_scene("/dev/zero", t).message(), "scene file /dev/zero is not a regular file");
}

TEST(Scene, ObjectInsideAWallIsRejected) {
  Scene s;
  SamplerOptions opt;
  opt.random_shelf = false;
  opt.objects = {"sugar_box"};
  ASSERT_TRUE(sample_scene(2, opt, s).is_ok());
  // Move the object into the left wall.
  const Eigen::Isometry3d X_WS = s.shelf.X_WS();
  s.objects[0].X_WO.translation() = X_WS * Eigen::Vector3d(-s.shelf.inner_length / 2, 0.1, 0.05);
  const Status st = validate_scene(s);
  EXPECT_NE(st.message().find("objects[0] (sugar_box) intersects the shelf's left_wall"),
            std::string::npos)
      << st.message();
  s.objects[0].X_WO.translation() =
      X_WS * Eigen::Vector3d(0, 0.1, 0.0);  // half sunk into the floor
  EXPECT_NE(validate_scene(s).message().find("intersects the shelf's floor"), std::string::npos);
}

// Box overlap against a brute-force check: sample points of A and test them inside B.
TEST(Scene, BoxOverlapAgreesWithPointSampling) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int agree = 0, trials = 300;
  for (int t = 0; t < trials; ++t) {
    Eigen::Isometry3d A = Eigen::Isometry3d::Identity(), B = Eigen::Isometry3d::Identity();
    A.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    B.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    B.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3;
    const Eigen::Vector3d sa(0.2, 0.1, 0.05), sb(0.15, 0.05, 0.1);
    bool hit = false;
    for (int i = 0; i < 20000 && !hit; ++i) {
      const Eigen::Vector3d p =
          A * Eigen::Vector3d(u(rng) * sa.x() / 2, u(rng) * sa.y() / 2, u(rng) * sa.z() / 2);
      const Eigen::Vector3d q = B.inverse() * p;
      hit = std::abs(q.x()) < sb.x() / 2 && std::abs(q.y()) < sb.y() / 2 &&
            std::abs(q.z()) < sb.z() / 2;
    }
    // Sampling can miss a thin overlap, never invent one.
    if (hit) {
      EXPECT_TRUE(boxes_overlap(A, sa, B, sb));
    }
    agree += hit == boxes_overlap(A, sa, B, sb);
  }
  EXPECT_GE(agree, trials * 95 / 100);
}

TEST(Scene, ShelfBodiesPerVariant) {
  Shelf s;
  EXPECT_EQ(shelf_bodies(s).size(), 4u);  // floor, two walls, back
  s.variant = ShelfVariant::kNoBackWall;
  EXPECT_EQ(shelf_bodies(s).size(), 3u);
  s.variant = ShelfVariant::kMiddleWall;
  EXPECT_EQ(shelf_bodies(s).size(), 5u);
  s.variant = ShelfVariant::kCorner;
  const auto bodies = shelf_bodies(s);
  EXPECT_EQ(bodies.size(), 3u);  // floor, left wall, back wall
  EXPECT_EQ(bodies[0].label, Label::kShelfBottom);
  // The floor's top surface is S z = 0.
  Eigen::Vector3d lo, hi;
  mesh_bounds(bodies[0].mesh, lo, hi);
  EXPECT_NEAR((s.X_WS().inverse() * bodies[0].X_WB * hi).z(), 0.0, 1e-9);  // float vertices
}

TEST(Meshes, ObjAndStlLoad) {
  const std::string obj = tmp_path("quad.obj");
  std::ofstream(obj) << "# a unit square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
  TriangleMesh m;
  ASSERT_TRUE(load_mesh(obj, m).is_ok());
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 2u);
  // Binary STL of one box, written here from make_box_mesh.
  const TriangleMesh box = make_box_mesh({0.1, 0.2, 0.3});
  const std::string stl = tmp_path("box.stl");
  {
    std::ofstream f(stl, std::ios::binary);
    char header[80] = {};
    f.write(header, 80);
    const std::uint32_t n = static_cast<std::uint32_t>(box.triangles.size());
    f.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : box.triangles) {
      float rec[12] = {};
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) rec[3 + 3 * k + c] = box.vertices[t[k]][c];
      f.write(reinterpret_cast<const char*>(rec), 48);
      f.write(header, 2);
    }
  }
  ASSERT_TRUE(load_mesh(stl, m).is_ok());
  EXPECT_EQ(m.triangles.size(), 12u);
  Eigen::Vector3d lo, hi;
  mesh_bounds(m, lo, hi);
  EXPECT_TRUE((hi - lo).isApprox(Eigen::Vector3d(0.1, 0.2, 0.3), 1e-6));
  std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nf 1 2 9\n";
  EXPECT_NE(load_mesh(obj, m).message().find("quad.obj:3: face index 9 names no vertex"),
            std::string::npos);
  EXPECT_NE(load_mesh(tmp_path("x.ply"), m).message().find("cannot open mesh"), std::string::npos);
  // Far-away vertices (finite, but beyond what a ray caster's float bounds handle) and device
  // files.
  std::ofstream(obj) << "v 0 0 0\nv 1e30 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(load_mesh(obj, m).message(),
            "mesh " + obj + ": vertex 1 lies more than 1000 m from the origin");
  EXPECT_EQ(load_mesh("/dev/zero", m).message(), "mesh /dev/zero is not a regular file");
}

TEST(Meshes, ClosedBoxAndCylinderHaveOutwardNormals) {
  // Divergence theorem: the signed volume of a closed outward mesh is its volume.
  auto volume = [](const TriangleMesh& m) {
    double v = 0;
    for (const auto& t : m.triangles) {
      v += m.vertices[t[0]].cast<double>().dot(
               m.vertices[t[1]].cast<double>().cross(m.vertices[t[2]].cast<double>())) /
           6;
    }
    return v;
  };
  EXPECT_NEAR(volume(make_box_mesh({0.1, 0.2, 0.3})), 0.006, 1e-9);
  const double r = 0.05, h = 0.1;
  const double polygon = 0.5 * 64 * r * r * std::sin(2 * M_PI / 64) * h;  // inscribed 64-gon prism
  EXPECT_NEAR(volume(make_cylinder_mesh(r, h, 64)), polygon, 1e-9);
  EXPECT_GT(volume(make_capsule_mesh(0.05, 0.2, 32)),
            0.9 * (M_PI * r * r * 0.2 + 4.0 / 3 * M_PI * r * r * r));
}

}  // namespace
}  // namespace pivot::sim

namespace pivot::sim {
namespace {

// A triangle-mesh object from an OBJ file: it loads, validates against the shelf by its bounds,
// and is ray-cast like any other object.
TEST(Scene, MeshObjectsFromFiles) {
  const std::string obj = tmp_path("cube.obj");
  {
    std::ofstream f(obj);
    const TriangleMesh m = make_box_mesh({0.06, 0.06, 0.06});
    for (const auto& v : m.vertices) f << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    for (const auto& t : m.triangles)
      f << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  }
  Scene s;
  SamplerOptions opt;
  opt.random_shelf = false;
  ASSERT_TRUE(sample_scene(1, opt, s).is_ok());
  SceneObject& o = s.objects[0];
  o.name = "my_mesh";
  o.shape = ObjectShape::kMesh;
  o.mesh_path = obj;
  o.scale = {1.0, 1.0, 2.0};  // 6 x 6 x 12 cm
  o.mass = 0.2;
  o.X_WO = s.shelf.X_WS() * Eigen::Translation3d(0.0, 0.1, 0.06);
  ASSERT_TRUE(validate_scene(s).is_ok()) << validate_scene(s).message();
  Scene back;
  ASSERT_TRUE(scene_from_json(scene_to_json(s), back).is_ok());
  EXPECT_EQ(back.objects[0].mesh_path, obj);
  Body b;
  ASSERT_TRUE(object_body(back.objects[0], b).is_ok());
  Eigen::Vector3d lo, hi;
  mesh_bounds(b.mesh, lo, hi);
  EXPECT_TRUE((hi - lo).isApprox(Eigen::Vector3d(0.06, 0.06, 0.12), 1e-6));
  o.X_WO = s.shelf.X_WS() *
           Eigen::Translation3d(0.0, 0.1, 0.03);  // the scaled mesh sinks into the floor
  EXPECT_NE(validate_scene(s).message().find("objects[0] (my_mesh) intersects the shelf's floor"),
            std::string::npos);
}

}  // namespace
}  // namespace pivot::sim
