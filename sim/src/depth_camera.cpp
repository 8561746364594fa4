#include "pivot/sim/depth_camera.hpp"

#include <embree3/rtcore.h>
#include <immintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

namespace pivot::sim {
namespace {

constexpr int kTileW = 4;  // a 16-ray packet is a kTileW × kTileH tile of pixels
constexpr int kTileH = 4;
constexpr int kMaxImageSide = 16384;
constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;

// ---- random numbers: counter-based, one SplitMix64 stream per pixel ----

// The SplitMix64 finaliser: a bijective 64-bit mix with full avalanche.
inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// FNV-1a of a camera name, so two cameras never share a noise stream.
std::uint64_t hash_name(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return h;
}

// Marsaglia–Tsang ziggurat tables for N(0, 1), 128 layers.
struct Ziggurat {
  std::uint32_t kn[128];
  float wn[128];
  float fn[128];
  static constexpr double kR = 3.442619855899;  // start of the tail

  Ziggurat() {
    const double m1 = 2147483648.0, vn = 9.91256303526217e-3;
    double dn = kR, tn = dn;
    const double q = vn / std::exp(-0.5 * dn * dn);
    kn[0] = static_cast<std::uint32_t>((dn / q) * m1);
    kn[1] = 0;
    wn[0] = static_cast<float>(q / m1);
    wn[127] = static_cast<float>(dn / m1);
    fn[0] = 1.0f;
    fn[127] = static_cast<float>(std::exp(-0.5 * dn * dn));
    for (int i = 126; i >= 1; --i) {
      dn = std::sqrt(-2.0 * std::log(vn / dn + std::exp(-0.5 * dn * dn)));
      kn[i + 1] = static_cast<std::uint32_t>((dn / tn) * m1);
      tn = dn;
      fn[i] = static_cast<float>(std::exp(-0.5 * dn * dn));
      wn[i] = static_cast<float>(dn / m1);
    }
  }
};
const Ziggurat kZig;

// A pixel's random stream.
struct PixelRng {
  std::uint64_t state = 0;

  PixelRng() = default;
  PixelRng(std::uint64_t key, std::size_t pixel) : state(mix64(key + pixel * kGolden)) {}
  std::uint64_t next() { return mix64(state += kGolden); }
  // Uniform in (0, 1).
  float uniform() { return (static_cast<float>(next() >> 40) + 0.5f) * 0x1p-24f; }
  // N(0, 1): the layer from the high bits, the abscissa from the low 32 (independent bits).
  float normal() {
    for (;;) {
      const std::uint64_t r = next();
      const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(r));
      const int iz = static_cast<int>((r >> 32) & 127);
      const auto ahz = static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(hz)));
      const float x = static_cast<float>(hz) * kZig.wn[iz];
      if (ahz < kZig.kn[iz]) return x;
      if (iz == 0) {  // Marsaglia's tail beyond kR
        const float r0 = static_cast<float>(Ziggurat::kR);
        float xt, yt;
        do {
          xt = -std::log(uniform()) / r0;
          yt = -std::log(uniform());
        } while (yt + yt < xt * xt);
        return hz > 0 ? r0 + xt : -r0 - xt;
      }
      if (kZig.fn[iz] + uniform() * (kZig.fn[iz - 1] - kZig.fn[iz]) < std::exp(-0.5f * x * x))
        return x;
    }
  }
};

// A single uniform in [0, 1) for (key, pixel), for the edge dropout pass.
inline float pixel_uniform(std::uint64_t key, std::size_t pixel) {
  return static_cast<float>(mix64(key + pixel * kGolden) >> 40) * 0x1p-24f;
}

// ---- worker threads ----

// Flush-to-zero and denormals-are-zero, as Embree asks, for the lifetime of the object.
class ScopedFlushDenormals {
 public:
  ScopedFlushDenormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040u); }
  ~ScopedFlushDenormals() { _mm_setcsr(saved_); }
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  unsigned saved_;
};

// A fixed set of threads that, with the caller, run fn(ctx, band) for every band of a job. Bands
// are handed out by an atomic counter; run() returns when all are done. Allocates only when built.
class BandPool {
 public:
  using Fn = void (*)(const void* ctx, int band);

