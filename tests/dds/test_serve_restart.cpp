// Killing the server mid-load gives the client timeouts, not hangs; a restarted server resumes:
// new calls succeed and a call made while no server ran is sent again when one appears.
#include <chrono>
#include <future>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

constexpr int kDomain = 63;

TEST(ServeRestart, KilledServerTimesOutAndARestartedOneResumes) {
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("restart", config, 13);
  auto engine = testing::make_engine(model, 64);
  const SceneQuery q = random_scene(config, 20, 77);
  const auto truth = testing::engine_truth(*engine, q);

  auto first = std::make_unique<testing::ServerProcess>(model, kDomain, std::vector<std::string>{},
                                                        "restart_server1");
  auto client = testing::connect(kDomain);
  ASSERT_TRUE(client);
  // Load, then SIGKILL with requests in flight.
  std::vector<std::future<ScoreOutcome>> flying;
  for (int i = 0; i < 20; ++i) {
    ScoreReply r;
    const logs::Status st = client->score(testing::view(q), 10, &r);
    ASSERT_TRUE(st.is_ok()) << st.message();
    EXPECT_EQ(r.probabilities, truth.probabilities);
  }
  for (int i = 0; i < 8; ++i) flying.push_back(client->score_async(testing::view(q), 1.0));
  first->kill(SIGKILL);
  (void)first->wait();
  first.reset();
  // Every call returns: results that made it out before the kill, or a timeout.
  for (auto& f : flying) {
    ScoreOutcome o = f.get();
    if (o.status.is_ok())
      EXPECT_EQ(o.reply.probabilities, truth.probabilities);
    else
      EXPECT_NE(o.status.message().find("timed out after 1 s waiting for the reply"),
                std::string::npos)
          << o.status.message();
  }
  ScoreReply r;
  const logs::Status dead = client->score(testing::view(q), 0.5, &r);
  ASSERT_FALSE(dead.is_ok());
  EXPECT_NE(dead.message().find("timed out after 0.5 s"), std::string::npos) << dead.message();

  // A call made while no server runs completes once a new one matches (the client resends).
  auto waiting = client->score_async(testing::view(q), 30);
  testing::ServerProcess second(model, kDomain, {}, "restart_server2");
  ScoreOutcome o = waiting.get();
  ASSERT_TRUE(o.status.is_ok()) << o.status.message() << "\n" << second.log();
  EXPECT_EQ(o.reply.probabilities, truth.probabilities);
  EXPECT_GE(client->resent_requests(), 1u);
  for (int i = 0; i < 10; ++i) {
    const logs::Status st = client->score(testing::view(q), 10, &r);
    ASSERT_TRUE(st.is_ok()) << st.message();
    EXPECT_EQ(r.probabilities, truth.probabilities);
  }
}

}  // namespace
}  // namespace pivot::dds
