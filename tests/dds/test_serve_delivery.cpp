// Best-effort delivery and pivot's own recovery (TransportOptions::reliable, docs/serve.md), with
// the server in its own process:
// - best-effort and reliable readers interwork on either side, replies bit for bit the engine's;
// - copies of a request the server still holds are dropped, not computed twice;
// - requests lost for real (a server socket buffer too small for the burst) are sent again until
//   every call has its own reply;
// - a copy of a request answered lately is answered from the server's last replies; a request
//   reusing its ids with other content is computed.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <thread>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

using testing::engine_truth;

constexpr int kReliableServerDomain = 69;
constexpr int kBestEffortServerDomain = 70;
constexpr int kCopiesDomain = 71;
constexpr int kLossDomain = 72;
constexpr int kReuseDomain = 76;

ClientOptions options(int domain, bool reliable) {
  ClientOptions o;
  o.transport = testing::loopback(domain);
  o.transport.reliable = reliable;
  return o;
}

// Scores q through `client` (blocking) and expects the engine's probabilities exactly.
void expect_engine_reply(Client& client, inference::Engine& engine, const SceneQuery& q,
                         const char* what) {
  ScoreReply reply;
  const logs::Status st = client.score(testing::view(q), 20, &reply);
  ASSERT_TRUE(st.is_ok()) << what << ": " << st.message();
  ASSERT_EQ(reply.status, ReplyStatus::kOk) << what << ": " << reply.message;
  EXPECT_EQ(reply.probabilities, engine_truth(engine, q).probabilities) << what;
}

TEST(ServeDelivery, BestEffortAndReliableReadersInterwork) {
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("delivery_mixed", config, 21);
  auto engine = testing::make_engine(model, 256);
  const SceneQuery q = random_scene(config, 40, 3);
  {
    // A reliable server (--reliable) with a best-effort and a reliable client.
    testing::ServerProcess server(model, kReliableServerDomain, {"--reliable"},
                                  "delivery_reliable_server");
    auto best_effort = testing::connect(options(kReliableServerDomain, false));
    auto reliable = testing::connect(options(kReliableServerDomain, true));
    ASSERT_TRUE(best_effort && reliable) << server.log();
    EXPECT_NE(server.log().find("(reliable requests)"), std::string::npos) << server.log();
    expect_engine_reply(*best_effort, *engine, q, "best-effort client, reliable server");
    expect_engine_reply(*reliable, *engine, q, "reliable client, reliable server");
  }
  {
    // A server with the default reader (best effort) with a reliable client and a default one.
    testing::ServerProcess server(model, kBestEffortServerDomain, {}, "delivery_default_server");
    ClientOptions defaults;
    defaults.transport = testing::loopback(kBestEffortServerDomain);
    auto reliable = testing::connect(options(kBestEffortServerDomain, true));
    auto default_client = testing::connect(defaults);
    ASSERT_TRUE(reliable && default_client) << server.log();
    EXPECT_NE(server.log().find("(best-effort requests)"), std::string::npos) << server.log();
    expect_engine_reply(*reliable, *engine, q, "reliable client, best-effort server");
    expect_engine_reply(*default_client, *engine, q, "default client, best-effort server");
  }
}

TEST(ServeDelivery, CopiesOfAHeldRequestAreDropped) {
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("delivery_copies", config, 22);
  auto engine = testing::make_engine(model, 256);
  testing::ServerProcess server(model, kCopiesDomain,
                                {"--best-effort", "--workers", "1", "--metrics-period", "0.2"},
                                "delivery_copies_server");
  // Resending every 2, 4, 8 … ms while the server computes 4,096 parameters (tens of ms) sends
  // copies that arrive while it still holds the request.
  ClientOptions o = options(kCopiesDomain, false);
  o.resend_after_s = 0.002;
  auto client = testing::connect(o);
  ASSERT_TRUE(client) << server.log();
  constexpr int kCalls = 3;
  for (int i = 0; i < kCalls; ++i)
    expect_engine_reply(*client, *engine, random_scene(config, 4096, 30 + i), "large request");
  EXPECT_GE(client->resent_requests(), 1u);
  // A copy arriving after its reply was written is answered again from the server's last
  // replies; that reply is a stray.
  EXPECT_LE(client->stray_replies(), client->resent_requests());
  // Metrics are periodic snapshots: wait for one taken after the last reply and, for up to 3 s,
  // after the last copy arrived.
  ServerMetrics m;
  bool dropped = false, all_copies = false;
  for (int i = 0; i < 300 && !all_copies; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    dropped = client->server_metrics(&m) && m.duplicates >= 1 && m.requests >= kCalls;
    all_copies = dropped && m.duplicates >= client->resent_requests();
  }
  EXPECT_TRUE(dropped) << "server metrics: " << m.duplicates << " duplicates, " << m.requests
                       << " requests; client resent " << client->resent_requests();
  // Each request computed once: every copy was dropped or answered from the last replies.
  EXPECT_EQ(m.requests, static_cast<std::uint64_t>(kCalls));
  EXPECT_LE(m.duplicates, client->resent_requests());
  EXPECT_EQ(m.errors, 0u);
}