  explicit BandPool(int threads) {
    for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
  }
  ~BandPool() {
    {
      std::lock_guard lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }
  BandPool(const BandPool&) = delete;
  BandPool& operator=(const BandPool&) = delete;

  [[nodiscard]] int threads() const { return static_cast<int>(workers_.size()) + 1; }

  void run(Fn fn, const void* ctx, int bands) {
    std::lock_guard serial(run_m_);
    {
      std::lock_guard lock(m_);
      fn_ = fn;
      ctx_ = ctx;
      bands_ = bands;
      next_.store(0);
      busy_ = static_cast<int>(workers_.size());
      ++generation_;
    }
    wake_.notify_all();
    drain(fn, ctx, bands);
    std::unique_lock lock(m_);
    done_.wait(lock, [this] { return busy_ == 0; });
  }

 private:
  void drain(Fn fn, const void* ctx, int bands) {
    for (int b = next_.fetch_add(1); b < bands; b = next_.fetch_add(1)) fn(ctx, b);
  }
  void work() {
    const ScopedFlushDenormals ftz;
    std::uint64_t seen = 0;
    for (;;) {
      std::unique_lock lock(m_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      const Fn fn = fn_;
      const void* ctx = ctx_;
      const int bands = bands_;
      lock.unlock();
      drain(fn, ctx, bands);
      lock.lock();
      if (--busy_ == 0) done_.notify_one();
    }
  }

  std::mutex run_m_;  // one job at a time
  std::mutex m_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  Fn fn_ = nullptr;
  const void* ctx_ = nullptr;
  int bands_ = 0;
  int busy_ = 0;
  std::atomic<int> next_{0};
};

template <class Job, void (*F)(const Job&, int)>
void trampoline(const void* ctx, int band) {
  F(*static_cast<const Job*>(ctx), band);
}

// ---- validation ----

Status check_mesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    return Status::error(what + ": empty mesh (" + std::to_string(mesh.vertices.size()) +
                         " vertices, " + std::to_string(mesh.triangles.size()) + " triangles)");
  }
  const int n = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite())
      return Status::error(what + ": vertex " + std::to_string(i) + " is not finite");
  }
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int j = mesh.triangles[i][k];
      if (j < 0 || j >= n) {
        return Status::error(what + ": triangle " + std::to_string(i) + " has vertex index " +
                             std::to_string(j) + " outside 0.." + std::to_string(n - 1));
      }
    }
  }
  return Status::ok();
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// What is wrong with pose X, or nullptr (checks allocate nothing when the pose is good).
const char* pose_problem(const Eigen::Isometry3d& X) {
  if (!X.matrix().allFinite()) return "is not finite";
  const Eigen::Matrix3d R = X.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0) {
    return "is not a rigid transform (rotation not orthonormal)";
  }
  return nullptr;
}

}  // namespace

Status check_pose(const Eigen::Isometry3d& X, const std::string& what) {
  const char* problem = pose_problem(X);
  return problem ? Status::error(what + " " + problem) : Status::ok();
}

Status check_camera(const Camera& camera) {
  const auto cam = [&] { return "camera " + quoted(camera.name); };
  const CameraIntrinsics& k = camera.intrinsics;
  if (k.width <= 0 || k.height <= 0 || k.width > kMaxImageSide || k.height > kMaxImageSide) {
    return Status::error(cam() + ": image size " + std::to_string(k.width) + "x" +
                         std::to_string(k.height) + " must be positive and at most " +
                         std::to_string(kMaxImageSide) + " a side");
  }
  if (!std::isfinite(k.fx) || !std::isfinite(k.fy) || k.fx <= 0 || k.fy <= 0) {
    return Status::error(cam() + ": focal lengths fx=" + fmt(k.fx) + " fy=" + fmt(k.fy) +
                         " must be finite and positive");
  }
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy))
    return Status::error(cam() + ": principal point is not finite");
  const char* problem = pose_problem(camera.X_WCam);
  return problem ? Status::error(cam() + ": pose X_WCam " + problem) : Status::ok();
}

