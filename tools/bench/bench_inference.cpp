// The precondition engine's speed: the machine's FMA peak (register-only loops, AVX2 and AVX-512,
// 1 and 2 threads), then samples/s for every kernel path at batch 1, 16, 256, 1024 (each sample
// its own scene, as a batched libtorch forward computes) and the planner's case (one scene, many
// parameters), with GFLOP/s (at the contract's FLOPs per sample) as a fraction of the peak. Random
// weights, default model, seeded scenes. See docs/benchmarks.md.
//
//   bench_inference [--threads 1,2] [--batches 1,16,256,1024]
//                   [--paths ref,avx2,avx512,avx512bf16,amx]
//                   [--planner 4096] [--trials 5] [--min-seconds 0.3] [--ref-max-batch 16]
#include <immintrin.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pivot/inference/engine.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using pivot::inference::Isa;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

std::vector<int> parse_ints(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) v.push_back(std::atoi(item.c_str()));
  return v;
}

// ---- FMA peak: independent accumulator chains (12 ymm of AVX2's 16 registers, 16 zmm of
// AVX-512's 32), enough to cover 4-cycle latency on 2 FMA ports; no memory traffic in the loop.

constexpr int kChainsAvx2 = 12;
constexpr int kChainsAvx512 = 16;

__attribute__((target("avx2,fma"))) double fma_loop_avx2(long iters) {
  __m256 acc[kChainsAvx2];
  const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
  for (int i = 0; i < kChainsAvx2; ++i) acc[i] = _mm256_set1_ps(static_cast<float>(i));
  for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < kChainsAvx2; ++i) acc[i] = _mm256_fmadd_ps(acc[i], a, b);
  }
  __m256 s = acc[0];
  for (int i = 1; i < kChainsAvx2; ++i) s = _mm256_add_ps(s, acc[i]);
  float out[8];
  _mm256_storeu_ps(out, s);
  return out[0];
}

__attribute__((target("avx512f"))) double fma_loop_avx512(long iters) {
  // Loads rather than set1 (GCC 12's set1 trips -Wuninitialized in its own header).
  float init[16 * 16 + 32];
  for (int i = 0; i < 16 * 16; ++i) init[i] = static_cast<float>(i / 16);
  for (int i = 0; i < 16; ++i) init[256 + i] = 0.999999f, init[272 + i] = 1e-7f;
  __m512 acc[16];
  const __m512 a = _mm512_loadu_ps(init + 256), b = _mm512_loadu_ps(init + 272);
  for (int i = 0; i < 16; ++i) acc[i] = _mm512_loadu_ps(init + 16 * i);
  for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) acc[i] = _mm512_fmadd_ps(acc[i], a, b);
  }
  __m512 s = acc[0];
  for (int i = 1; i < 16; ++i) s = _mm512_add_ps(s, acc[i]);
  float out[16];
  _mm512_storeu_ps(out, s);
  return out[0];
}

// GFLOP/s of `threads` threads each running the loop (2 flops per lane per FMA), best of 3.
double fma_peak(bool avx512, int threads, long iters = 20'000'000) {
  const int lanes = avx512 ? 16 : 8;
  double best = 0.0;
  for (int trial = 0; trial < 3; ++trial) {
    std::atomic<double> sink{0.0};
    const auto t0 = Clock::now();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&] {
        const double r = avx512 ? fma_loop_avx512(iters) : fma_loop_avx2(iters);
        sink.store(r);
      });
    }
    for (std::thread& t : pool) t.join();
    const double s = seconds_since(t0);
    const int chains = avx512 ? kChainsAvx512 : kChainsAvx2;
    best = std::max(best, 2.0 * lanes * chains * iters * threads / s / 1e9);
  }
  return best;
}

// ---- Engine timing ---------------------------------------------------------------------------

struct Samples {
  std::vector<float> object_xyz, env_xyz, params;
};

Samples make_samples(int n, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Samples s;
  for (int i = 0; i < n; ++i) {
    for (int p = 0; p < 256; ++p) {
      s.object_xyz.insert(s.object_xyz.end(), {0.05f * u(rng), 0.04f * u(rng), 0.06f * u(rng)});
      if (p % 2 == 0) {
        s.env_xyz.insert(s.env_xyz.end(), {0.3f * u(rng), 0.2f * u(rng), -0.06f});
      } else {
        s.env_xyz.insert(s.env_xyz.end(), {0.3f * u(rng), 0.15f, 0.15f * u(rng) + 0.09f});
      }
    }
    for (int k = 0; k < 12; ++k) s.params.push_back(0.1f * u(rng));
  }
  return s;
}

