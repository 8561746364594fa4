// The two transports the other tests do not use. Shared memory: replies equal the in-process
// engine's, up to the largest request the server takes (4,096 parameters, 200 KB); a SIGKILLed
// server's files stay in /dev/shm and remove_stale_shm_files removes exactly those, not a living
// server's, which still answers and leaves nothing behind when it shuts down. UDP on every
// interface with multicast discovery (skipped where no multicast interface is up): replies equal
// the engine's.
#include <ifaddrs.h>
#include <net/if.h>
#include <sys/file.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "serve_test_util.hpp"

namespace pivot::dds {
namespace {

constexpr int kShmDomain = 66;
constexpr int kUdpDomain = 67;
constexpr int kShmStaleDomain = 68;
constexpr const char* kShmDir = "/dev/shm";

std::set<std::string> fast_dds_files() {
  std::set<std::string> out;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(kShmDir, ec), end; !ec && it != end; it.increment(ec))
    if (const std::string n = it->path().filename().string();
        n.starts_with("fastrtps_") || n.starts_with("sem.fastrtps_"))
      out.insert(n);
  return out;
}

// Whether some living process holds the lock of a Fast DDS lock file.
bool lock_held(const std::string& name) {
  const int fd = ::open((std::string(kShmDir) + "/" + name).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);
  return held;
}

bool is_lock_file(const std::string& n) { return n.ends_with("_el") || n.ends_with("_sl"); }

void expect_parity(Client& client, inference::Engine& engine, const inference::ModelConfig& config,
                   std::initializer_list<int> sizes, const std::string& log) {
  for (int n : sizes) {
    const SceneQuery q = random_scene(config, n, 300 + static_cast<std::uint64_t>(n));
    ScoreReply reply;
    const logs::Status st = client.score(testing::view(q), 20, &reply);
    ASSERT_TRUE(st.is_ok()) << st.message() << "\n" << log;
    ASSERT_EQ(reply.status, ReplyStatus::kOk) << reply.message;
    EXPECT_EQ(reply.probabilities, testing::engine_truth(engine, q).probabilities) << "size " << n;
  }
}

TEST(ServeTransports, SharedMemoryRepliesEqualTheEngine) {
  if (!std::filesystem::is_directory(kShmDir)) GTEST_SKIP() << kShmDir << " is not a directory";
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("shm", config, 14);
  auto engine = testing::make_engine(model, 4096);
  testing::ServerProcess server(model, kShmDomain, {}, "shm_server", TransportKind::kShm);
  auto client = testing::connect(kShmDomain, TransportKind::kShm);
  ASSERT_TRUE(client) << server.log();
  expect_parity(*client, *engine, config, {1, 256, 4096}, server.log());
  server.kill(SIGTERM);
  const int status = server.wait();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << server.log();
}

// A client that asks once and exits (a process of its own, so that this test maps nothing).
int score_once(int domain, const std::string& log) {
  const std::string cmd = std::string(PIVOT_DDS_BINARY) + " score server --domain " +
                          std::to_string(domain) + " --transport shm --seed 3 --params 4 > " + log +
                          " 2>&1";
  return std::system(cmd.c_str());
}

TEST(ServeTransports, StaleSharedMemoryFilesOfAKilledServerAreRemoved) {
  if (!std::filesystem::is_directory(kShmDir)) GTEST_SKIP() << kShmDir << " is not a directory";
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("shm_stale", config, 16);
  const std::set<std::string> before = fast_dds_files();
  // A living server whose files must survive the cleaning. It starts first: a new shared-memory
  // participant reclaims dead owners' segments itself, which would hide what the cleaner does.
  testing::ServerProcess living(model, kShmDomain, {}, "shm_living", TransportKind::kShm);
  ASSERT_EQ(score_once(kShmDomain, testing::scratch("shm_score1.log")), 0) << living.log();
  std::set<std::string> alive;
  for (const std::string& n : fast_dds_files())
    if (!before.contains(n)) alive.insert(n);
  ASSERT_FALSE(alive.empty());

  // A server on another domain (other ports), killed after answering a client: its files stay.
  auto killed = std::make_unique<testing::ServerProcess>(
      model, kShmStaleDomain, std::vector<std::string>{}, "shm_killed", TransportKind::kShm);
  ASSERT_EQ(score_once(kShmStaleDomain, testing::scratch("shm_score2.log")), 0) << killed->log();
  killed->kill(SIGKILL);
  (void)killed->wait();
  killed.reset();
  std::set<std::string> stale;
  for (const std::string& n : fast_dds_files())
    if (!before.contains(n) && !alive.contains(n)) stale.insert(n);
  int free_locks = 0;
  for (const std::string& n : stale) free_locks += is_lock_file(n) && !lock_held(n);
  ASSERT_GT(free_locks, 0) << "the killed server left no lock files";

  // The cleaner leaves files younger than 1 s alone (their creator may not hold the lock yet).
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  int removed = 0;
  const logs::Status st = remove_stale_shm_files(kShmDir, &removed);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_GE(removed, static_cast<int>(stale.size()));
  const std::set<std::string> after = fast_dds_files();
  for (const std::string& n : stale) EXPECT_FALSE(after.contains(n)) << n << " is stale, kept";
  for (const std::string& n : alive)
    if (is_lock_file(n) || after.contains(n + "_el") || after.contains(n + "_sl")) {
      EXPECT_TRUE(after.contains(n)) << n << " belongs to the living server, removed";
    }
  // The living server still answers, and leaves nothing behind when it shuts down.
  ASSERT_EQ(score_once(kShmDomain, testing::scratch("shm_score3.log")), 0) << living.log();
  living.kill(SIGTERM);
  const int status = living.wait();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << living.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  ASSERT_TRUE(remove_stale_shm_files(kShmDir).is_ok());
  for (const std::string& n : fast_dds_files())
    EXPECT_TRUE(before.contains(n)) << n << " is left in " << kShmDir;

  // A directory that cannot be read is named.
  const logs::Status bad = remove_stale_shm_files("/nonexistent-shm-dir");
  ASSERT_FALSE(bad.is_ok());
  EXPECT_NE(bad.message().find("/nonexistent-shm-dir"), std::string::npos) << bad.message();
}

bool multicast_interface_up() {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool found = false;
  for (ifaddrs* a = list; a != nullptr && !found; a = a->ifa_next) {
    const unsigned want = IFF_UP | IFF_RUNNING | IFF_MULTICAST;
    found = a->ifa_addr != nullptr && a->ifa_addr->sa_family == AF_INET &&
            (a->ifa_flags & want) == want && (a->ifa_flags & IFF_LOOPBACK) == 0;
  }
  freeifaddrs(list);
  return found;
}

TEST(ServeTransports, UdpOnEveryInterface) {
  if (!multicast_interface_up())
    GTEST_SKIP() << "no IPv4 multicast interface is up for UDP discovery";
  const auto config = testing::small_config(false);
  const std::string model = testing::write_model("udp", config, 15);
  auto engine = testing::make_engine(model, 512);
  testing::ServerProcess server(model, kUdpDomain, {}, "udp_server", TransportKind::kUdp);
  auto client = testing::connect(kUdpDomain, TransportKind::kUdp);
  ASSERT_TRUE(client) << server.log();
  expect_parity(*client, *engine, config, {1, 256, 512}, server.log());
}

}  // namespace
}  // namespace pivot::dds