Status DepthNoise::check() const {
  const auto bad = [](const char* name, double v, const char* must) {
    return Status::error(std::string("depth noise: ") + name + " = " + fmt(v) + " must be " + must);
  };
  // NaN fails every comparison, so each test also rejects it.
  const auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!nonneg(axial_a)) return bad("axial_a", axial_a, "finite and >= 0");
  if (!nonneg(axial_b)) return bad("axial_b", axial_b, "finite and >= 0");
  if (!(std::isfinite(grazing_max_factor) && grazing_max_factor >= 1))
    return bad("grazing_max_factor", grazing_max_factor, "finite and >= 1");
  if (!nonneg(lateral_px)) return bad("lateral_px", lateral_px, "finite and >= 0");
  if (!nonneg(edge_threshold)) return bad("edge_threshold", edge_threshold, "finite and >= 0");
  if (!(edge_dropout >= 0 && edge_dropout <= 1))
    return bad("edge_dropout", edge_dropout, "in [0, 1]");
  if (!nonneg(min_depth)) return bad("min_depth", min_depth, "finite and >= 0");
  if (!(std::isfinite(max_depth) && max_depth > min_depth))
    return bad("max_depth", max_depth, "finite and > min_depth");
  if (!nonneg(depth_unit) || (depth_unit > 0 && max_depth / depth_unit > 0x1p24))
    return bad("depth_unit", depth_unit, "0 or in [max_depth / 2^24, inf)");
  return Status::ok();
}

// ---- the scene ----

// What a hit on a top-level instance means: the label (dynamic bodies) and the rotation taking the
// instance's object-space normals to world (identity for the static instance).
struct InstanceInfo {
  bool is_static = false;
  Label label = Label::kBackground;
  float R_WB[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
};

struct BodyRecord {
  std::string name;
  Label label;
  bool dynamic;
  unsigned geom_id;            // in the static scene (static) or the top scene (dynamic)
  RTCScene child = nullptr;    // dynamic: the body-frame BVH
  RTCGeometry inst = nullptr;  // dynamic: its instance
  Eigen::Isometry3d X_WB;
};

struct DepthScene::Impl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  RTCScene statics = nullptr;
  RTCGeometry static_inst = nullptr;
  unsigned static_inst_id = RTC_INVALID_GEOMETRY_ID;
  bool static_dirty = false;
  bool dirty = true;
  int static_builds = 0;
  std::vector<BodyRecord> bodies;
  std::vector<Label> static_labels;     // by geometry id in `statics`
  std::vector<InstanceInfo> instances;  // by geometry id in `top`
  std::string last_embree_error;
  std::unique_ptr<BandPool> pool;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    pool.reset();
    if (top) rtcReleaseScene(top);
    for (auto& b : bodies) {
      if (b.inst) rtcReleaseGeometry(b.inst);
      if (b.child) rtcReleaseScene(b.child);
    }
    if (static_inst) rtcReleaseGeometry(static_inst);
    if (statics) rtcReleaseScene(statics);
    if (device) rtcReleaseDevice(device);
  }

  // Ok, or the pending Embree error with what was being done.
  Status embree_status(const std::string& what) {
    const RTCError e = rtcGetDeviceError(device);
    if (e == RTC_ERROR_NONE) return Status::ok();
    return Status::error(what + ": Embree error " + std::to_string(static_cast<int>(e)) + " (" +
                         last_embree_error + ")");
  }

  // A triangle geometry with `mesh`'s vertices mapped by X (world for static, identity for
  // dynamic).
  RTCGeometry make_triangles(const TriangleMesh& mesh, const Eigen::Isometry3d& X) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) return nullptr;
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
    auto* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                mesh.triangles.size()));
    if (!vb || !ib) {
      rtcReleaseGeometry(g);
      return nullptr;
    }
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Eigen::Vector3f p = (X * mesh.vertices[i].cast<double>()).cast<float>();
      std::memcpy(vb + 3 * i, p.data(), 3 * sizeof(float));
    }
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcCommitGeometry(g);
    return g;
  }

  // Registers a top-level instance's meaning under its geometry id.
  void set_instance(unsigned id, bool is_static, Label label, const Eigen::Isometry3d& X_WB) {
    if (instances.size() <= id) instances.resize(id + 1);
    InstanceInfo& info = instances[id];
    info.is_static = is_static;
    info.label = label;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) info.R_WB[3 * r + c] = static_cast<float>(X_WB.linear()(r, c));
    }
  }
};

namespace {

void set_instance_transform(RTCGeometry inst, const Eigen::Isometry3d& X_WB) {
  float xfm[12];  // column-major 3×4: the rotation's columns, then the translation
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) xfm[3 * c + r] = static_cast<float>(X_WB.matrix()(r, c));
  }
  rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(inst);
}

void on_embree_error(void* user, RTCError, const char* message) {
  static_cast<DepthScene::Impl*>(user)->last_embree_error = message ? message : "";
}

