// 8 concurrent clients (each its own DDS participant) × many requests of mixed sizes against one
// server process: every request is answered exactly once, with its own results (each request has
// its own parameters, so a reply matched to the wrong request would differ from the truth). Over
// the default best-effort readers, where pivot's resending recovers what is lost, and over
// DDS-reliable readers (--reliable).
#include <atomic>
#include <deque>
#include <future>
#include <map>
#include <string>
#include <thread>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

constexpr int kBestEffortDomain = 62;
constexpr int kReliableDomain = 78;
constexpr int kClients = 8;
constexpr int kRequestsPerClient = 1000;
constexpr int kWindow = 4;  // requests in flight per client

// `reliable`: DDS-reliable readers on both sides (TransportOptions::reliable), else the default.
void run_load(int domain, bool reliable) {
  const auto config = testing::small_config(false);
  const std::string name = reliable ? "load_reliable" : "load";
  const std::string model = testing::write_model(name, config, 12);
  std::vector<std::string> server_args = {"--workers",      "2", "--max-batch", "128",
                                          "--max-delay-ms", "1"};
  if (reliable) server_args.push_back("--reliable");
  testing::ServerProcess server(model, domain, server_args, name + "_server");
  // A few shared scenes (so requests batch together), parameters of mixed sizes per request.
  std::vector<SceneQuery> scenes;
  for (int s = 0; s < 3; ++s) scenes.push_back(random_scene(config, 0, 40 + s));
  auto request_query = [&](int client, int i) {
    SceneQuery q = scenes[static_cast<std::size_t>((client + i) % 3)];
    const int n = 1 + (client * 131 + i * 37) % 48;
    q.params = random_scene(config, n,
                            1000003ull * static_cast<unsigned>(client) + static_cast<unsigned>(i))
                   .params;
    return q;
  };
  struct Got {
    std::uint64_t request_id = 0;
    std::vector<float> probabilities;
    bool ok = false;
    std::string error;
  };
  std::vector<std::vector<Got>> got(kClients);
  std::vector<std::uint64_t> strays(kClients), foreign(kClients), resent(kClients);
  std::vector<std::thread> threads;
  // wait_for_server sees the client's side of the match; the server's reply writer can learn of a
  // client's reader a little later, and a reply written before that is lost (volatile
  // durability: issue 8's notes). The load starts 1 s after the last client connected.
  std::atomic<int> connected{0};
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      ClientOptions o;
      o.transport = testing::loopback(domain);
      o.transport.reliable = reliable;
      auto client = testing::connect(o);
      ++connected;
      while (connected.load() < kClients) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      std::this_thread::sleep_for(std::chrono::seconds(1));
      if (!client) return;
      std::deque<std::future<ScoreOutcome>> flying;
      auto drain_one = [&] {
        ScoreOutcome o = flying.front().get();
        flying.pop_front();
        Got g;
        g.ok = o.status.is_ok() && o.reply.status == ReplyStatus::kOk;
        g.error = o.status.is_ok() ? o.reply.message : o.status.message();
        g.request_id = o.reply.request_id;
        g.probabilities = std::move(o.reply.probabilities);
        got[static_cast<std::size_t>(c)].push_back(std::move(g));
      };
      // A client stops sending after its first failed call (a dead server would otherwise cost
      // every remaining call its 30 s timeout), and collects those in flight.
      auto all_ok = [&] {
        return got[static_cast<std::size_t>(c)].empty() ||
               got[static_cast<std::size_t>(c)].back().ok;
      };
      for (int i = 0; i < kRequestsPerClient && all_ok(); ++i) {
        const SceneQuery q = request_query(c, i);
        flying.push_back(client->score_async(testing::view(q), 30));
        if (static_cast<int>(flying.size()) >= kWindow) drain_one();
      }
      while (!flying.empty()) drain_one();
      strays[static_cast<std::size_t>(c)] = client->stray_replies();
      resent[static_cast<std::size_t>(c)] = client->resent_requests();
      foreign[static_cast<std::size_t>(c)] = client->foreign_replies();
    });
  }
  for (auto& t : threads) t.join();

  auto engine = testing::make_engine(model, 64);
  // Every failed call of every client is reported (not only the first), with what each client
  // sent again, and the server's log once it stopped: what a rare failure needs to be understood.
  int failed = 0;
  for (int c = 0; c < kClients; ++c) {
    const auto& g = got[static_cast<std::size_t>(c)];
    EXPECT_EQ(static_cast<int>(g.size()), kRequestsPerClient)
        << "client " << c << " stopped after a failed call";
    if (static_cast<int>(g.size()) != kRequestsPerClient) ++failed;
    // A request unanswered for resend_after_s is sent again; the server drops a copy of one it
    // still holds, and answers one that came after its reply again: at most one stray per copy.
    EXPECT_LE(strays[static_cast<std::size_t>(c)], resent[static_cast<std::size_t>(c)])
        << "client " << c << " got duplicates";
    // The reply filter keeps the other 7 clients' replies away from this one.
    EXPECT_EQ(foreign[static_cast<std::size_t>(c)], 0u) << "client " << c;
    for (int i = 0; i < static_cast<int>(g.size()); ++i) {
      const Got& r = g[static_cast<std::size_t>(i)];
      EXPECT_TRUE(r.ok) << "client " << c << " request " << i << ": " << r.error;
      if (!r.ok) {
        ++failed;
        continue;
      }
      // The client numbers its requests up from a random first id; futures resolve in order.
      EXPECT_EQ(r.request_id, g[0].request_id + static_cast<std::uint64_t>(i));
      EXPECT_EQ(r.probabilities, testing::engine_truth(*engine, request_query(c, i)).probabilities)
          << "client " << c << " request " << i;
    }
  }
  server.kill(SIGTERM);
  const int status = server.wait();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the server " << testing::describe_wait_status(status) << "; its log:\n"
      << server.log();
  if (failed > 0) {
    for (int c = 0; c < kClients; ++c)
      std::printf("client %d: %llu requests sent again, %llu strays\n", c,
                  static_cast<unsigned long long>(resent[static_cast<std::size_t>(c)]),
                  static_cast<unsigned long long>(strays[static_cast<std::size_t>(c)]));
    FAIL() << failed << " calls failed; the server's log:\n" << server.log();
  }
  // The server's final metrics line counts every request (and any copy it answered) and no
  // errors.
  std::uint64_t copies = 0;
  for (std::uint64_t r : resent) copies += r;
  const std::string log = server.log();
  const auto at = log.rfind(" requests (0 errors)");
  ASSERT_NE(at, std::string::npos) << log;
  const auto from = log.find_last_not_of("0123456789", at - 1) + 1;
  const std::uint64_t answered = std::stoull(log.substr(from, at - from));
  EXPECT_GE(answered, static_cast<std::uint64_t>(kClients * kRequestsPerClient)) << log;
  EXPECT_LE(answered, kClients * kRequestsPerClient + copies) << log;
}

TEST(ServeLoad, EveryRequestAnsweredOnceWithItsOwnResults) { run_load(kBestEffortDomain, false); }

TEST(ServeLoad, EveryRequestAnsweredOnceOverReliableReaders) { run_load(kReliableDomain, true); }

}  // namespace
}  // namespace pivot::dds
