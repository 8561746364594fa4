// `pivot-dds serve MODEL.pvw` (the precondition server over DDS) and `pivot-dds score` (one scene
// scored by a server or, for comparison, by the in-process engine). See docs/serve.md.
#include <pthread.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "pivot/dds/client.hpp"
#include "pivot/dds/scene_io.hpp"
#include "pivot/dds/server.hpp"
#include "pivot/inference/default_model.hpp"

namespace pivot::tools {

namespace {

struct TransportFlags {
  int domain = 0;
  std::string transport = "udp";
  bool reliable = false;
  bool best_effort = false;
  int socket_buffer_bytes = dds::TransportOptions{}.socket_buffer_bytes;
};

void add_transport_flags(CLI::App* cmd, TransportFlags* f) {
  cmd->add_option("--domain", f->domain, "DDS domain id (0..232)");
  cmd->add_option("--transport", f->transport, "udp | shm | loopback (127.0.0.1 only)");
  auto* reliable = cmd->add_flag(
      "--reliable", f->reliable,
      "DDS-reliable reader: the middleware acknowledges and retransmits every sample");
  cmd->add_flag("--best-effort", f->best_effort,
                "best-effort reader (the default); pivot sends lost requests again")
      ->excludes(reliable);
  cmd->add_option("--socket-buffer-bytes", f->socket_buffer_bytes,
                  "UDP send and receive buffers, bytes (>= 65500, the largest datagram)");
}

dds::TransportOptions transport_options(const TransportFlags& f) {
  dds::TransportOptions t;
  t.domain = f.domain;
  t.reliable = f.reliable;
  t.socket_buffer_bytes = f.socket_buffer_bytes;
  if (auto st = dds::parse_transport(f.transport, &t.kind); !st.is_ok())
    throw CommandError(st.message());
  return t;
}

void print_metrics_line(const dds::ServerMetrics& m, bool final_line) {
  std::fprintf(stderr,
               "%s%llu requests (%llu errors), %.1f req/s, %.0f params/s, batch %.1f req / %.1f "
               "params, queue p50 %.2f p99 %.2f ms, compute p50 %.2f p99 %.2f ms, %llu copies "
               "dropped%s",
               final_line ? "" : "\r", static_cast<unsigned long long>(m.requests),
               static_cast<unsigned long long>(m.errors), m.requests_per_s, m.parameters_per_s,
               m.mean_batch_requests, m.mean_batch_parameters, m.queue_p50_ms, m.queue_p99_ms,
               m.compute_p50_ms, m.compute_p99_ms, static_cast<unsigned long long>(m.duplicates),
               final_line ? "\n" : "   ");
  std::fflush(stderr);
}

void run_serve(const std::string& model_path, const TransportFlags& tf, dds::ServerOptions o) {
  o.transport = transport_options(tf);
  std::shared_ptr<const inference::Model> model;
  if (auto st = inference::Model::load(model_path, &model); !st.is_ok())
    throw CommandError(st.message());
  // SIGINT / SIGTERM are taken by sigwait below: block them before any DDS thread starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  if (o.transport.kind == dds::TransportKind::kShm) {
    int removed = 0;
    if (auto st = dds::remove_stale_shm_files("/dev/shm", &removed); !st.is_ok())
      std::fprintf(stderr, "warning: %s\n", st.message().c_str());
    else if (removed > 0)
      std::printf("removed %d shared-memory files left by killed DDS processes\n", removed);
  }
  std::unique_ptr<dds::Server> server;
  if (auto st = dds::Server::create(model, o, &server); !st.is_ok())
    throw CommandError("starting the server: " + st.message());
  if (isatty(STDERR_FILENO))
    server->set_metrics_callback([](const auto& m) { print_metrics_line(m, false); });
  std::printf(
      "serving %s (model %s, version '%s') on domain %d over %s (%s requests): %d workers, max "
      "batch %d, max delay %.2f ms; ready\n",
      model_path.c_str(), model->config().model.c_str(), model->config().version.c_str(),
      o.transport.domain, dds::transport_name(o.transport.kind),
      o.transport.reliable ? "reliable" : "best-effort", o.workers, o.max_batch, o.max_delay_ms);
  std::fflush(stdout);
  int sig = 0;
  sigwait(&signals, &sig);
  std::fprintf(stderr, "\nshutting down (%s): answering queued requests\n",
               sig == SIGINT ? "SIGINT" : "SIGTERM");
  server->stop();
  print_metrics_line(server->metrics(), true);
}

struct ScoreFlags {
  std::string target;
  std::string scene_path;
  std::uint64_t seed = 1;
  int params = 8;
  int n_object = 256, n_env = 256, param_dim = 12;
  double timeout_s = 5;
  double wait_s = 5;
};

void print_probabilities(const std::vector<float>& p, const std::vector<float>& dyn) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (dyn.size() == p.size() * 3)
      std::printf("%zu %.7g %.7g %.7g %.7g\n", i, p[i], dyn[3 * i], dyn[3 * i + 1], dyn[3 * i + 2]);
    else
      std::printf("%zu %.7g\n", i, p[i]);
  }
}