const Status kNotInitialised = Status::error("DepthScene is not initialised; call init()");

}  // namespace

DepthScene::DepthScene() = default;
DepthScene::~DepthScene() = default;
DepthScene::DepthScene(DepthScene&&) noexcept = default;
DepthScene& DepthScene::operator=(DepthScene&&) noexcept = default;

Status DepthScene::init(const DepthSceneOptions& options) try {
  impl_.reset();
  if (options.threads < 1)
    return Status::error("DepthScene::init: threads = " + std::to_string(options.threads) +
                         " must be >= 1");
  auto impl = std::make_unique<Impl>();
  impl->device =
      rtcNewDevice(options.embree_config.empty() ? nullptr : options.embree_config.c_str());
  if (!impl->device) {
    return Status::error("DepthScene::init: Embree rejected device configuration '" +
                         options.embree_config + "' (error " +
                         std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  }
  rtcSetDeviceErrorFunction(impl->device, on_embree_error, impl.get());
  impl->top = rtcNewScene(impl->device);
  impl->statics = rtcNewScene(impl->device);
  PIVOT_RETURN_IF_ERROR(impl->embree_status("DepthScene::init"));
  rtcSetSceneFlags(impl->top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(impl->top, RTC_BUILD_QUALITY_LOW);
  rtcSetSceneBuildQuality(impl->statics, RTC_BUILD_QUALITY_HIGH);
  impl->pool = std::make_unique<BandPool>(options.threads);
  impl_ = std::move(impl);
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("DepthScene::init: ") + e.what());
}

Status DepthScene::add_static(const Body& body, BodyId* id) try {
  if (!impl_) return kNotInitialised;
  const std::string what = "add_static: body " + quoted(body.name);
  PIVOT_RETURN_IF_ERROR(check_mesh(body.mesh, what));
  PIVOT_RETURN_IF_ERROR(check_pose(body.X_WB, what + ": pose X_WB"));
  Impl& s = *impl_;
  RTCGeometry g = s.make_triangles(body.mesh, body.X_WB);
  if (!g) return s.embree_status(what);
  const unsigned gid = rtcAttachGeometry(s.statics, g);
  rtcReleaseGeometry(g);
  PIVOT_RETURN_IF_ERROR(s.embree_status(what));
  if (s.static_labels.size() <= gid) s.static_labels.resize(gid + 1);
  s.static_labels[gid] = body.label;
  s.bodies.push_back({body.name, body.label, false, gid, nullptr, nullptr, body.X_WB});
  s.static_dirty = s.dirty = true;
  if (id) *id = static_cast<BodyId>(s.bodies.size() - 1);
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("add_static: ") + e.what());
}

Status DepthScene::add_dynamic(const Body& body, BodyId* id) try {
  if (!impl_) return kNotInitialised;
  const std::string what = "add_dynamic: body " + quoted(body.name);
  PIVOT_RETURN_IF_ERROR(check_mesh(body.mesh, what));
  PIVOT_RETURN_IF_ERROR(check_pose(body.X_WB, what + ": pose X_WB"));
  Impl& s = *impl_;
  // The body-frame BVH, built once.
  RTCScene child = rtcNewScene(s.device);
  if (!child) return s.embree_status(what);
  rtcSetSceneBuildQuality(child, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry g = s.make_triangles(body.mesh, Eigen::Isometry3d::Identity());
  if (!g) {
    rtcReleaseScene(child);
    return s.embree_status(what);
  }
  rtcAttachGeometry(child, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(child);
  // Its instance in the top-level scene.
  RTCGeometry inst = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_INSTANCE);
  if (inst) {
    rtcSetGeometryInstancedScene(inst, child);
    set_instance_transform(inst, body.X_WB);
  }
  const unsigned gid = inst ? rtcAttachGeometry(s.top, inst) : RTC_INVALID_GEOMETRY_ID;
  Status st = s.embree_status(what);
  if (!st.is_ok() || gid == RTC_INVALID_GEOMETRY_ID) {
    if (inst) rtcReleaseGeometry(inst);
    rtcReleaseScene(child);
    return st.is_ok() ? Status::error(what + ": Embree could not create the instance") : st;
  }
  s.set_instance(gid, false, body.label, body.X_WB);
  s.bodies.push_back({body.name, body.label, true, gid, child, inst, body.X_WB});
  s.dirty = true;
  if (id) *id = static_cast<BodyId>(s.bodies.size() - 1);
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("add_dynamic: ") + e.what());
}

