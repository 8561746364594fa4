// Scenes as JSON files: every field named, every number checked.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pivot/sim/scene.hpp"
#include "scene_limits.hpp"

namespace pivot::sim {

using internal::kMaxImageSide;
using internal::kMaxSceneCameras;
using internal::kMaxSceneFileBytes;
using internal::kMaxSceneObjects;

using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180.0;

const char* variant_name(ShelfVariant v) {
  switch (v) {
    case ShelfVariant::kBackWall:
      return "back_wall";
    case ShelfVariant::kNoBackWall:
      return "no_back_wall";
    case ShelfVariant::kMiddleWall:
      return "middle_wall";
    case ShelfVariant::kCorner:
      return "corner";
  }
  return "back_wall";
}
const char* shape_name(ObjectShape s) {
  return s == ObjectShape::kCuboid ? "cuboid" : s == ObjectShape::kCylinder ? "cylinder" : "mesh";
}

json vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}
json pose(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  return {{"position", vec(X.translation())}, {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

// Readers that name the field on any problem.
struct Reader {
  Status status;
  bool ok() const { return status.is_ok(); }
  void fail(const std::string& msg) {
    if (status.is_ok()) status = Status::error(msg);
  }
  const json* field(const json& j, const std::string& key, const std::string& path,
                    bool required = true) {
    if (!j.is_object()) return fail(path + " must be an object"), nullptr;
    const auto it = j.find(key);
    if (it == j.end()) {
      if (required) fail(path + "." + key + " is missing");
      return nullptr;
    }
    return &*it;
  }
  double number(const json& j, const std::string& key, const std::string& path,
                double fallback = NAN, bool required = true) {
    const json* v = field(j, key, path, required);
    if (!v) return fallback;
    if (!v->is_number()) return fail(path + "." + key + " must be a number"), fallback;
    const double d = v->get<double>();
    if (!std::isfinite(d)) fail(path + "." + key + " is not a finite number");
    return d;
  }
  bool boolean(const json& j, const std::string& key, const std::string& path, bool fallback) {
    const json* v = field(j, key, path, false);
    if (!v) return fallback;
    if (!v->is_boolean()) return fail(path + "." + key + " must be true or false"), fallback;
    return v->get<bool>();
  }
  std::string text(const json& j, const std::string& key, const std::string& path,
                   const std::string& fallback = "", bool required = true) {
    const json* v = field(j, key, path, required);
    if (!v) return fallback;
    if (!v->is_string()) return fail(path + "." + key + " must be a string"), fallback;
    return v->get<std::string>();
  }
  Eigen::VectorXd numbers(const json& j, const std::string& key, const std::string& path, int n,
                          bool required = true) {
    Eigen::VectorXd out = Eigen::VectorXd::Constant(n < 0 ? 0 : n, NAN);
    const json* v = field(j, key, path, required);
    if (!v) return out;
    if (!v->is_array() || (n >= 0 && static_cast<int>(v->size()) != n)) {
      return fail(path + "." + key + " must be an array of " +
                  (n < 0 ? std::string("numbers") : std::to_string(n) + " numbers")),
             out;
    }
    out.resize(static_cast<Eigen::Index>(v->size()));
    for (std::size_t i = 0; i < v->size(); ++i) {
      const std::string p = path + "." + key + "[" + std::to_string(i) + "]";
      if (!(*v)[i].is_number()) return fail(p + " must be a number"), out;
      out[static_cast<Eigen::Index>(i)] = (*v)[i].get<double>();
      if (!std::isfinite(out[static_cast<Eigen::Index>(i)]))
        return fail(p + " is not a finite number"), out;
    }
    return out;
  }
  Eigen::Isometry3d pose_of(const json& j, const std::string& key, const std::string& path) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    const json* p = field(j, key, path);
    if (!p) return X;
    const std::string at = path + "." + key;
    const Eigen::VectorXd t = numbers(*p, "position", at, 3);
    const Eigen::VectorXd q = numbers(*p, "quaternion_xyzw", at, 4);
    if (!ok()) return X;
    const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    if (std::abs(quat.norm() - 1.0) > 1e-6)
      return fail(at + ".quaternion_xyzw must have unit norm"), X;
    X.linear() = quat.normalized().toRotationMatrix();
    X.translation() = t;
    return X;
  }
};

void read_shelf(Reader& r, const json& j, Shelf& s) {
  const std::string p = "shelf";
  s.inner_length = r.number(j, "inner_length", p);
  s.depth = r.number(j, "depth", p);
  s.height = r.number(j, "height", p);
  s.wall_thickness = r.number(j, "wall_thickness", p);
  s.bottom_thickness = r.number(j, "bottom_thickness", p);
  s.yaw = r.number(j, "yaw_deg", p, 0.0, false) * kDeg;
  if (r.field(j, "offset", p, false)) {
    const Eigen::VectorXd o = r.numbers(j, "offset", p, 2);
    if (r.ok()) s.offset = o;
  }
  if (r.field(j, "position", p, false)) {
    const Eigen::VectorXd o = r.numbers(j, "position", p, 3);
    if (r.ok()) s.nominal_position = o;
  }
  s.top_board = r.boolean(j, "top_board", p, false);
  const std::string v = r.text(j, "variant", p, "back_wall", false);
  bool known = false;
  for (ShelfVariant c : {ShelfVariant::kBackWall, ShelfVariant::kNoBackWall,
                         ShelfVariant::kMiddleWall, ShelfVariant::kCorner}) {
    if (v == variant_name(c)) s.variant = c, known = true;
  }
  if (!known)
    r.fail("shelf.variant: unknown variant \"" + v +
           "\" (back_wall, no_back_wall, middle_wall, corner)");
}

void read_object(Reader& r, const json& j, const std::string& p, SceneObject& o) {
  o.name = r.text(j, "name", p);
  const std::string shape = r.text(j, "shape", p, "", false);
  const CatalogueEntry* e = find_catalogue_entry(o.name);
  if (shape == "mesh") {
    o.shape = ObjectShape::kMesh;
    o.mesh_path = r.text(j, "mesh", p);
  } else if (shape.empty() || shape == "cuboid" || shape == "cylinder") {
    if (!e) {
      std::string names;
      for (const auto& c : object_catalogue())
        names += std::string(names.empty() ? "" : ", ") + c.name;
      return r.fail(p + ".name: unknown object \"" + o.name + "\" (the catalogue has " + names +
                    ")");
    }
    o.shape = e->shape;
    if (!shape.empty() && shape != shape_name(e->shape))
      r.fail(p + ".shape: " + o.name + " is a " + shape_name(e->shape));
  } else {
    return r.fail(p + ".shape: unknown shape \"" + shape + "\" (cuboid, cylinder, mesh)");
  }
  if (r.field(j, "scale", p, false)) o.scale = r.numbers(j, "scale", p, 3);
  if (o.shape == ObjectShape::kMesh) {
    o.dimensions = Eigen::Vector3d::Ones();
  } else if (r.field(j, "dimensions", p, false)) {
    o.dimensions = r.numbers(j, "dimensions", p, 3);
  } else if (e) {
    o.dimensions = e->dimensions.cwiseProduct(o.scale);
  }
  o.mass = r.number(j, "mass", p, e ? e->mass * o.scale.prod() : NAN, e == nullptr);
  o.X_WO = r.pose_of(j, "pose", p);
}

// An image size: a whole number of pixels (320.7 is an error, not 320).
int pixels(Reader& r, const json& j, const std::string& key, const std::string& p) {
  const double v = r.number(j, key, p, 0);
  if (!r.ok()) return 0;
  if (v != std::floor(v) || v < 1 || v > kMaxImageSide) {
    char shown[32];
    std::snprintf(shown, sizeof shown, "%.17g", v);
    r.fail(p + "." + key + " is " + shown + ", not a whole number of pixels from 1 to " +
           std::to_string(kMaxImageSide));
    return 0;
  }
  return static_cast<int>(v);
}

void read_camera(Reader& r, const json& j, const std::string& p, Camera& c) {
  c.name = r.text(j, "name", p);
  c.intrinsics.width = pixels(r, j, "width", p);
  c.intrinsics.height = pixels(r, j, "height", p);
  c.intrinsics.fx = r.number(j, "fx", p);
  c.intrinsics.fy = r.number(j, "fy", p);
  c.intrinsics.cx = r.number(j, "cx", p);
  c.intrinsics.cy = r.number(j, "cy", p);
  c.X_WCam = r.pose_of(j, "pose", p);
}

}  // namespace

std::string scene_to_json(const Scene& s) {
  json j;
  j["seed"] = s.seed;
  const Shelf& sh = s.shelf;
  j["shelf"] = {{"inner_length", sh.inner_length},
                {"depth", sh.depth},
                {"height", sh.height},
                {"wall_thickness", sh.wall_thickness},
                {"bottom_thickness", sh.bottom_thickness},
                {"variant", variant_name(sh.variant)},
                {"yaw_deg", sh.yaw / kDeg},
                {"offset", vec(sh.offset)},
                {"position", vec(sh.nominal_position)}};
  if (sh.top_board) j["shelf"]["top_board"] = true;  // absent (false) in files that predate it
  j["objects"] = json::array();
  for (const SceneObject& o : s.objects) {
    json e{{"name", o.name},
           {"shape", shape_name(o.shape)},
           {"scale", vec(o.scale)},
           {"mass", o.mass},
           {"pose", pose(o.X_WO)}};
    if (o.shape == ObjectShape::kMesh)
      e["mesh"] = o.mesh_path;
    else
      e["dimensions"] = vec(o.dimensions);
    j["objects"].push_back(e);
  }
  if (!s.robot.urdf.empty()) {
    j["robot"] = {{"urdf", s.robot.urdf}, {"q", s.robot.q}, {"base", pose(s.robot.X_WBase)}};
  }
  j["cameras"] = json::array();
  for (const Camera& c : s.cameras) {
    const CameraIntrinsics& k = c.intrinsics;
    j["cameras"].push_back({{"name", c.name},
                            {"width", k.width},
                            {"height", k.height},
                            {"fx", k.fx},
                            {"fy", k.fy},
                            {"cx", k.cx},
                            {"cy", k.cy},
                            {"pose", pose(c.X_WCam)}});
  }
  j["depth_noise"] = s.depth_noise;
  return j.dump(2);
}

Status scene_from_json(const std::string& text, Scene& out) {
  out = Scene{};
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    return Status::error(std::string("scene file is not JSON: ") + e.what());
  }
  Reader r;
  if (!j.is_object()) return Status::error("scene file must hold a JSON object");
  const json* seed = r.field(j, "seed", "scene", false);
  if (seed && !seed->is_number_unsigned())
    return Status::error("scene.seed must be a non-negative integer");
  if (seed) out.seed = seed->get<std::uint64_t>();
  if (const json* shelf = r.field(j, "shelf", "scene")) read_shelf(r, *shelf, out.shelf);
  if (const json* objects = r.field(j, "objects", "scene"); objects && r.ok()) {
    if (!objects->is_array()) return Status::error("scene.objects must be an array");
    if (objects->size() > kMaxSceneObjects)
      return Status::error("scene.objects has " + std::to_string(objects->size()) +
                           " objects; a scene holds at most " + std::to_string(kMaxSceneObjects));
    for (std::size_t i = 0; i < objects->size() && r.ok(); ++i) {
      out.objects.emplace_back();
      read_object(r, (*objects)[i], "objects[" + std::to_string(i) + "]", out.objects.back());
    }
  }
  if (const json* robot = r.field(j, "robot", "scene", false); robot && r.ok()) {
    out.robot.urdf = r.text(*robot, "urdf", "robot");
    const Eigen::VectorXd q = r.numbers(*robot, "q", "robot", -1);
    out.robot.q.assign(q.data(), q.data() + q.size());
    out.robot.X_WBase = r.pose_of(*robot, "base", "robot");
  }
  if (const json* cams = r.field(j, "cameras", "scene", false); cams && r.ok()) {
    if (!cams->is_array()) return Status::error("scene.cameras must be an array");
    if (cams->size() > kMaxSceneCameras)
      return Status::error("scene.cameras has " + std::to_string(cams->size()) +
                           " cameras; a scene holds at most " + std::to_string(kMaxSceneCameras));
    for (std::size_t i = 0; i < cams->size() && r.ok(); ++i) {
      out.cameras.emplace_back();
      read_camera(r, (*cams)[i], "cameras[" + std::to_string(i) + "]", out.cameras.back());
    }
  }
  if (const json* noise = r.field(j, "depth_noise", "scene", false)) {
    if (!noise->is_boolean()) return Status::error("scene.depth_noise must be true or false");
    out.depth_noise = noise->get<bool>();
  }
  PIVOT_RETURN_IF_ERROR(r.status);
  return validate_scene(out);
}

