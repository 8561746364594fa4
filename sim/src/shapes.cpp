#include "pivot/sim/shapes.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pivot::sim {

TriangleMesh make_box_mesh(const Eigen::Vector3d& size) {
  TriangleMesh m;
  const Eigen::Vector3f h = (size / 2).cast<float>();
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

TriangleMesh make_cylinder_mesh(double radius, double height, int segments) {
  TriangleMesh m;
  const float r = static_cast<float>(radius), hz = static_cast<float>(height / 2);
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * M_PI * i / segments;
    const float c = static_cast<float>(std::cos(a)) * r, s = static_cast<float>(std::sin(a)) * r;
    m.vertices.emplace_back(c, s, -hz);
    m.vertices.emplace_back(c, s, hz);
  }
  const int bottom = static_cast<int>(m.vertices.size()), top = bottom + 1;
  m.vertices.emplace_back(0, 0, -hz);
  m.vertices.emplace_back(0, 0, hz);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.emplace_back(b0, b1, t1);
    m.triangles.emplace_back(b0, t1, t0);
    m.triangles.emplace_back(bottom, b1, b0);
    m.triangles.emplace_back(top, t0, t1);
  }
  return m;
}

TriangleMesh make_capsule_mesh(double radius, double length, int segments) {
  TriangleMesh m;
  const int rings = segments / 2;  // latitude rings per hemisphere
  const double half = length / 2;
  // Rings from the bottom pole to the top pole; the two hemispheres are joined by the cylinder.
  std::vector<std::pair<double, double>> lat;  // (z offset, ring radius)
  for (int i = 0; i <= rings; ++i) {
    const double t = -M_PI / 2 + (M_PI / 2) * i / rings;
    lat.emplace_back(-half + radius * std::sin(t), radius * std::cos(t));
  }
  for (int i = 0; i <= rings; ++i) {
    const double t = (M_PI / 2) * i / rings;
    lat.emplace_back(half + radius * std::sin(t), radius * std::cos(t));
  }
  for (const auto& [z, r] : lat) {
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      m.vertices.emplace_back(static_cast<float>(r * std::cos(a)),
                              static_cast<float>(r * std::sin(a)), static_cast<float>(z));
    }
  }
  for (int i = 0; i + 1 < static_cast<int>(lat.size()); ++i) {
    for (int k = 0; k < segments; ++k) {
      const int a = i * segments + k, b = i * segments + (k + 1) % segments;
      const int c = a + segments, d = b + segments;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  }
  return m;
}

void mesh_bounds(const TriangleMesh& mesh, Eigen::Vector3d& min, Eigen::Vector3d& max) {
  min = Eigen::Vector3d::Constant(mesh.vertices.empty() ? 0.0 : 1e300);
  max = Eigen::Vector3d::Constant(mesh.vertices.empty() ? 0.0 : -1e300);
  for (const auto& v : mesh.vertices) {
    min = min.cwiseMin(v.cast<double>());
    max = max.cwiseMax(v.cast<double>());
  }
}

namespace {

Status load_obj(const std::string& path, std::ifstream& in, TriangleMesh& out) {
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      Eigen::Vector3f v;
      if (!(s >> v.x() >> v.y() >> v.z()) || !v.allFinite()) {
        return Status::error(path + ":" + std::to_string(number) +
                             ": a vertex needs three finite numbers");
      }
      out.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> idx;
      for (std::string tok; s >> tok;) {
        const int i = std::atoi(tok.c_str());  // "7", "7/1" and "7/1/3" all start with the vertex
        const int n = static_cast<int>(out.vertices.size());
        const int k = i < 0 ? n + i : i - 1;
        if (i == 0 || k < 0 || k >= n) {
          return Status::error(path + ":" + std::to_string(number) + ": face index " + tok +
                               " names no vertex");
        }
        idx.push_back(k);
      }
      if (idx.size() < 3)
        return Status::error(path + ":" + std::to_string(number) + ": a face needs three vertices");
      for (std::size_t k = 1; k + 1 < idx.size(); ++k)
        out.triangles.emplace_back(idx[0], idx[k], idx[k + 1]);
    }
  }
  return Status::ok();
}

Status load_stl(const std::string& path, std::ifstream& in, TriangleMesh& out) {
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  auto add = [&](const float* p) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f v(p[3 * k], p[3 * k + 1], p[3 * k + 2]);
      if (!v.allFinite()) return false;
      out.vertices.push_back(v);
    }
    const int n = static_cast<int>(out.vertices.size());
    out.triangles.emplace_back(n - 3, n - 2, n - 1);
    return true;
  };
  // Binary STL: 80-byte header, u32 count, 50 bytes per triangle; its size says so exactly.
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (bytes.size() == 84 + 50ull * count) {
      for (std::uint32_t t = 0; t < count; ++t) {
        float p[12];
        std::memcpy(p, bytes.data() + 84 + 50ull * t, 48);
        if (!add(p + 3))
          return Status::error(path + ": triangle " + std::to_string(t) +
                               " has a non-finite vertex");
      }
      return Status::ok();
    }
  }
  if (bytes.rfind("solid", 0) != 0)
    return Status::error(path + ": neither binary STL (size mismatch) nor ASCII STL");
  std::istringstream s(bytes);
  float p[9];
  int k = 0, number = 0;
  for (std::string tok; s >> tok;) {
    if (tok != "vertex") continue;
    ++number;
    if (!(s >> p[3 * k] >> p[3 * k + 1] >> p[3 * k + 2]))
      return Status::error(path + ": vertex " + std::to_string(number) + " needs three numbers");
    if (++k == 3) {
      if (!add(p))
        return Status::error(path + ": vertex " + std::to_string(number) + " is not finite");
      k = 0;
    }
  }
  if (k != 0) return Status::error(path + ": the last facet is incomplete");
  return Status::ok();
}

}  // namespace

Status load_mesh(const std::string& path, TriangleMesh& out) {
  out = TriangleMesh{};
  // Only regular files (a device file would be read until memory runs out), up to 256 MiB.
  constexpr std::uintmax_t kMaxMeshBytes = 1 << 28;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status)) {
    if (!std::filesystem::is_regular_file(status))
      return Status::error("mesh " + path + " is not a regular file");
    if (std::filesystem::file_size(path, ec) > kMaxMeshBytes)
      return Status::error("mesh " + path + " is larger than " + std::to_string(kMaxMeshBytes) +
                           " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error("cannot open mesh " + path);
  const auto dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  Status s = ext == "obj" ? load_obj(path, in, out)
             : ext == "stl"
                 ? load_stl(path, in, out)
                 : Status::error("mesh " + path + ": unknown format (want .obj or .stl)");
  if (s.is_ok() && out.triangles.empty()) s = Status::error("mesh " + path + " has no triangles");
  // Finite is not enough for a ray caster: keep vertices where float bounds stay meaningful.
  constexpr float kMaxVertex = 1000.0f;  // metres from the mesh's origin
  for (std::size_t i = 0; s.is_ok() && i < out.vertices.size(); ++i) {
    if (out.vertices[i].cwiseAbs().maxCoeff() > kMaxVertex)
      s = Status::error("mesh " + path + ": vertex " + std::to_string(i) + " lies more than " +
                        std::to_string(static_cast<int>(kMaxVertex)) + " m from the origin");
  }
  return s;
}

}  // namespace pivot::sim
