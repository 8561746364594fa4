// libtorch's fp32 eval-mode forward of the precondition model (default widths, random weights with
// calibrated batch norm) at batch 1, 16, 256 and 1024, in samples per second, measured two ways
// side by side, each in a child process of its own (some settings only act before torch starts).
//
// - stock: torch as it comes: 2 intra-op threads, the BLAS's own threading, glibc's malloc.
// - fair: OPENBLAS_NUM_THREADS=1 in the environment before the process starts; glibc's mmap
//   threshold at its 32 MiB maximum, mmap off for larger blocks (M_MMAP_MAX 0) and the trim
//   threshold at 1 GiB, so activations are reused from the heap instead of being mapped, zeroed
//   and unmapped on every call; torch::set_num_threads(2).
//
// Both run with ATEN_CPU_CAPABILITY=avx512 where the CPU has it (torch's best kernels; it
// defaults to AVX2). Times cover the network forward only: the points, indices and tensors are
// built beforehand (the engine's timings include its sampling and grouping).
//
// Usage: bench_libtorch [--trials N] [--batches 1,16,256,1024] [--modes stock,fair]
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "pivot/train/synthetic.hpp"
#include "pivot/train/torch_model.hpp"

namespace {

using namespace pivot;

std::string capability_line() {
  std::istringstream in(torch::show_config());
  for (std::string line; std::getline(in, line);) {
    if (line.find("CPU capability usage") != std::string::npos)
      return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

std::vector<train::NetInput> inputs_for(const inference::ModelConfig& c, int count) {
  train::SyntheticOptions o;
  o.seed = 3;
  o.params_per_scene = 4;
  o.scenes = (count + 3) / 4;
  const std::vector<train::Sample> samples = train::make_synthetic_samples(o);
  std::vector<train::NetInput> out(static_cast<std::size_t>(count));
  std::mt19937_64 rng(4);
  for (int i = 0; i < count; ++i) train::prepare_input(samples[i], c, rng, out[i]);
  return out;
}

// The measurement, in the child process.
int run_child(const std::string& mode, int trials, const std::vector<int>& batches) {
  if (mode == "fair") {
    // glibc caps the mmap threshold at 32 MiB; M_MMAP_MAX 0 keeps larger blocks on the heap too.
    const bool ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) && mallopt(M_TRIM_THRESHOLD, 1 << 30) &&
                    mallopt(M_MMAP_MAX, 0);
    if (!ok) std::fprintf(stderr, "bench_libtorch: mallopt refused a setting\n");
  }
  torch::set_num_threads(2);
  const inference::ModelConfig config;
  const int most = *std::max_element(batches.begin(), batches.end());
  const std::vector<train::NetInput> inputs = inputs_for(config, most);
  torch::manual_seed(1);
  train::PointNet net(config);
  net->randomize(2, train::make_batch(inputs, 0, std::min(most, 64), config));
  const char* blas = std::getenv("OPENBLAS_NUM_THREADS");
  std::printf("%s: torch %d threads, CPU capability %s, OPENBLAS_NUM_THREADS=%s, mallopt %s\n",
              mode.c_str(), torch::get_num_threads(), capability_line().c_str(),
              blas ? blas : "(unset)", mode == "fair" ? "raised" : "default");
  torch::InferenceMode guard;
  for (int b : batches) {
    const train::BatchTensors t = train::make_batch(inputs, 0, static_cast<std::size_t>(b), config);
    (void)net->forward(t);  // warm-up
    std::vector<double> rates;
    for (int k = 0; k < trials; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const torch::Tensor logit = net->forward(t).logit;
      (void)logit.sum().item<float>();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates.push_back(b / s);
    }
    std::sort(rates.begin(), rates.end());
    std::printf("RESULT %s batch %d %.1f samples/s (median of %d)\n", mode.c_str(), b,
                rates[rates.size() / 2], trials);
    std::fflush(stdout);
  }
  return 0;
}

// Runs this program as a child in `mode` with the environment the mode wants; returns its output.
std::string spawn(const char* self, const std::string& mode, int trials,
                  const std::string& batches) {
  int fd[2];
  if (pipe(fd) != 0) return "";
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fd[1], 1);
    close(fd[0]);
    if (mode == "fair")
      setenv("OPENBLAS_NUM_THREADS", "1", 1);
    else
      unsetenv("OPENBLAS_NUM_THREADS");
    if (__builtin_cpu_supports("avx512f")) setenv("ATEN_CPU_CAPABILITY", "avx512", 1);
    const std::string t = std::to_string(trials);
    execl(self, self, "--child", mode.c_str(), "--trials", t.c_str(), "--batches", batches.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fd[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) {
    out.append(buf, static_cast<std::size_t>(n));
    std::fwrite(buf, 1, static_cast<std::size_t>(n), stdout);
    std::fflush(stdout);
  }
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return out;
}

double rate_of(const std::string& out, const std::string& mode, int batch) {
  const std::string key = "RESULT " + mode + " batch " + std::to_string(batch) + " ";
  const std::size_t at = out.find(key);
  return at == std::string::npos ? 0.0 : std::atof(out.c_str() + at + key.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::string child, batch_list = "1,16,256,1024", modes = "stock,fair";
  int trials = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--child"))
      child = argv[i + 1];
    else if (!std::strcmp(argv[i], "--trials"))
      trials = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--modes"))
      modes = argv[i + 1];
    else if (!std::strcmp(argv[i], "--batches"))
      batch_list = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_libtorch: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  std::vector<int> batches;
  std::stringstream ss(batch_list);
  for (std::string item; std::getline(ss, item, ',');)
    batches.push_back(std::max(1, std::atoi(item.c_str())));
  if (!child.empty()) return run_child(child, trials, batches);
  std::printf("libtorch fp32 eval forward, default precondition model (about 290 MFLOP/sample)\n");
  const bool want_stock = modes.find("stock") != std::string::npos;
  const bool want_fair = modes.find("fair") != std::string::npos;
  const std::string stock = want_stock ? spawn("/proc/self/exe", "stock", trials, batch_list) : "";
  const std::string fair = want_fair ? spawn("/proc/self/exe", "fair", trials, batch_list) : "";
  std::printf(
      "\n| batch | stock samples/s | fair samples/s | fair / stock |\n| --- | --- | --- | --- |\n");
  for (int b : batches) {
    const double s = rate_of(stock, "stock", b), f = rate_of(fair, "fair", b);
    std::printf("| %d | %.1f | %.1f | %.2f |\n", b, s, f, s > 0 ? f / s : 0.0);
  }
  return 0;
}