Status DepthScene::set_pose(BodyId id, const Eigen::Isometry3d& X_WB) {
  if (!impl_) return kNotInitialised;
  Impl& s = *impl_;
  if (id < 0 || id >= static_cast<int>(s.bodies.size())) {
    return Status::error("set_pose: unknown body id " + std::to_string(id) + " (the scene has " +
                         std::to_string(s.bodies.size()) + " bodies)");
  }
  BodyRecord& b = s.bodies[static_cast<std::size_t>(id)];
  // Messages are built only on failure: a good call allocates nothing.
  const auto what = [&] {
    return "set_pose: body " + std::to_string(id) + " (" + quoted(b.name) + ")";
  };
  if (!b.dynamic) return Status::error(what() + " is static");
  if (const char* problem = pose_problem(X_WB))
    return Status::error(what() + ": pose X_WB " + problem);
  set_instance_transform(b.inst, X_WB);
  s.set_instance(b.geom_id, false, b.label, X_WB);
  b.X_WB = X_WB;
  s.dirty = true;
  const RTCError e = rtcGetDeviceError(s.device);
  if (e == RTC_ERROR_NONE) return Status::ok();
  return Status::error(what() + ": Embree error " + std::to_string(static_cast<int>(e)) + " (" +
                       s.last_embree_error + ")");
}

Status DepthScene::commit() try {
  if (!impl_) return kNotInitialised;
  Impl& s = *impl_;
  if (s.static_dirty) {
    // The static BVH: built on the first commit, again only when a static body was added.
    rtcCommitScene(s.statics);
    ++s.static_builds;
    if (!s.static_inst) {
      s.static_inst = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_INSTANCE);
      if (!s.static_inst) return s.embree_status("commit: static instance");
      rtcSetGeometryInstancedScene(s.static_inst, s.statics);
      s.static_inst_id = rtcAttachGeometry(s.top, s.static_inst);
      s.set_instance(s.static_inst_id, true, Label::kBackground, Eigen::Isometry3d::Identity());
    }
    set_instance_transform(s.static_inst, Eigen::Isometry3d::Identity());
    s.static_dirty = false;
  }
  rtcCommitScene(s.top);
  PIVOT_RETURN_IF_ERROR(s.embree_status("commit"));
  s.dirty = false;
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("commit: ") + e.what());
}

Status DepthScene::set_threads(int threads) try {
  if (!impl_) return kNotInitialised;
  if (threads < 1)
    return Status::error("set_threads: threads = " + std::to_string(threads) + " must be >= 1");
  auto pool = std::make_unique<BandPool>(threads);  // the old pool stays if this throws
  impl_->pool = std::move(pool);
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("set_threads: ") + e.what());
}

bool DepthScene::committed() const { return impl_ && !impl_->dirty; }
int DepthScene::threads() const { return impl_ && impl_->pool ? impl_->pool->threads() : 0; }
int DepthScene::body_count() const { return impl_ ? static_cast<int>(impl_->bodies.size()) : 0; }
int DepthScene::static_builds() const { return impl_ ? impl_->static_builds : 0; }

// ---- rendering ----