TEST(ServeDelivery, LostRequestsAreSentAgainUntilAnswered) {
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("delivery_loss", config, 23);
  // The smallest receive buffer Fast DDS accepts holds about two 1,024-parameter requests (55 KB
  // each); 8 clients sending 4 at once overflow it, and the kernel drops the rest.
  testing::ServerProcess server(
      model, kLossDomain,
      {"--best-effort", "--socket-buffer-bytes", "65536", "--metrics-period", "0.2"},
      "delivery_loss_server");
  constexpr int kClients = 8, kEach = 4;
  auto query = [&](int c, int k) { return random_scene(config, 1024, 100 + c * kEach + k); };
  std::vector<std::unique_ptr<Client>> clients;
  for (int c = 0; c < kClients; ++c) {
    ClientOptions o = options(kLossDomain, false);
    o.resend_after_s = 0.02;
    clients.push_back(testing::connect(o));
    ASSERT_TRUE(clients.back()) << server.log();
  }
  // Keep the queries alive: the views point into them until score_async returns.
  std::vector<SceneQuery> queries;
  for (int c = 0; c < kClients; ++c)
    for (int k = 0; k < kEach; ++k) queries.push_back(query(c, k));
  std::vector<std::future<ScoreOutcome>> flying(queries.size());
  std::vector<std::thread> senders;
  for (int c = 0; c < kClients; ++c)
    senders.emplace_back([&, c] {
      for (int k = 0; k < kEach; ++k) {
        const std::size_t i = static_cast<std::size_t>(c * kEach + k);
        flying[i] =
            clients[static_cast<std::size_t>(c)]->score_async(testing::view(queries[i]), 30);
      }
    });
  for (auto& t : senders) t.join();
  auto engine = testing::make_engine(model, 1024);
  for (std::size_t i = 0; i < flying.size(); ++i) {
    ScoreOutcome o = flying[i].get();
    ASSERT_TRUE(o.status.is_ok()) << "call " << i << ": " << o.status.message();
    ASSERT_EQ(o.reply.status, ReplyStatus::kOk) << o.reply.message;
    EXPECT_EQ(o.reply.probabilities, engine_truth(*engine, queries[i]).probabilities)
        << "call " << i;
  }
  std::uint64_t resent = 0;
  for (const auto& c : clients) {
    resent += c->resent_requests();
    EXPECT_LE(c->stray_replies(), c->resent_requests());
  }
  // Every request the server received it computed (`requests`) or took for a copy (`duplicates`:
  // dropped while held, answered again from its last replies); what the clients sent beyond that
  // was lost. Copies still in flight settle
  // within a few metrics periods.
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  ServerMetrics m;
  ASSERT_TRUE(clients[0]->server_metrics(&m));
  const std::uint64_t sent = queries.size() + resent, received = m.requests + m.duplicates;
  std::printf("%zu calls, %llu sent again; server computed %llu, took %llu for copies: %lld lost\n",
              queries.size(), static_cast<unsigned long long>(resent),
              static_cast<unsigned long long>(m.requests),
              static_cast<unsigned long long>(m.duplicates),
              static_cast<long long>(sent) - static_cast<long long>(received));
  EXPECT_EQ(m.errors, 0u);
  // Each call computed once: a copy never finds its request neither held nor answered.
  EXPECT_EQ(m.requests, queries.size());
  // The burst did overflow the buffer: without resending, some call would have timed out.
  EXPECT_GT(sent, received);
}