Status save_scene(const Scene& scene, const std::string& path) {
  std::ofstream f(path);
  if (!f) return Status::error("cannot write scene file " + path);
  f << scene_to_json(scene) << "\n";
  return f ? Status::ok() : Status::error("writing scene file " + path + " failed");
}

Status load_scene(const std::string& path, Scene& out) {
  // Only regular files, and not absurdly large ones (a device file would be read forever).
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    return Status::error("cannot open scene file " + path);
  if (!std::filesystem::is_regular_file(status))
    return Status::error("scene file " + path + " is not a regular file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxSceneFileBytes)
    return Status::error("scene file " + path + " is larger than " +
                         std::to_string(kMaxSceneFileBytes) + " bytes");
  std::ifstream f(path);
  if (!f) return Status::error("cannot open scene file " + path);
  std::stringstream text;
  text << f.rdbuf();
  PIVOT_RETURN_IF_ERROR(scene_from_json(text.str(), out).with_context(path));
  // A relative URDF path is the scene file's folder's first, then the data folder's.
  if (!out.robot.urdf.empty() && out.robot.urdf.front() != '/') {
    const std::filesystem::path beside =
        std::filesystem::absolute(std::filesystem::path(path)).parent_path() / out.robot.urdf;
    if (std::filesystem::exists(beside, ec)) out.robot.urdf = beside.lexically_normal().string();
  }
  return Status::ok();
}

}  // namespace pivot::sim
