// Server and clients in separate processes: replies equal the in-process engine's results bit for
// bit (probabilities and dynamics), alone, split over engine calls, and batched with another
// client's requests on the same scene; SIGTERM answers queued requests and exits cleanly.
#include <chrono>
#include <future>
#include <thread>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

using testing::engine_truth;

constexpr int kDomain = 61;

TEST(ServeParity, RepliesEqualTheInProcessEngine) {
  const auto config = testing::small_config(true);
  const std::string model = testing::write_model("parity", config, 11);
  testing::ServerProcess server(model, kDomain,
                                {"--workers", "2", "--max-batch", "64", "--max-delay-ms", "3"},
                                "parity_server");
  auto engine = testing::make_engine(model, 512);
  auto client = testing::connect(kDomain);
  ASSERT_TRUE(client) << server.log();
  // Health is latched: the server announced readiness before this client existed.
  ServerHealth health;
  for (int i = 0; i < 300 && !client->server_health(&health); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(health.ready);
  EXPECT_EQ(health.model_name, "pointnet2_ssg_precondition");
  EXPECT_EQ(health.model_version, "serve-test-dyn");
  EXPECT_EQ(health.workers, 2);
  EXPECT_EQ(health.max_batch, 64);

  // A client that polls for its replies (every other request below) gets the same results.
  auto poller = testing::connect(kDomain, TransportKind::kLoopback, 20000);
  ASSERT_TRUE(poller) << server.log();

  // Alone: sizes around the server's max batch of 64 (which splits them over engine calls).
  const int sizes[] = {0, 1, 7, 63, 64, 65, 200};
  for (int i = 0; i < 7; ++i) {
    const SceneQuery q = random_scene(config, sizes[i], 100 + static_cast<std::uint64_t>(i));
    ScoreReply reply;
    const auto called = std::chrono::steady_clock::now();
    const logs::Status st = (i % 2 ? poller : client)->score(testing::view(q), 10, &reply);
    const double call_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - called)
            .count();
    ASSERT_TRUE(st.is_ok()) << st.message() << "\n" << server.log();
    ASSERT_EQ(reply.status, ReplyStatus::kOk) << reply.message;
    // The reply's round trip holds the server's queue and compute times and lies inside the call.
    EXPECT_GE(reply.round_trip_ms, reply.queue_ms + reply.compute_ms) << "size " << sizes[i];
    EXPECT_LE(reply.round_trip_ms, call_ms) << "size " << sizes[i];
    const auto truth = engine_truth(*engine, q);
    EXPECT_EQ(reply.probabilities, truth.probabilities) << "size " << sizes[i];
    EXPECT_EQ(reply.dynamics, truth.dynamics) << "size " << sizes[i];
    EXPECT_EQ(reply.model_version, "serve-test-dyn");
  }

  // Two clients on one scene at once: the batcher may merge them; results must not change.
  auto other = testing::connect(kDomain);
  ASSERT_TRUE(other);
  const SceneQuery base = random_scene(config, 0, 7);
  std::vector<SceneQuery> qs;
  std::vector<std::future<ScoreOutcome>> futures;
  for (int i = 0; i < 16; ++i) {
    SceneQuery q = base;
    q.params = random_scene(config, 1 + (i * 5) % 23, 500 + static_cast<std::uint64_t>(i)).params;
    qs.push_back(q);
  }
  for (int i = 0; i < 16; ++i)
    futures.push_back((i % 2 ? other : client)->score_async(testing::view(qs[i]), 10));
  for (int i = 0; i < 16; ++i) {
    ScoreOutcome o = futures[static_cast<std::size_t>(i)].get();
    ASSERT_TRUE(o.status.is_ok()) << o.status.message();
    ASSERT_EQ(o.reply.status, ReplyStatus::kOk) << o.reply.message;
    const auto truth = engine_truth(*engine, qs[static_cast<std::size_t>(i)]);
    EXPECT_EQ(o.reply.probabilities, truth.probabilities) << "request " << i;
    EXPECT_EQ(o.reply.dynamics, truth.dynamics) << "request " << i;
  }
  // At most one stray per copy sent again (a request unanswered for resend_after_s).
  EXPECT_LE(client->stray_replies(), client->resent_requests());
  EXPECT_LE(other->stray_replies(), other->resent_requests());
  // The metrics topic (1 s period) counts the 7 + 16 requests and the parameters scored.
  ServerMetrics m;
  for (int i = 0; i < 400 && !(client->server_metrics(&m) && m.requests >= 23); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  // A copy sent again after resend_after_s and answered after the first reply counts too.
  const std::uint64_t copies = client->resent_requests() + other->resent_requests();
  EXPECT_GE(m.requests, 23u);
  EXPECT_LE(m.requests, 23u + copies);
  EXPECT_EQ(m.errors, 0u);
  long params = 0;
  for (int n : sizes) params += n;
  for (const SceneQuery& q : qs) params += static_cast<long>(q.params.size() / 12);
  if (copies == 0) {
    EXPECT_EQ(m.parameters, static_cast<std::uint64_t>(params));
  }
  EXPECT_GE(m.parameters, static_cast<std::uint64_t>(params));
  EXPECT_GE(m.batches, 1u);
  EXPECT_GT(m.compute_p50_ms, 0.0);

  // Graceful shutdown: requests in flight at SIGTERM are answered, with results or "shutting
  // down", never left to time out; the server exits 0.
  futures.clear();
  for (int i = 0; i < 12; ++i) futures.push_back(client->score_async(testing::view(qs[0]), 10));
  futures[0].wait();
  server.kill(SIGTERM);
  int answered = 0;
  for (auto& f : futures) {
    ScoreOutcome o = f.get();
    ASSERT_TRUE(o.status.is_ok()) << o.status.message();
    if (o.reply.status == ReplyStatus::kOk) {
      ++answered;
      EXPECT_EQ(o.reply.probabilities, engine_truth(*engine, qs[0]).probabilities);
    } else {
      EXPECT_EQ(o.reply.status, ReplyStatus::kShuttingDown) << o.reply.message;
    }
  }
  EXPECT_GE(answered, 1);
  const int status = server.wait();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << server.log();
  EXPECT_NE(server.log().find("shutting down (SIGTERM)"), std::string::npos) << server.log();
  // The last health sample says the server stopped taking requests.
  for (int i = 0; i < 300 && client->server_health(&health) && health.ready; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(health.ready);
}

}  // namespace
}  // namespace pivot::dds