void run_score(const ScoreFlags& f, const TransportFlags& tf) {
  const bool local = f.target != "server" && std::filesystem::exists(f.target);
  std::shared_ptr<const inference::Model> model;
  inference::ModelConfig config;
  if (local) {
    if (auto st = inference::Model::load(f.target, &model); !st.is_ok())
      throw CommandError(st.message());
    config = model->config();
  } else if (f.target != "server") {
    throw CommandError("'" + f.target + "' is neither a weight file nor 'server'");
  } else {
    config.n_object_points = f.n_object;
    config.n_env_points = f.n_env;
    config.param_dim = f.param_dim;
  }
  dds::SceneQuery q;
  if (!f.scene_path.empty()) {
    if (auto st = dds::load_scene_json(f.scene_path, &q); !st.is_ok())
      throw CommandError(st.message());
    if (q.params.empty()) q.params = dds::random_scene(config, f.params, f.seed).params;
  } else {
    q = dds::random_scene(config, f.params, f.seed);
  }
  const int n = static_cast<int>(q.params.size()) / config.param_dim;
  const auto t0 = std::chrono::steady_clock::now();
  if (local) {
    inference::EngineOptions eo;
    eo.max_batch = std::max(1, n);
    std::unique_ptr<inference::Engine> engine;
    if (auto st = inference::Engine::create(model, eo, &engine); !st.is_ok())
      throw CommandError(st.message());
    std::vector<float> p(static_cast<std::size_t>(n)), dyn;
    if (config.dynamics_head) dyn.resize(static_cast<std::size_t>(n) * 3);
    auto st = engine->set_scene(q.object_xyz.data(), static_cast<int>(q.object_xyz.size() / 3),
                                q.env_xyz.data(), static_cast<int>(q.env_xyz.size() / 3));
    if (st.is_ok())
      st = engine->score(q.params.data(), n, p.data(), nullptr, dyn.empty() ? nullptr : dyn.data());
    if (!st.is_ok()) throw CommandError(st.message());
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("in-process engine: %d probabilities in %.3f ms\n", n, ms);
    print_probabilities(p, dyn);
    return;
  }
  dds::ClientOptions co;
  co.transport = transport_options(tf);
  std::unique_ptr<dds::Client> client;
  if (auto st = dds::Client::create(co, &client); !st.is_ok()) throw CommandError(st.message());
  if (auto st = client->wait_for_server(f.wait_s); !st.is_ok()) throw CommandError(st.message());
  dds::ScoreRequestView r;
  r.object_xyz = q.object_xyz;
  r.env_xyz = q.env_xyz;
  r.params = q.params;
  r.param_dim = config.param_dim;
  dds::ScoreReply reply;
  const auto t1 = std::chrono::steady_clock::now();
  if (auto st = client->score(r, f.timeout_s, &reply); !st.is_ok())
    throw CommandError(st.message());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  if (reply.status != dds::ReplyStatus::kOk)
    throw CommandError("server replied " + std::string(dds::reply_status_name(reply.status)) +
                       ": " + reply.message);
  std::printf(
      "server (model version '%s'): %zu probabilities, round trip %.3f ms (queue %.3f, "
      "compute %.3f)\n",
      reply.model_version.c_str(), reply.probabilities.size(), ms, reply.queue_ms,
      reply.compute_ms);
  print_probabilities(reply.probabilities, reply.dynamics);
}

}  // namespace

void add_serve_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("serve", "serve a precondition model (.pvw) over DDS");
  auto model = std::make_shared<std::string>();
  auto tf = std::make_shared<TransportFlags>();
  auto o = std::make_shared<dds::ServerOptions>();
  *model = inference::default_model_path();
  cmd->add_option("model", *model, "weight file (.pvw); default: the shipped model")
      ->capture_default_str();
  add_transport_flags(cmd, tf.get());
  cmd->add_option("--max-batch", o->max_batch, "parameters per engine call and batch");
  cmd->add_option("--max-delay-ms", o->max_delay_ms, "longest a request waits to be batched");
  cmd->add_option("--workers", o->workers, "worker threads, one engine each");
  cmd->add_option("--max-request-params", o->max_request_params,
                  "larger requests are refused as too large");
  cmd->add_option("--metrics-period", o->metrics_period_s,
                  "seconds between metrics samples (topic and terminal line)");
  cmd->callback([=] { run_serve(*model, *tf, *o); });
}

void add_score_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "score", "score one scene: TARGET is a weight file (in-process engine) or 'server' (DDS)");
  auto f = std::make_shared<ScoreFlags>();
  auto tf = std::make_shared<TransportFlags>();
  cmd->add_option("target", f->target, "MODEL.pvw or 'server'")->required();
  add_transport_flags(cmd, tf.get());
  cmd->add_option("--scene", f->scene_path, "scene JSON (object_xyz, env_xyz, optional params)");
  cmd->add_option("--seed", f->seed, "seed of the random scene / parameters");
  cmd->add_option("--params", f->params, "random parameter vectors (when the scene has none)");
  cmd->add_option("--object-points", f->n_object, "random scene's object points (server target)");
  cmd->add_option("--env-points", f->n_env, "random scene's environment points (server target)");
  cmd->add_option("--param-dim", f->param_dim, "parameter width (server target)");
  cmd->add_option("--timeout", f->timeout_s, "seconds to wait for the reply");
  cmd->add_option("--wait", f->wait_s, "seconds to wait for a server to match");
  cmd->callback([=] { run_score(*f, *tf); });
}

}  // namespace pivot::tools
