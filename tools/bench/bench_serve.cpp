// The precondition server's cost over the in-process engine: latency p50/p99 and throughput for
// requests of 1…1024 parameters from 1…8 concurrent clients (one scene shared by all, so the
// server may batch them), against the same model's in-process Engine (1 thread). The server runs
// as its own `pivot-dds serve` process over loopback UDP (or --transport shm|udp). Small model
// config (the tests'), so that transport cost is visible next to compute. Each round trip is also
// split into the server's queue and compute times (from the reply) and the rest, the transport.
// See docs/benchmarks.md.
//
//   bench_serve [--batches 1,16,256,1024] [--clients 1,2,4,8] [--seconds 1] [--workers 2]
//               [--max-delay-ms 0] [--domain 97] [--transport loopback|shm|udp] [--rounds 5]
//               [--poll-us 0[,10000]] [--reliability best-effort[,reliable][,mixed]]
//               [--servers pivot[,echo]]
//
// Each batch size is measured in --rounds rounds; a round runs the in-process engine, then each
// client count, for seconds / rounds each, so that "over local" compares medians taken side by
// side over the same stretch of machine load. Several --poll-us values (ClientOptions::poll_us)
// each get their own clients and rows, measured in the same rounds; so do several --reliability
// values (TransportOptions::reliable), each with a server of its own on the next domain:
// reliable (both sides' readers), best-effort (neither), mixed (the server's request reader
// reliable, the clients' reply readers best effort).
// `--servers pivot,echo` adds, per reliability, an echo service (run_echo below) measured in the
// same rounds: the floor of Fast DDS itself, with a reply delayed by the in-process engine's p50.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "participant.hpp"
#include "pivot/dds/client.hpp"
#include "pivot/dds/scene_io.hpp"
#include "pivot/inference/engine.hpp"
#include "preconditionPubSubTypes.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace pivot;
namespace pd = pivot::dds;  // Fast DDS has a `dds` namespace too

// "1,2,4" → {1, 2, 4}, each item read as a T.
template <typename T>
std::vector<T> parse_list(const std::string& s) {
  std::vector<T> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) {
    std::stringstream is(item);
    T v{};
    if (!(is >> v)) throw std::invalid_argument("not a number: " + item);
    out.push_back(v);
  }
  return out;
}

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

inference::ModelConfig bench_config() {
  inference::ModelConfig c;
  c.version = "bench-serve";
  c.sa1 = {32, 0.08f, 16, {16, 16, 32}};
  c.sa2 = {8, 0.20f, 16, {32, 32, 64}};
  c.sa3_mlp = {64, 64, 128};
  c.head = {64, 32};
  return c;
}

struct Cell {
  std::vector<double> latency_ms;
  // From each reply: the server's queueing and engine time; the rest of the round trip is
  // transport (client and server DDS stacks, both directions).
  std::vector<double> queue_ms, compute_ms, transport_ms;
  double wall_s = 0;
  long params = 0;
};

// The echo service (--echo): the floor that Fast DDS itself sets on this machine. The same
// participant, topics, QoS and reply filter as `pivot-dds serve`, but a request is answered in the
// listener thread that took it, after spinning for the microseconds its model_version names (the
// benchmark sends the in-process engine's p50), with that many zero probabilities: no validation,
// batcher, worker hand-off or engine. Runs in a forked child until SIGTERM.
namespace fdds = eprosima::fastdds::dds;
struct EchoListener : fdds::DataReaderListener {
  fdds::DataWriter* writer = nullptr;
  pivot_dds::ScoreRequest request;
  pivot_dds::ScoreReply reply;
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const auto t0 = Clock::now();
      const auto spin = std::chrono::duration<double, std::micro>(
          std::strtod(request.model_version().c_str(), nullptr));
      while (Clock::now() - t0 < spin) {
      }
      const auto n = request.param_dim() == 0 ? 0 : request.params().size() / request.param_dim();
      reply.request_id(request.request_id());
      reply.client_id(request.client_id());
      reply.status(0);
      reply.probabilities().assign(n, 0.0f);
      reply.model_version(request.model_version());
      reply.queue_ns(0);
      reply.compute_ns(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count());
      (void)writer->write(&reply);
    }
  }
};

