// Helpers of the server tests: a small model on disk, the `pivot-dds serve` process, and the
// in-process engine's results as the truth replies are compared with.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "pivot/dds/client.hpp"
#include "pivot/dds/scene_io.hpp"
#include "pivot/inference/engine.hpp"
#include "pivot/inference/weights.hpp"

namespace pivot::dds::testing {

// A small config (fast enough for thousands of requests on a loaded machine), same contract.
inline inference::ModelConfig small_config(bool dynamics) {
  inference::ModelConfig c;
  c.version = dynamics ? "serve-test-dyn" : "serve-test";
  c.sa1 = {32, 0.08f, 16, {16, 16, 32}};
  c.sa2 = {8, 0.20f, 16, {32, 32, 64}};
  c.sa3_mlp = {64, 64, 128};
  c.head = {64, 32};
  c.dynamics_head = dynamics;
  return c;
}

inline std::string scratch(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(PIVOT_TEST_SCRATCH_DIR) / "dds";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// Writes random weights for `config` and returns the path.
inline std::string write_model(const std::string& name, const inference::ModelConfig& config,
                               std::uint64_t seed) {
  const std::string path = scratch(name + ".pvw");
  const logs::Status st = inference::save_weights(inference::random_weights(config, seed), path);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return path;
}

inline TransportOptions loopback(int domain) {
  TransportOptions t;
  t.domain = domain;
  t.kind = TransportKind::kLoopback;
  return t;
}

// Sends SIGSTOP to child `pid` and waits until all its threads have stopped (waitpid reports a
// stopped child only then). Returns the milliseconds that took, or -1 if it exited instead.
inline double stop_and_wait(pid_t pid) {
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, SIGSTOP);
  int status = 0;
  while (waitpid(pid, &status, WUNTRACED) == pid)
    if (WIFSTOPPED(status))
      return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
          .count();
  return -1;
}

// `pivot-dds serve` in a child process, its output in a scratch file. Neither copies nor moves;
// the destructor SIGKILLs a child still running.
class ServerProcess {
 public:
  ServerProcess(const std::string& model, int domain, std::vector<std::string> extra,
                const std::string& log_name, TransportKind transport = TransportKind::kLoopback)
      : log_(scratch(log_name + ".log")) {
    std::vector<std::string> args = {
        PIVOT_DDS_BINARY,         "serve", model, "--domain", std::to_string(domain), "--transport",
        transport_name(transport)};
    args.insert(args.end(), extra.begin(), extra.end());
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      // The server dies with the test, also when the test is killed (a ctest timeout, a crash),
      // so no stray server keeps a domain busy for the next test.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~ServerProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      (void)wait();
    }
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  void kill(int sig) const { ::kill(pid_, sig); }
  // SIGSTOP, returning once every thread of the server has stopped. kill() returns before that:
  // the kernel hands a process's signal to one of its threads, and the others run on until that
  // thread is scheduled and stops them all; on a busy machine the server answered a request
  // sent right after kill() (test_serve_stall failed 2 of 18 runs beside the load test).
  // Returns the milliseconds that took, or -1 if the server exited instead.
  double stop() const { return stop_and_wait(pid_); }
  void resume() const { ::kill(pid_, SIGCONT); }
  // Waits for the child; returns its wait status.
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string log_;
  pid_t pid_ = -1;
};

// "exited with status N" or "was killed by signal N (name)", for a waitpid status.
inline std::string describe_wait_status(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  return "ended with wait status " + std::to_string(status);
}

// What the in-process engine gives for a scene and its parameters (probabilities, dynamics).
struct Truth {
  std::vector<float> probabilities, dynamics;
};

inline Truth engine_truth(inference::Engine& engine, const SceneQuery& q) {
  const auto& c = engine.model().config();
  const int n = static_cast<int>(q.params.size()) / c.param_dim;
  Truth t;
  t.probabilities.resize(static_cast<std::size_t>(n));
  if (c.dynamics_head) t.dynamics.resize(static_cast<std::size_t>(n) * 3);
  logs::Status st =
      engine.set_scene(q.object_xyz.data(), c.n_object_points, q.env_xyz.data(), c.n_env_points);
  EXPECT_TRUE(st.is_ok()) << st.message();
  for (int at = 0; at < n; at += engine.max_batch()) {
    const int m = std::min(engine.max_batch(), n - at);
    st = engine.score(q.params.data() + static_cast<std::size_t>(at) * c.param_dim, m,
                      t.probabilities.data() + at, nullptr,
                      c.dynamics_head ? t.dynamics.data() + at * 3 : nullptr);
    EXPECT_TRUE(st.is_ok()) << st.message();
  }
  return t;
}

inline std::unique_ptr<inference::Engine> make_engine(const std::string& model_path,
                                                      int max_batch) {
  std::shared_ptr<const inference::Model> model;
  logs::Status st = inference::Model::load(model_path, &model);
  EXPECT_TRUE(st.is_ok()) << st.message();
  inference::EngineOptions eo;
  eo.max_batch = max_batch;
  std::unique_ptr<inference::Engine> engine;
  st = inference::Engine::create(model, eo, &engine);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return engine;
}

inline ScoreRequestView view(const SceneQuery& q, int param_dim = 12) {
  ScoreRequestView r;
  r.object_xyz = q.object_xyz;
  r.env_xyz = q.env_xyz;
  r.params = q.params;
  r.param_dim = param_dim;
  return r;
}

// A client with options `o`, once a server has matched (null, with a failed expectation, when
// creating it fails or no server matches within 20 s).
inline std::unique_ptr<Client> connect(const ClientOptions& o) {
  std::unique_ptr<Client> c;
  logs::Status st = Client::create(o, &c);
  EXPECT_TRUE(st.is_ok()) << st.message();
  if (!c) return c;
  st = c->wait_for_server(20);
  EXPECT_TRUE(st.is_ok()) << st.message();
  if (!st.is_ok()) c.reset();
  return c;
}

inline std::unique_ptr<Client> connect(int domain,
                                       TransportKind transport = TransportKind::kLoopback,
                                       double poll_us = 0) {
  ClientOptions o;
  o.transport = loopback(domain);
  o.transport.kind = transport;
  o.poll_us = poll_us;
  return connect(o);
}

}  // namespace pivot::dds::testing
