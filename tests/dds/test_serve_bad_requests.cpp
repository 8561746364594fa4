// Malformed, oversized, past-deadline and wrong-model requests get error replies naming the
// problem, and the server keeps serving correct results afterwards.
#include <cmath>
#include <limits>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

constexpr int kDomain = 64;

struct Case {
  const char* name;
  ReplyStatus status;
  const char* message;  // expected substring
};

TEST(ServeBadRequests, ErrorRepliesNameTheProblemAndServingGoesOn) {
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("bad", config, 14);
  testing::ServerProcess server(model, kDomain, {"--max-request-params", "64"}, "bad_server");
  auto client = testing::connect(kDomain);
  ASSERT_TRUE(client);
  const SceneQuery good = random_scene(config, 5, 3);

  auto send = [&](const SceneQuery& q, int param_dim, std::int64_t deadline = 0,
                  std::string version = "") {
    ScoreRequestView v = testing::view(q, param_dim);
    v.deadline_unix_ns = deadline;
    v.model_version = std::move(version);
    ScoreReply reply;
    const logs::Status st = client->score(v, 10, &reply);
    EXPECT_TRUE(st.is_ok()) << st.message();
    return reply;
  };
  auto expect_error = [](const ScoreReply& r, ReplyStatus status, const std::string& text) {
    EXPECT_EQ(r.status, status) << r.message;
    EXPECT_NE(r.message.find(text), std::string::npos) << r.message;
    EXPECT_TRUE(r.probabilities.empty());
  };

  SceneQuery q = good;
  q.object_xyz.resize(30);
  expect_error(send(q, 12), ReplyStatus::kMalformed,
               "object_xyz holds 30 floats; the model wants 256 points x 3 = 768");
  q = good;
  q.env_xyz.clear();
  expect_error(send(q, 12), ReplyStatus::kMalformed, "env_xyz holds 0 floats");
  expect_error(send(good, 11), ReplyStatus::kMalformed, "param_dim is 11; the model wants 12");
  q = good;
  q.params.pop_back();
  expect_error(send(q, 12), ReplyStatus::kMalformed,
               "params holds 59 floats, not a multiple of param_dim 12");
  q = good;
  q.object_xyz[3 * 5 + 1] = std::nanf("");
  expect_error(send(q, 12), ReplyStatus::kMalformed, "object point 5 is not finite");
  q = good;
  q.params[12 * 3] = INFINITY;
  expect_error(send(q, 12), ReplyStatus::kMalformed, "parameter vector 3 is not finite");
  q = random_scene(config, 65, 4);
  expect_error(send(q, 12), ReplyStatus::kTooLarge,
               "request has 65 parameter vectors; this server accepts at most 64");
  expect_error(send(good, 12, unix_now_ns() - 2000000000), ReplyStatus::kDeadlineExceeded,
               "deadline passed");
  expect_error(send(good, 12, std::numeric_limits<std::int64_t>::min()), ReplyStatus::kMalformed,
               "deadline_ns is -9223372036854775808; it must be 0 (none) or a Unix time");
  expect_error(send(good, 12, 0, "other-version"), ReplyStatus::kWrongModel,
               "model version 'other-version' is not served (this server has 'serve-test')");

  // Still serving, and correctly: a good request, one at the size limit, and an empty one.
  auto engine = testing::make_engine(model, 64);
  for (const SceneQuery& ok : {good, random_scene(config, 64, 5), random_scene(config, 0, 6)}) {
    const ScoreReply r = send(ok, 12, unix_now_ns() + 10000000000, "serve-test");
    ASSERT_EQ(r.status, ReplyStatus::kOk) << r.message;
    EXPECT_EQ(r.probabilities, testing::engine_truth(*engine, ok).probabilities);
  }
  EXPECT_LE(client->stray_replies(), client->resent_requests());
}

// A client id the reply filter cannot hold (a quote) is refused by name, before any DDS entity.
TEST(ServeBadRequests, AClientIdWithAQuoteIsRefused) {
  ClientOptions o;
  o.transport = testing::loopback(64);
  o.client_id = "robot's planner";
  std::unique_ptr<Client> c;
  const logs::Status st = Client::create(o, &c);
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(),
            "client id 'robot's planner' holds a quote, which the reply filter's quoted parameter "
            "cannot");
  EXPECT_FALSE(c);
}

// A polling budget that is negative, not a number or over a second is refused by name.
TEST(ServeBadRequests, ABadPollingBudgetIsRefused) {
  for (const double poll : {-1.0, std::nan(""), 2e6}) {
    ClientOptions o;
    o.transport = testing::loopback(64);
    o.poll_us = poll;
    std::unique_ptr<Client> c;
    const logs::Status st = Client::create(o, &c);
    ASSERT_FALSE(st.is_ok()) << poll;
    EXPECT_EQ(st.message().rfind("poll_us must be in 0..1e6 microseconds, not ", 0), 0u)
        << st.message();
    EXPECT_FALSE(c);
  }
}

}  // namespace
}  // namespace pivot::dds