namespace {

// Everything a band of rows needs, read-only while the bands run (the image buffers aside).
struct RenderJob {
  RTCScene top;
  const InstanceInfo* instances;
  const Label* static_labels;
  int w, h;
  float org[3];
  float c0[3], c1[3], c2[3];  // columns of R_WCam: image x, image y and the optical axis in W
  float cx, cy, inv_fx, inv_fy;
  bool noisy;
  float lateral_px, axial_a, axial_b, grazing_max, unit, min_depth, max_depth, edge_threshold,
      edge_dropout;
  std::uint64_t key, edge_key;
  float* depth;
  float* depth_exact;
  Label* labels;
};

// A 4×4 tile of rays as one Embree packet, with each lane's random stream.
struct Tile {
  RTCRayHit16 rh;
  alignas(64) int valid[16];
  PixelRng rng[16];
};

// Lane i's pixel offset in the tile, row-major.
constexpr std::array<int, 16> lane_offsets(bool v) {
  std::array<int, 16> a{};
  for (int i = 0; i < 16; ++i) a[i] = v ? i / kTileW : i % kTileW;
  return a;
}
constexpr std::array<int, 16> kLaneU = lane_offsets(false);
constexpr std::array<int, 16> kLaneV = lane_offsets(true);
static_assert(kTileW * kTileH == 16);

// The tile at (u0, v0): rays from the camera centre through the pixel centres (moved by lateral
// noise), z = 1 in the camera frame; lanes outside the image are marked invalid.
void setup_tile(const RenderJob& job, int u0, int v0, Tile& t) {
  alignas(64) float px[16], py[16];
  for (int i = 0; i < 16; ++i) {
    t.valid[i] = (u0 + kLaneU[i] < job.w && v0 + kLaneV[i] < job.h) ? -1 : 0;
    px[i] = static_cast<float>(u0 + kLaneU[i]) + 0.5f;
    py[i] = static_cast<float>(v0 + kLaneV[i]) + 0.5f;
  }
  if (job.noisy) {
    for (int i = 0; i < 16; ++i) {
      const std::size_t idx = static_cast<std::size_t>(v0 + kLaneV[i]) * job.w + (u0 + kLaneU[i]);
      t.rng[i] = PixelRng(job.key, t.valid[i] ? idx : 0);
    }
    if (job.lateral_px > 0) {
      for (int i = 0; i < 16; ++i) {
        px[i] += job.lateral_px * t.rng[i].normal();
        py[i] += job.lateral_px * t.rng[i].normal();
      }
    }
  }
  RTCRay16& r = t.rh.ray;
  for (int i = 0; i < 16; ++i) {
    const float x = (px[i] - job.cx) * job.inv_fx, y = (py[i] - job.cy) * job.inv_fy;
    r.dir_x[i] = job.c2[0] + x * job.c0[0] + y * job.c1[0];
    r.dir_y[i] = job.c2[1] + x * job.c0[1] + y * job.c1[1];
    r.dir_z[i] = job.c2[2] + x * job.c0[2] + y * job.c1[2];
  }
  for (int i = 0; i < 16; ++i) {
    r.org_x[i] = job.org[0];
    r.org_y[i] = job.org[1];
    r.org_z[i] = job.org[2];
    r.tnear[i] = 0.0f;
    r.tfar[i] = std::numeric_limits<float>::infinity();
    r.time[i] = 0.0f;
    r.mask[i] = 0xFFFFFFFFu;
    r.id[i] = static_cast<unsigned>(i);
    r.flags[i] = 0;
    t.rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    t.rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
}

// Writes the tile's valid pixels from its hits, in phases over the 16 lanes so that independent
// lanes overlap: labels and exact depth; then, with noise, incidence and sigma, one N(0, 1) per
// lane, and axial noise, range and quantisation.
void finish_tile(const RenderJob& job, int u0, int v0, Tile& t) {
  const RTCRay16& r = t.rh.ray;
  const RTCHit16& h = t.rh.hit;
  float* const depth = job.depth;
  float* const exact = job.depth_exact;
  Label* const labels = job.labels;
  alignas(64) float z[16];
  alignas(64) bool hit[16];
  const InstanceInfo* inst[16];
  for (int i = 0; i < 16; ++i) {
    hit[i] = t.valid[i] && h.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    z[i] = hit[i] ? r.tfar[i] : 0.0f;  // the direction's camera-frame z is 1, so t is the depth
    inst[i] = hit[i] ? &job.instances[h.instID[0][i]] : nullptr;
    if (t.valid[i]) {
      const std::size_t idx = static_cast<std::size_t>(v0 + kLaneV[i]) * job.w + (u0 + kLaneU[i]);
      labels[idx] = !hit[i]              ? Label::kBackground
                    : inst[i]->is_static ? job.static_labels[h.geomID[i]]
                                         : inst[i]->label;
      exact[idx] = z[i];
      depth[idx] = z[i];
    }
  }
  if (!job.noisy) return;
  alignas(64) float sigma[16], g[16], out[16];
  for (int i = 0; i < 16; ++i) {
    sigma[i] = 0.0f;
    if (!hit[i]) continue;
    // Incidence: Embree's object-space normal rotated to W (the static instance is the identity).
    float nx = h.Ng_x[i], ny = h.Ng_y[i], nz = h.Ng_z[i];
    if (!inst[i]->is_static) {
      const float* R = inst[i]->R_WB;
      const float gx = nx, gy = ny, gz = nz;
      nx = R[0] * gx + R[1] * gy + R[2] * gz;
      ny = R[3] * gx + R[4] * gy + R[5] * gz;
      nz = R[6] * gx + R[7] * gy + R[8] * gz;
    }
    const float nd = nx * r.dir_x[i] + ny * r.dir_y[i] + nz * r.dir_z[i];
    const float nn = nx * nx + ny * ny + nz * nz;
    const float dd = r.dir_x[i] * r.dir_x[i] + r.dir_y[i] * r.dir_y[i] + r.dir_z[i] * r.dir_z[i];
    const float inv_cos = std::sqrt(nn * dd) / std::abs(nd);  // NaN or inf clip to grazing_max
    const float factor = inv_cos < job.grazing_max ? inv_cos : job.grazing_max;
    sigma[i] = (job.axial_a + job.axial_b * z[i] * z[i]) * factor;
  }
  for (int i = 0; i < 16; ++i) g[i] = hit[i] ? t.rng[i].normal() : 0.0f;
  for (int i = 0; i < 16; ++i) {
    const float zn = z[i] + sigma[i] * g[i];
    const bool in_range = hit[i] && zn > 0 && zn >= job.min_depth && zn <= job.max_depth;
    // Round to the nearest unit: 0 < zn / unit <= 2^24 in range (DepthNoise::check), so truncation
    // works.
    const float zc = in_range ? zn : 0.0f;
    const float q =
        job.unit > 0
            ? job.unit * static_cast<float>(static_cast<std::int32_t>(zc / job.unit + 0.5f))
            : zc;
    out[i] = in_range && q > 0 ? q : 0.0f;
  }
  for (int i = 0; i < 16; ++i) {
    if (t.valid[i])
      depth[static_cast<std::size_t>(v0 + kLaneV[i]) * job.w + (u0 + kLaneU[i])] = out[i];
  }
}

// Casts lane i of the tile alone with rtcIntersect1 and writes its hit back into the lane.
void intersect_lane(RTCScene scene, RTCIntersectContext& ctx, Tile& t, int i) {
  RTCRay16& r = t.rh.ray;
  RTCHit16& h = t.rh.hit;
  RTCRayHit one;
  one.ray = {r.org_x[i], r.org_y[i], r.org_z[i], r.tnear[i], r.dir_x[i], r.dir_y[i],
             r.dir_z[i], r.time[i],  r.tfar[i],  r.mask[i],  r.id[i],    r.flags[i]};
  one.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  one.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &ctx, &one);
  r.tfar[i] = one.ray.tfar;
  h.Ng_x[i] = one.hit.Ng_x;
  h.Ng_y[i] = one.hit.Ng_y;
  h.Ng_z[i] = one.hit.Ng_z;
  h.geomID[i] = one.hit.geomID;
  h.instID[0][i] = one.hit.instID[0];
}

// One band of kTileH rows: 16-ray packets (rtcIntersect16), or, as the reference, the same rays
// one rtcIntersect1 at a time. Ray set-up and pixel finishing are shared, so both give one image.
template <bool kPackets>
void cast_band(const RenderJob& job, int band) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (kPackets) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  Tile t;
  const int v0 = band * kTileH;
  for (int u0 = 0; u0 < job.w; u0 += kTileW) {
    setup_tile(job, u0, v0, t);
    if (kPackets) {
      rtcIntersect16(t.valid, job.top, &ctx, &t.rh);
    } else {
      for (int i = 0; i < 16; ++i) {
        if (t.valid[i]) intersect_lane(job.top, ctx, t, i);
      }
    }
    finish_tile(job, u0, v0, t);
  }
}

