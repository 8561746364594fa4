// A process stopped (SIGSTOP: a debugger, a starved or swapping host) longer than its DDS lease,
// then continued: the other side has dropped it, and the two must find each other again and
// carry on; a request made while the server could not hear is sent again, at most
// max_resend_interval_s apart.
#include <atomic>
#include <chrono>
#include <deque>
#include <future>
#include <thread>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

constexpr int kServerStopDomain = 73;
constexpr int kClientStopDomain = 74;
constexpr int kResendDomain = 75;
constexpr int kChurnDomain = 77;
// Longer than the 2 s lease (TransportOptions::lease_duration_s) that each side grants the other.
constexpr auto kStop = std::chrono::milliseconds(3000);

// A model on disk, a scene of `params` parameter vectors, and the in-process engine's results.
struct Served {
  std::string model;
  SceneQuery q;
  testing::Truth truth;
};
Served served(const std::string& name, std::uint64_t model_seed, int params,
              std::uint64_t scene_seed) {
  const auto config = testing::small_config(false);
  Served s;
  s.model = testing::write_model(name, config, model_seed);
  auto engine = testing::make_engine(s.model, 64);
  s.q = random_scene(config, params, scene_seed);
  s.truth = testing::engine_truth(*engine, s.q);
  return s;
}

TEST(ServeStall, ServerStoppedLongerThanItsLeaseAnswersOnceContinued) {
  const Served s = served("stall_server", 13, 20, 77);
  testing::ServerProcess server(s.model, kServerStopDomain, {}, "stall_server");
  auto client = testing::connect(kServerStopDomain);
  ASSERT_TRUE(client);
  ScoreReply r;
  ASSERT_TRUE(client->score(testing::view(s.q), 10, &r).is_ok());
  ASSERT_GE(server.stop(), 0) << server.log();
  // Made while the server is stopped; the client drops the server when its lease runs out.
  auto waiting = client->score_async(testing::view(s.q), 20);
  std::this_thread::sleep_for(kStop);
  EXPECT_NE(waiting.wait_for(std::chrono::seconds(0)), std::future_status::ready)
      << "answered while the server was stopped";
  server.resume();
  ScoreOutcome o = waiting.get();
  ASSERT_TRUE(o.status.is_ok()) << o.status.message() << "\n" << server.log();
  EXPECT_EQ(o.reply.probabilities, s.truth.probabilities);
  for (int i = 0; i < 20; ++i) {
    const logs::Status st = client->score(testing::view(s.q), 10, &r);
    ASSERT_TRUE(st.is_ok()) << "call " << i << ": " << st.message() << "\n" << server.log();
    EXPECT_EQ(r.probabilities, s.truth.probabilities);
  }
}

// The client in a child process (forked before any DDS participant exists), stopped by the test.
TEST(ServeStall, ClientStoppedLongerThanItsLeaseCarriesOn) {
  const Served s = served("stall_client", 14, 20, 78);
  testing::ServerProcess server(s.model, kClientStopDomain, {}, "stall_client_server");
  // ready: the child's first call was answered; continued: the test has continued the child.
  int ready[2], continued[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe2(continued, O_NONBLOCK), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Calls every 20 ms until 4 s after it was continued; exits 0 if every call was answered
    // with the engine's results.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    close(ready[0]);
    close(continued[1]);
    ClientOptions o;
    o.transport = testing::loopback(kClientStopDomain);
    std::unique_ptr<Client> c;
    if (!Client::create(o, &c).is_ok() || !c->wait_for_server(20).is_ok()) _exit(3);
    ScoreReply r;
    bool told = false;
    const auto start = std::chrono::steady_clock::now();
    auto until = std::chrono::steady_clock::time_point::max();
    while (std::chrono::steady_clock::now() < until) {
      const logs::Status st = c->score(testing::view(s.q), 10, &r);
      if (!st.is_ok()) {
        std::fprintf(stderr, "child: %s\n", st.message().c_str());
        _exit(1);
      }
      if (r.probabilities != s.truth.probabilities) _exit(2);
      if (!told) {
        told = write(ready[1], "x", 1) == 1;
        close(ready[1]);
      }
      char byte = 0;
      if (until == std::chrono::steady_clock::time_point::max() &&
          read(continued[0], &byte, 1) == 1)
        until = std::chrono::steady_clock::now() + std::chrono::seconds(4);
      if (std::chrono::steady_clock::now() - start > std::chrono::seconds(60)) _exit(4);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    _exit(0);
  }
  close(ready[1]);
  close(continued[0]);
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1) << "the child's client never got a reply";
  close(ready[0]);
  ASSERT_GE(testing::stop_and_wait(child), 0) << "the child client exited";
  std::this_thread::sleep_for(kStop);
  ::kill(child, SIGCONT);
  ASSERT_EQ(write(continued[1], "x", 1), 1);
  close(continued[1]);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status << "\n"
                                                             << server.log();
}