// Three Client instances with the same client id and first request id, one after the other (as a
// restarted process configured with a fixed id and ids would be), then one with a random first id.
TEST(ServeDelivery, RequestIdsReusedWithOtherContentAreComputed) {
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("delivery_reuse", config, 24);
  auto engine = testing::make_engine(model, 256);
  testing::ServerProcess server(model, kReuseDomain, {"--metrics-period", "0.2"},
                                "delivery_reuse_server");
  const SceneQuery q1 = random_scene(config, 64, 40), q2 = random_scene(config, 64, 41);
  ClientOptions o = options(kReuseDomain, true);
  o.client_id = "planner";
  o.first_request_id = 1000;
  auto fixed_id_reply = [&](const SceneQuery& q) {
    auto c = testing::connect(o);
    EXPECT_TRUE(c);
    if (!c) return std::make_pair(ScoreReply{}, std::uint64_t{0});
    // The transient-local reply history offers a new reader the last replies with its client
    // id: those of the instances before it, to request 1000 too. Nothing is pending yet, so
    // they are strays.
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const std::uint64_t history = c->stray_replies();
    ScoreReply r;
    const logs::Status st = c->score(testing::view(q), 20, &r);
    EXPECT_TRUE(st.is_ok()) << st.message();
    return std::make_pair(r, history);
  };
  const auto [a, a_history] = fixed_id_reply(q1);
  EXPECT_EQ(a.request_id, 1000u);
  EXPECT_EQ(a.probabilities, engine_truth(*engine, q1).probabilities);
  // The same request again: a copy, answered from the server's last replies.
  const auto [b, b_history] = fixed_id_reply(q1);
  EXPECT_EQ(b.probabilities, engine_truth(*engine, q1).probabilities);
  EXPECT_GE(b_history, 1u);
  // The same ids, other content: computed, not mistaken for a copy.
  const auto [c, c_history] = fixed_id_reply(q2);
  EXPECT_EQ(c.request_id, 1000u);
  EXPECT_EQ(c.probabilities, engine_truth(*engine, q2).probabilities);
  EXPECT_GE(c_history, 1u);
  // A random first id, as every Client has by default.
  o.first_request_id = 0;
  auto d = testing::connect(o);
  ASSERT_TRUE(d);
  ScoreReply r;
  ASSERT_TRUE(d->score(testing::view(q1), 20, &r).is_ok());
  EXPECT_NE(r.request_id, 1000u);
  EXPECT_EQ(r.probabilities, engine_truth(*engine, q1).probabilities);
  // Computed: a (q1), c (q2), d (q1 under another id); b's was answered from the last replies.
  ServerMetrics m;
  for (int i = 0; i < 300; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (d->server_metrics(&m) && m.requests >= 3 && m.duplicates >= 1) break;
  }
  EXPECT_EQ(m.requests, 3u);
  EXPECT_EQ(m.duplicates, 1u);
}

TEST(ServeDelivery, BadResendIntervalsAndBuffersAreRefused) {
  for (double bad : {0.0, -1.0, std::nan(""), 1.0 / 0.0}) {
    ClientOptions o = options(kLossDomain, false);
    o.resend_after_s = bad;
    std::unique_ptr<Client> c;
    const logs::Status st = Client::create(o, &c);
    EXPECT_FALSE(st.is_ok()) << bad;
    EXPECT_NE(st.message().find("resend_after_s"), std::string::npos) << st.message();
    o = options(kLossDomain, false);
    o.max_resend_interval_s = bad;
    EXPECT_FALSE(Client::create(o, &c).is_ok()) << bad;
    EXPECT_NE(Client::create(o, &c).message().find("max_resend_interval_s must be a finite"),
              std::string::npos);
  }
  ClientOptions o = options(kLossDomain, false);
  o.transport.socket_buffer_bytes = 65499;
  std::unique_ptr<Client> c;
  const logs::Status st = Client::create(o, &c);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("socket_buffer_bytes must be at least 65500"), std::string::npos)
      << st.message();
}

}  // namespace
}  // namespace pivot::dds