// Edge dropout over one band: reads only depth_exact, so bands may run in any order.
void drop_edges_band(const RenderJob& job, int band) {
  for (int v = band * kTileH; v < std::min(job.h, (band + 1) * kTileH); ++v) {
    for (int u = 0; u < job.w; ++u) {
      const std::size_t idx = static_cast<std::size_t>(v) * job.w + u;
      if (job.depth[idx] == 0.0f) continue;
      const float z = job.depth_exact[idx];
      const auto jump = [&](std::size_t n) {
        const float zn = job.depth_exact[n];
        return zn == 0.0f || std::abs(zn - z) > job.edge_threshold;
      };
      const bool edge = (u > 0 && jump(idx - 1)) || (u + 1 < job.w && jump(idx + 1)) ||
                        (v > 0 && jump(idx - job.w)) || (v + 1 < job.h && jump(idx + job.w));
      if (edge && pixel_uniform(job.edge_key, idx) < job.edge_dropout) job.depth[idx] = 0.0f;
    }
  }
}

// Checks the inputs, sizes `out` and fills the job. Takes two numbers from rng.
Status prepare(const DepthScene::Impl* s, const Camera& camera, const DepthNoise& noise,
               std::mt19937& rng, DepthImage& out, RenderJob& job, const char* fn) {
  // Messages are built only on failure, so a good call allocates nothing.
  if (!s) return kNotInitialised;
  if (s->dirty)
    return Status::error(std::string(fn) + ": the scene has uncommitted changes; call commit()");
  if (Status st = check_camera(camera); !st.is_ok()) return st.with_context(fn);
  if (Status st = noise.enabled ? noise.check() : Status::ok(); !st.is_ok())
    return st.with_context(fn);
  const CameraIntrinsics& k = camera.intrinsics;
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  out.width = k.width;
  out.height = k.height;
  out.depth.resize(n);
  out.depth_exact.resize(n);
  out.labels.resize(n);
  const std::uint64_t seed =
      (static_cast<std::uint64_t>(rng()) << 32) | static_cast<std::uint64_t>(rng());
  job.top = s->top;
  job.instances = s->instances.data();
  job.static_labels = s->static_labels.data();
  job.w = k.width;
  job.h = k.height;
  const Eigen::Matrix3d& R = camera.X_WCam.linear();
  for (int i = 0; i < 3; ++i) {
    job.org[i] = static_cast<float>(camera.X_WCam.translation()[i]);
    job.c0[i] = static_cast<float>(R(i, 0));
    job.c1[i] = static_cast<float>(R(i, 1));
    job.c2[i] = static_cast<float>(R(i, 2));
  }
  job.cx = static_cast<float>(k.cx);
  job.cy = static_cast<float>(k.cy);
  job.inv_fx = static_cast<float>(1.0 / k.fx);
  job.inv_fy = static_cast<float>(1.0 / k.fy);
  job.noisy = noise.enabled;
  job.lateral_px = static_cast<float>(noise.lateral_px);
  job.axial_a = static_cast<float>(noise.axial_a);
  job.axial_b = static_cast<float>(noise.axial_b);
  job.grazing_max = static_cast<float>(noise.grazing_max_factor);
  job.unit = static_cast<float>(noise.depth_unit);
  job.min_depth = static_cast<float>(noise.min_depth);
  job.max_depth = static_cast<float>(noise.max_depth);
  job.edge_threshold = static_cast<float>(noise.edge_threshold);
  job.edge_dropout = static_cast<float>(noise.edge_dropout);
  job.key = mix64(seed ^ mix64(hash_name(camera.name)));
  job.edge_key = mix64(job.key ^ 0xD1B54A32D192ED03ull);
  job.depth = out.depth.data();
  job.depth_exact = out.depth_exact.data();
  job.labels = out.labels.data();
  return Status::ok();
}