[[noreturn]] void run_echo(const pd::TransportOptions& transport) {
  namespace in = pd::internal;
  // Blocked before Fast DDS starts its threads, so that only sigwait below takes SIGTERM.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigprocmask(SIG_BLOCK, &set, nullptr);
  fdds::DomainParticipant* participant = in::create_participant(transport, "pivot-echo");
  in::Topics topics;
  if (participant == nullptr || !in::create_topics(participant, &topics).is_ok()) _exit(3);
  auto* pub = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  auto reply_qos = in::stream_writer_qos(256);  // as server.cpp's reply writer
  reply_qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  reply_qos.writer_resource_limits().reader_filters_allocation.maximum = 0;  // server.cpp: none
  EchoListener listener;
  listener.writer = pub->create_datawriter(topics.reply, reply_qos);
  // Clients wait for the request reader and the reply writer only: no health or metrics here.
  auto request_qos = in::stream_reader_qos(1024);
  if (!transport.reliable) request_qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  fdds::DataReader* reader = sub->create_datareader(topics.request, request_qos, &listener);
  if (listener.writer == nullptr || reader == nullptr) _exit(3);
  int sig = 0;
  sigwait(&set, &sig);
  (void)reader->set_listener(nullptr);
  in::destroy_participant(participant);
  _exit(0);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> batches = {1, 16, 256, 1024}, clients = {1, 2, 4, 8};
  double seconds = 1.0, max_delay_ms = 0.0;
  int workers = 2, domain = 97, rounds = 5;
  std::string transport = "loopback";
  std::vector<double> polls = {0};
  // Whose readers are reliable: both (reliable), neither (best-effort), or the server's request
  // reader only (mixed: reliable requests, best-effort replies).
  struct Reliability {
    bool server, client;
  };
  std::vector<Reliability> reliabilities = {{false, false}};  // best effort, the default
  std::vector<bool> echoes = {false};                         // --servers pivot[,echo]
  for (int i = 1; i + 1 < argc; i += 2) try {
      const std::string a = argv[i], v = argv[i + 1];
      if (a == "--batches")
        batches = parse_list<int>(v);
      else if (a == "--clients")
        clients = parse_list<int>(v);
      else if (a == "--seconds")
        seconds = std::stod(v);
      else if (a == "--workers")
        workers = std::stoi(v);
      else if (a == "--max-delay-ms")
        max_delay_ms = std::stod(v);
      else if (a == "--domain")
        domain = std::stoi(v);
      else if (a == "--transport")
        transport = v;
      else if (a == "--poll-us")
        polls = parse_list<double>(v);
      else if (a == "--reliability") {
        reliabilities.clear();
        std::stringstream ss(v);
        for (std::string item; std::getline(ss, item, ',');) {
          if (item != "best-effort" && item != "reliable" && item != "mixed")
            return std::fprintf(stderr,
                                "bench_serve: --reliability: best-effort, reliable or mixed\n"),
                   2;
          reliabilities.push_back({item != "best-effort", item == "reliable"});
        }
      } else if (a == "--servers") {
        echoes.clear();
        std::stringstream ss(v);
        for (std::string item; std::getline(ss, item, ',');) {
          if (item != "pivot" && item != "echo")
            return std::fprintf(stderr, "bench_serve: --servers: pivot or echo\n"), 2;
          echoes.push_back(item == "echo");
        }
      } else if (a == "--rounds")
        rounds = std::max(1, std::stoi(v));
      else
        return std::fprintf(stderr, "bench_serve: unknown option %s\n", a.c_str()), 2;
    } catch (const std::exception& e) {
      return std::fprintf(stderr, "bench_serve: %s %s: %s\n", argv[i], argv[i + 1], e.what()), 2;
    }
  pd::TransportKind kind = pd::TransportKind::kLoopback;
  if (auto st = pd::parse_transport(transport, &kind); !st.is_ok())
    return std::fprintf(stderr, "bench_serve: --transport: %s\n", st.message().c_str()), 2;
  const auto config = bench_config();
  const std::string model_path = (std::filesystem::temp_directory_path() /
                                  ("bench_serve_" + std::to_string(getpid()) + ".pvw"))
                                     .string();
  if (auto st = inference::save_weights(inference::random_weights(config, 1), model_path);
      !st.is_ok())
    return std::fprintf(stderr, "bench_serve: %s\n", st.message().c_str()), 1;
  std::shared_ptr<const inference::Model> model;
  if (!inference::Model::load(model_path, &model).is_ok()) return 1;
  std::printf(
      "model: small config (%.2f MFLOP/sample), engine ISA %s; server: %d workers, max "
      "batch 1024, max delay %.2f ms, transport %s, domain %d\n",
      model->flops_per_sample() / 1e6, inference::isa_name(inference::best_isa()), workers,
      max_delay_ms, pd::transport_name(kind), domain);

  // In-process: set_scene + score per call, as a server request costs the engine.
  const int max_b = *std::max_element(batches.begin(), batches.end());
  inference::EngineOptions eo;
  eo.max_batch = max_b;
  std::unique_ptr<inference::Engine> engine;
  if (!inference::Engine::create(model, eo, &engine).is_ok()) return 1;
  std::vector<float> prob(static_cast<std::size_t>(max_b));
  // One block of in-process calls, appended to lat. Blocks alternate with the server cells'
  // (--rounds), so both see the same machine load.
  auto local_block = [&](int batch, const pd::SceneQuery& q, double block_s,
                         std::vector<double>* lat) {
    const auto t0 = Clock::now();
    for (int k = 0; k < 5 || std::chrono::duration<double>(Clock::now() - t0).count() < block_s;
         ++k) {
      const auto t = Clock::now();
      if (!engine->set_scene(q.object_xyz.data(), 256, q.env_xyz.data(), 256).is_ok() ||
          !engine->score(q.params.data(), batch, prob.data()).is_ok())
        std::abort();
      lat->push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    }
  };
  std::fflush(stdout);

  // The server processes, one per kind (pivot, echo) and reliability, on domains domain,
  // domain + 1, …
  struct ServerKind {
    bool echo;
    Reliability reliable;
  };
  std::vector<ServerKind> kinds;
  for (bool e : echoes)
    for (const Reliability& r : reliabilities) kinds.push_back({e, r});
  const pid_t parent = getpid();
  std::vector<pid_t> servers;
  for (std::size_t r = 0; r < kinds.size(); ++r) {
    const pid_t pid = fork();
    if (pid == 0) {
      // The server dies with the benchmark, however it ends (a closed pipe, Ctrl-C).
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      // The server's own lines (ready, metrics) would cut through the table.
      const int devnull = open("/dev/null", O_WRONLY);
      dup2(devnull, STDOUT_FILENO);
      dup2(devnull, STDERR_FILENO);
      if (kinds[r].echo) {
        pd::TransportOptions t;
        t.domain = domain + static_cast<int>(r);
        t.kind = kind;
        t.reliable = kinds[r].reliable.server;
        run_echo(t);
      }
      const std::string d = std::to_string(domain + static_cast<int>(r)),
                        w = std::to_string(workers), md = std::to_string(max_delay_ms);
      const char* reliable_flag = kinds[r].reliable.server ? "--reliable" : "--best-effort";
      execl(PIVOT_DDS_BINARY, PIVOT_DDS_BINARY, "serve", model_path.c_str(), "--domain", d.c_str(),
            "--transport", transport.c_str(), "--workers", w.c_str(), "--max-batch", "1024",
            "--max-delay-ms", md.c_str(), "--max-request-params", "4096", reliable_flag,
            static_cast<char*>(nullptr));
      _exit(127);
    }
    servers.push_back(pid);
  }
  std::printf("%6s %7s %5s %8s %7s | %9s %9s | %9s %11s | %9s | %7s %7s %9s\n", "batch", "clients",
              "server", "delivery", "poll us", "p50 ms", "p99 ms", "req/s", "params/s",
              "over local", "queue", "compute", "transport");
  std::printf(
      "(over local: p50 minus the in-process engine's p50 (1 thread); queue, compute: p50 of "
      "the server's own times from the replies; transport: p50 of round trip minus both)\n");
  const int max_c = *std::max_element(clients.begin(), clients.end());
  // cs[r * polls.size() + p][c]: client c of those of server kinds[r] polling polls[p] us.
  std::vector<std::vector<std::unique_ptr<pd::Client>>> cs(kinds.size() * polls.size());
  for (std::size_t k = 0; k < cs.size(); ++k) {
    const std::size_t r = k / polls.size(), p = k % polls.size();
    for (int c = 0; c < max_c; ++c) {
      pd::ClientOptions co;
      co.transport.domain = domain + static_cast<int>(r);
      co.transport.kind = kind;
      co.transport.reliable = kinds[r].reliable.client;
      co.poll_us = polls[p];
      // The echo service computes every copy it gets (it keeps no held set), so a copy sent
      // while a request queues behind others' would add to the queue: its clients do not resend.
      if (kinds[r].echo) co.resend_after_s = co.max_resend_interval_s = 60;
      std::unique_ptr<pd::Client> client;
      if (auto st = pd::Client::create(co, &client); !st.is_ok())
        return std::fprintf(stderr, "bench_serve: %s\n", st.message().c_str()), 1;
      if (auto st = client->wait_for_server(30); !st.is_ok())
        return std::fprintf(stderr, "bench_serve: %s\n", st.message().c_str()), 1;
      cs[k].push_back(std::move(client));
    }
  }
  // The measured cells: each client count with each reliability and polling budget.
  struct Variant {
    int clients;
    std::size_t set;  // index into cs
  };
  std::vector<Variant> variants;
  for (int n : clients)
    for (std::size_t k = 0; k < cs.size(); ++k) variants.push_back({n, k});
  int failures = 0;
  const double block_s = seconds / rounds;
  for (std::size_t b = 0; b < batches.size(); ++b) {
    const pd::SceneQuery q = pd::random_scene(config, batches[b], 5);
    pd::ScoreRequestView v;
    v.object_xyz = q.object_xyz;
    v.env_xyz = q.env_xyz;
    v.params = q.params;
    std::vector<double> local;
    // An echo request spins the in-process engine's p50 so far (its model_version, microseconds).
    pd::ScoreRequestView echo_v = v;
    std::string echo_us;
    // cells[i][c]: client c of the i-th variant, over all rounds.
    std::vector<std::vector<Cell>> cells(variants.size());
    for (std::size_t i = 0; i < variants.size(); ++i)
      cells[i].resize(static_cast<std::size_t>(variants[i].clients));
    for (int round = 0; round < rounds; ++round) {
      local_block(batches[b], q, block_s, &local);
      echo_us = std::to_string(1e3 * pct(local, 0.5));
      echo_v.model_version = echo_us;
      for (std::size_t i = 0; i < variants.size(); ++i) {
        std::vector<std::thread> threads;
        std::atomic<int> failed{0};
        for (int c = 0; c < variants[i].clients; ++c) {
          threads.emplace_back([&, i, c] {
            Cell& cell = cells[i][static_cast<std::size_t>(c)];
            pd::Client& client = *cs[variants[i].set][static_cast<std::size_t>(c)];
            const pd::ScoreRequestView& v_here =
                kinds[variants[i].set / polls.size()].echo ? echo_v : v;
            pd::ScoreReply reply;
            for (int warm = 0; warm < 2; ++warm) (void)client.score(v_here, 30, &reply);
            const auto start = Clock::now();
            for (int k = 0;
                 k < 5 || std::chrono::duration<double>(Clock::now() - start).count() < block_s;
                 ++k) {
              const auto t = Clock::now();
              if (!client.score(v_here, 30, &reply).is_ok() ||
                  reply.status != pd::ReplyStatus::kOk) {
                ++failed;
                break;
              }
              const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
              cell.latency_ms.push_back(ms);
              cell.queue_ms.push_back(reply.queue_ms);
              cell.compute_ms.push_back(reply.compute_ms);
              cell.transport_ms.push_back(ms - reply.queue_ms - reply.compute_ms);
              cell.params += batches[b];
            }
            cell.wall_s += std::chrono::duration<double>(Clock::now() - start).count();
          });
        }
        for (auto& t : threads) t.join();
        failures += failed.load();
      }
    }
    const double local_p50 = pct(local, 0.5);
    std::printf("%6d %7s %5s %8s %7s | %9.3f %9.3f | %9.0f %11.0f |\n", batches[b], "local", "", "",
                "", local_p50, pct(local, 0.99), 1e3 / local_p50, batches[b] / (local_p50 / 1e3));
    for (std::size_t i = 0; i < variants.size(); ++i) {
      std::vector<double> all, queue, compute, transport;
      double reqs_per_s = 0, params_per_s = 0;
      for (const Cell& cell : cells[i]) {
        all.insert(all.end(), cell.latency_ms.begin(), cell.latency_ms.end());
        queue.insert(queue.end(), cell.queue_ms.begin(), cell.queue_ms.end());
        compute.insert(compute.end(), cell.compute_ms.begin(), cell.compute_ms.end());
        transport.insert(transport.end(), cell.transport_ms.begin(), cell.transport_ms.end());
        reqs_per_s += static_cast<double>(cell.latency_ms.size()) / cell.wall_s;
        params_per_s += static_cast<double>(cell.params) / cell.wall_s;
      }
      const std::size_t set = variants[i].set;
      const ServerKind& sk = kinds[set / polls.size()];
      std::printf(
          "%6d %7d %5s %8s %7.0f | %9.3f %9.3f | %9.0f %11.0f | %+9.3f | %7.3f %7.3f %9.3f\n",
          batches[b], variants[i].clients, sk.echo ? "echo" : "pivot",
          sk.reliable.client   ? "reliable"
          : sk.reliable.server ? "mixed"
                               : "b-effort",
          polls[set % polls.size()], pct(all, 0.5), pct(all, 0.99), reqs_per_s, params_per_s,
          pct(all, 0.5) - local_p50, pct(queue, 0.5), pct(compute, 0.5), pct(transport, 0.5));
    }
    std::fflush(stdout);
  }
  // Best effort recovers a lost request by sending it again; a reply to such a copy is a stray.
  std::uint64_t resent = 0, strays = 0;
  for (const auto& set : cs)
    for (const auto& c : set) resent += c->resent_requests(), strays += c->stray_replies();
  std::printf("requests sent again: %llu, stray replies: %llu\n",
              static_cast<unsigned long long>(resent), static_cast<unsigned long long>(strays));
  cs.clear();
  for (pid_t pid : servers) kill(pid, SIGTERM);
  for (pid_t pid : servers) {
    int status = 0;
    waitpid(pid, &status, 0);
  }
  std::filesystem::remove(model_path);
  if (failures) std::fprintf(stderr, "bench_serve: %d failed requests\n", failures);
  return failures ? 1 : 0;
}