// While the server is stopped (within its lease, so it stays matched), a request is sent again
// every max_resend_interval_s, not at ever longer intervals.
TEST(ServeStall, ResendIntervalIsCapped) {
  const Served s = served("stall_resend", 15, 20, 79);
  testing::ServerProcess server(s.model, kResendDomain, {}, "stall_resend_server");
  ClientOptions o;
  o.transport = testing::loopback(kResendDomain);
  o.resend_after_s = 0.02;
  o.max_resend_interval_s = 0.05;
  auto client = testing::connect(o);
  ASSERT_TRUE(client);
  ScoreReply r;
  ASSERT_TRUE(client->score(testing::view(s.q), 10, &r).is_ok());
  const std::uint64_t before = client->resent_requests();
  // Stopped for sure before the call: SIGSTOP alone let a busy server answer it at once.
  ASSERT_GE(server.stop(), 0) << server.log();
  auto waiting = client->score_async(testing::view(s.q), 20);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::uint64_t during = client->resent_requests() - before;
  ASSERT_NE(waiting.wait_for(std::chrono::seconds(0)), std::future_status::ready)
      << "answered while the server was stopped";
  server.resume();
  ScoreOutcome out = waiting.get();
  ASSERT_TRUE(out.status.is_ok()) << out.status.message() << "\n" << server.log();
  EXPECT_EQ(out.reply.probabilities, s.truth.probabilities);
  // Sends at 0.02, 0.06, 0.11, 0.16, … s: 20 in the second (doubling without a cap: 5, the last
  // at 0.62 s). A loaded machine's timer can oversleep; 12 leaves room.
  EXPECT_GE(during, 12u);
  EXPECT_LE(during, 21u);
  // The copies the server received once continued were dropped or answered as strays.
  EXPECT_LE(client->stray_replies(), client->resent_requests());
}

// Clients leaving (their reply readers unmatching) while the server writes replies to others.
// Fast DDS 2.9 removes a leaving reader's writer-side filter without the writer's lock; a reply
// written at that moment evaluated freed filters, and the server died of SIGSEGV in 2 of about
// 260 best-effort load tests (server.cpp, kMaxWriterFilters). This test makes that moment often
// but hits the race itself rarely; it checks that the others are answered throughout and that
// the server shuts down cleanly.
TEST(ServeStall, ClientsComingAndGoingWhileOthersAreAnswered) {
  const Served s = served("stall_churn", 16, 1, 80);
  testing::ServerProcess server(s.model, kChurnDomain, {"--workers", "2"}, "stall_churn_server");
  std::atomic<bool> done{false};
  std::atomic<int> failed{0}, calls{0};
  std::vector<std::thread> loaders;
  // Each loader keeps 8 calls in flight, so that replies are being written most of the time.
  for (int l = 0; l < 3; ++l)
    loaders.emplace_back([&] {
      auto c = testing::connect(kChurnDomain);
      if (!c) return (void)++failed;
      std::deque<std::future<ScoreOutcome>> flying;
      while (!done.load() || !flying.empty()) {
        if (!done.load() && flying.size() < 8) {
          flying.push_back(c->score_async(testing::view(s.q), 10));
          continue;
        }
        ScoreOutcome o = flying.front().get();
        flying.pop_front();
        if (!o.status.is_ok() || o.reply.probabilities != s.truth.probabilities) ++failed;
        ++calls;
      }
    });
  // Clients that connect, make one call and leave, one after the other.
  int churned = 0;
  bool churn_ok = true;
  for (; churned < 40 && churn_ok && failed.load() == 0; ++churned) {
    auto c = testing::connect(kChurnDomain);
    ScoreReply r;
    churn_ok = c && c->score(testing::view(s.q), 10, &r).is_ok();
  }
  done = true;
  for (auto& t : loaders) t.join();
  EXPECT_TRUE(churn_ok) << "client " << churned << " of those coming and going failed";
  EXPECT_EQ(failed.load(), 0) << server.log();
  EXPECT_GT(calls.load(), 100);
  server.kill(SIGTERM);
  const int status = server.wait();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the server " << testing::describe_wait_status(status) << " after " << churned
      << " clients came and went; its log:\n"
      << server.log();
}

}  // namespace
}  // namespace pivot::dds