int band_count(const RenderJob& job) { return (job.h + kTileH - 1) / kTileH; }

}  // namespace

Status render_depth(const DepthScene& scene, const Camera& camera, const DepthNoise& noise,
                    std::mt19937& rng, DepthImage& out) try {
  RenderJob job;
  PIVOT_RETURN_IF_ERROR(prepare(scene.impl_.get(), camera, noise, rng, out, job, "render_depth"));
  const ScopedFlushDenormals ftz;
  BandPool& pool = *scene.impl_->pool;
  pool.run(trampoline<RenderJob, cast_band<true>>, &job, band_count(job));
  if (job.noisy && job.edge_dropout > 0)
    pool.run(trampoline<RenderJob, drop_edges_band>, &job, band_count(job));
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("render_depth: ") + e.what());
}

Status render_depth_single_ray(const DepthScene& scene, const Camera& camera,
                               const DepthNoise& noise, std::mt19937& rng, DepthImage& out) try {
  RenderJob job;
  PIVOT_RETURN_IF_ERROR(
      prepare(scene.impl_.get(), camera, noise, rng, out, job, "render_depth_single_ray"));
  const ScopedFlushDenormals ftz;
  for (int b = 0; b < band_count(job); ++b) cast_band<false>(job, b);
  if (job.noisy && job.edge_dropout > 0) {
    for (int b = 0; b < band_count(job); ++b) drop_edges_band(job, b);
  }
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("render_depth_single_ray: ") + e.what());
}

}  // namespace pivot::sim