// Median over trials of samples/s, each trial repeating `call` for at least min_seconds.
template <typename F>
double rate(int samples_per_call, int trials, double min_seconds, F&& call) {
  call();  // warm-up
  std::vector<double> r;
  for (int t = 0; t < trials; ++t) {
    int calls = 0;
    const auto t0 = Clock::now();
    do {
      call();
      ++calls;
    } while (seconds_since(t0) < min_seconds);
    r.push_back(static_cast<double>(calls) * samples_per_call / seconds_since(t0));
  }
  return median(r);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pivot::inference;
  std::vector<int> threads = {1, 2}, batches = {1, 16, 256, 1024};
  std::vector<Isa> paths;
  int planner = 4096, trials = 5, ref_max_batch = 16;
  double min_seconds = 0.3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--threads" && has) {
      threads = parse_ints(argv[++i]);
    } else if (a == "--batches" && has) {
      batches = parse_ints(argv[++i]);
    } else if (a == "--paths" && has) {
      std::stringstream ss(argv[++i]);
      for (std::string item; std::getline(ss, item, ',');) {
        Isa isa;
        if (!parse_isa(item, &isa).is_ok()) {
          return std::fprintf(stderr, "bench_inference: unknown path %s\n", item.c_str()), 2;
        }
        paths.push_back(isa);
      }
    } else if (a == "--planner" && has) {
      planner = std::atoi(argv[++i]);
    } else if (a == "--trials" && has) {
      trials = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--min-seconds" && has) {
      min_seconds = std::atof(argv[++i]);
    } else if (a == "--ref-max-batch" && has) {
      ref_max_batch = std::atoi(argv[++i]);
    } else {
      return std::fprintf(stderr, "bench_inference: unknown option %s\n", a.c_str()), 2;
    }
  }
  if (paths.empty()) {
    for (Isa isa : {Isa::kReference, Isa::kAvx2, Isa::kAvx512, Isa::kAvx512Bf16, Isa::kAmx}) {
      if (isa_available(isa)) paths.push_back(isa);
    }
  }
  const bool tty = isatty(fileno(stderr));

  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  std::printf("load average at start: %.2f (%u hardware threads)\n", load[0],
              std::thread::hardware_concurrency());
  std::printf("FMA peak (register-only loop, GFLOP/s):\n");
  std::vector<double> peak_avx2(3, 0.0), peak_avx512(3, 0.0);
  for (int t : {1, 2}) {
    if (isa_available(Isa::kAvx2)) peak_avx2[t] = fma_peak(false, t);
    if (isa_available(Isa::kAvx512)) peak_avx512[t] = fma_peak(true, t);
    std::printf("  %d thread%s: AVX2 %.1f, AVX-512 %.1f\n", t, t > 1 ? "s" : "", peak_avx2[t],
                peak_avx512[t]);
  }

  std::shared_ptr<const Model> model;
  if (!Model::create(random_weights(ModelConfig{}, 1), &model).is_ok()) return 1;
  const double flops = model->flops_per_sample();
  std::printf("model: default config, %.1f MFLOP per sample\n\n", flops / 1e6);
  const int max_batch = std::max(planner, *std::max_element(batches.begin(), batches.end()));
  const Samples samples = make_samples(*std::max_element(batches.begin(), batches.end()), 7);
  const Samples planner_params = make_samples(1, 8);
  std::vector<float> q_many;
  {
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-0.1f, 0.1f);
    for (int i = 0; i < 12 * planner; ++i) q_many.push_back(u(rng));
  }
  std::vector<float> prob(max_batch);

  // FLOPs the engine executes per sample on the planner scene (distinct rows only, shared work
  // once per scene): per parameter, and per independent sample (all of its scene's work).
  double exec_param = 0.0, exec_sample = 0.0;
  {
    std::unique_ptr<Engine> e;
    if (!Engine::create(model, {Isa::kReference, 1, 1}, &e).is_ok() ||
        !e->set_scene(planner_params.object_xyz.data(), 256, planner_params.env_xyz.data(), 256)
             .is_ok()) {
      return 1;
    }
    const Engine::SceneRows rows = e->scene_rows();
    const double sa1 = 2.0 * (64 * 64 + 64 * 128), sa2 = 2.0 * (128 * 128 + 128 * 256);
    const double g = 2.0 * 128 * 128 * 128;
    const double sa3 = 32 * 2.0 * (256 * 256 + 256 * 512 + 512 * 1024);
    const double head = 2.0 * (1024 * 512 + 512 * 256 + 256);
    exec_param = rows.sa1_object * sa1 + 2.0 * 12 * 64 + g + rows.sa2 * sa2 + sa3 + head;
    exec_sample = exec_param + rows.sa1_env * sa1 +
                  2.0 * 64 * 4 * (rows.sa1_object + rows.sa1_env) + 2.0 * 128 * 3 * rows.sa2;
    std::printf(
        "planner scene: %d + %d distinct SA1 rows (object + environment) of 4096, %d SA2 "
        "rows of 1024; executed %.1f MFLOP per independent sample, %.1f per parameter of "
        "one scene\n\n",
        rows.sa1_object, rows.sa1_env, rows.sa2, exec_sample / 1e6, exec_param / 1e6);
  }

  std::printf(
      "| path | threads | case | batch | samples/s | contract GFLOP/s | executed GFLOP/s "
      "| executed of peak |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
  const int total = static_cast<int>(paths.size() * threads.size() * (batches.size() + 1));
  int done = 0;
  const auto start = Clock::now();
  for (Isa isa : paths) {
    for (int t : threads) {
      std::unique_ptr<Engine> e;
      const pivot::logs::Status st = Engine::create(model, {isa, t, max_batch}, &e);
      if (!st.is_ok()) {
        std::fprintf(stderr, "bench_inference: %s\n", st.message().c_str());
        return 1;
      }
      // The peak again right before this group (the machine may be shared): the fraction uses
      // this contemporaneous value.
      const bool use_avx2_peak = isa == Isa::kAvx2 || !isa_available(Isa::kAvx512);
      const double peak = fma_peak(!use_avx2_peak, t, 4'000'000);
      double load[3] = {0, 0, 0};
      getloadavg(load, 3);
      std::printf("| %s | %d | FMA peak now: %.1f GFLOP/s (load average %.1f) | | | | | |\n",
                  isa_name(isa), t, peak, load[0]);
      auto report = [&](const char* what, int batch, double r) {
        const double exec =
            r * (std::strcmp(what, "planner") == 0 ? exec_param : exec_sample) / 1e9;
        std::printf("| %s | %d | %s | %d | %.0f | %.1f | %.1f | %.0f%% |\n", isa_name(isa), t, what,
                    batch, r, r * flops / 1e9, exec, 100.0 * exec / peak);
        std::fflush(stdout);
      };
      auto progress = [&] {
        ++done;
        if (!tty) return;
        const double el = seconds_since(start);
        std::fprintf(stderr, "\r  %d/%d measurements, %.2f/s, ETA %.0f s   ", done, total,
                     done / el, (total - done) * el / done);
      };
      for (int batch : batches) {
        if (isa == Isa::kReference && batch > ref_max_batch) {
          progress();
          continue;
        }
        const double r = rate(batch, trials, min_seconds, [&] {
          if (!e->score_samples(samples.object_xyz.data(), samples.env_xyz.data(),
                                samples.params.data(), batch, prob.data())
                   .is_ok()) {
            std::abort();
          }
        });
        report("samples", batch, r);
        progress();
      }
      // Planner: one scene (set_scene counted) and many parameters.
      const int n_plan = isa == Isa::kReference ? std::min(planner, 64) : planner;
      const double r = rate(n_plan, trials, min_seconds, [&] {
        if (!e->set_scene(planner_params.object_xyz.data(), 256, planner_params.env_xyz.data(), 256)
                 .is_ok() ||
            !e->score(q_many.data(), n_plan, prob.data()).is_ok()) {
          std::abort();
        }
      });
      report("planner", n_plan, r);
      progress();
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  std::printf(
      "\ncontract GFLOP/s = samples/s x %.1f MFLOP (the network as the contract writes it); "
      "executed GFLOP/s = samples/s x the FLOPs the engine performs (row counts of the planner "
      "scene; the samples' scenes are drawn the same way); peak = the FMA peak of the path's ISA "
      "at that thread count (AVX-512 fp32 for ref, avx512bf16 and amx), measured again just before "
      "each group.\n",
      flops / 1e6);
  return 0;
}
