// `pivot replay` and `pivot log diff` through the command: a command run twice writes the same
// bytes and replays bit for bit; a log with one number changed is reported with its topic and
// field and exits non-zero; bad logs are one-line errors that write nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "pivot/RunInfo.pb.h"
#include "pivot/SimState.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_writer.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot {
namespace {

namespace fs = std::filesystem;

const std::string kDir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/replay";

struct Result {
  int rc = -1;
  std::string output;  // stdout and stderr
};

Result run(const std::string& command) {
  Result r;
  std::FILE* p = popen(("cd " + kDir + " && " + command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string pivot(const std::string& args) { return std::string(PIVOT_BINARY) + " " + args; }

std::string bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class Replay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(kDir);
    fs::create_directories(kDir + "/first");
    fs::create_directories(kDir + "/second");
  }
};

const char* kPush = "sim push --seed 3 --duration 0.3 --out push.mcap";

TEST_F(Replay, TheSameCommandTwiceWritesTheSameBytesAndReplaysBitForBit) {
  ASSERT_EQ(run("cd first && " + pivot(kPush)).rc, 0);
  ASSERT_EQ(run("cd second && " + pivot(kPush)).rc, 0);
  const std::string first = bytes(kDir + "/first/push.mcap");
  ASSERT_GT(first.size(), 1000u);
  EXPECT_TRUE(first == bytes(kDir + "/second/push.mcap")) << "two runs wrote different logs";
  const Result r = run(pivot("replay first/push.mcap"));
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("/sim/state                        31 equal       0 differing"),
            std::string::npos)
      << r.output;
  EXPECT_NE(
      r.output.find("first/push.mcap: replay first/push.replay.mcap is identical, bit for bit"),
      std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(kDir + "/first/push.replay.mcap"));
  EXPECT_FALSE(fs::exists(kDir + "/first/push.replay.mcap.partial"));
  // The two runs' logs agree with `log diff` too, and /run/info records the command line.
  EXPECT_EQ(run(pivot("log diff first/push.mcap second/push.mcap")).rc, 0);
  const Result info = run(pivot("log cat first/push.mcap --topic /run/info"));
  EXPECT_NE(info.output.find(R"("argv":[")"), std::string::npos) << info.output;
  EXPECT_NE(
      info.output.find(R"("sim","push","--seed","3","--duration","0.3","--out","push.mcap"])"),
      std::string::npos)
      << info.output;
  EXPECT_NE(info.output.find(R"("compiler":")"), std::string::npos) << info.output;
}

// A copy of `in` with /sim/state message `index`'s joint_positions[2] moved by `delta`.
void write_altered(const std::string& in, const std::string& out, std::size_t index, double delta) {
  logs::McapReader reader;
  ASSERT_TRUE(reader.open(in).is_ok());
  logs::McapWriter writer;
  ASSERT_TRUE(writer.open(out).is_ok());
  std::map<std::uint16_t, std::uint16_t> schema_ids, channel_ids;
  for (const auto& [id, s] : reader.schemas())
    ASSERT_TRUE(writer.add_schema(s.name, s.encoding, s.data, schema_ids[id]).is_ok());
  for (const auto& [id, c] : reader.channels())
    ASSERT_TRUE(writer
                    .add_channel(c.schema_id ? schema_ids.at(c.schema_id) : 0, c.topic,
                                 c.message_encoding, c.metadata, channel_ids[id])
                    .is_ok());
  std::size_t k = 0;
  std::string altered;
  ASSERT_TRUE(
      reader
          .read_messages(
              {},
              [&](const logs::MessageEvent& e) {
                logs::MessageView m = e.message;
                m.channel_id = channel_ids.at(e.channel.id);
                if (e.channel.topic == "/sim/state" && k++ == index) {
                  pivot::SimState s;
                  EXPECT_TRUE(s.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
                  EXPECT_GT(s.joint_positions_size(), 2);
                  s.set_joint_positions(2, s.joint_positions(2) + delta);
                  altered = s.SerializeAsString();
                  m.data = {reinterpret_cast<const std::uint8_t*>(altered.data()), altered.size()};
                }
                EXPECT_TRUE(writer.write(m).is_ok());
                return true;
              })
          .is_ok());
  ASSERT_TRUE(writer.close().is_ok());
}

TEST_F(Replay, AnAlteredLogIsReportedWithItsTopicAndField) {
  ASSERT_EQ(run("cd first && " + pivot(kPush)).rc, 0);
  write_altered(kDir + "/first/push.mcap", kDir + "/altered.mcap", 10, 1e-6);
  const Result r = run(pivot("replay altered.mcap --out altered_replay.mcap"));
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("/sim/state                        30 equal       1 differing       0 "
                          "missing       0 extra"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("first divergence: /sim/state message 10 at 0.100000000 s, "
                          "joint_positions[2]: "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("pivot: error: altered.mcap: the replay altered_replay.mcap diverged"),
            std::string::npos)
      << r.output;
  // Within a tolerance larger than the change it agrees; within a smaller one it does not.
  EXPECT_EQ(run(pivot("replay altered.mcap --out altered_replay.mcap --tolerance 1e-5")).rc, 0);
  EXPECT_EQ(run(pivot("replay altered.mcap --out altered_replay.mcap --tolerance 1e-7,1e-7")).rc,
            1);
  EXPECT_EQ(run(pivot("log diff altered.mcap first/push.mcap")).rc, 1);
}

// A log holding only `info` on /run/info (none when null) and one SimState.
std::string write_log(const std::string& name, const pivot::RunInfo* info) {
  const std::string path = kDir + "/" + name;
  logs::Recorder rec;
  EXPECT_TRUE(rec.open(path).is_ok());
  if (info) {
    EXPECT_TRUE(rec.write("/run/info", *info, 0).is_ok());
  }
  EXPECT_TRUE(rec.write("/sim/state", pivot::SimState(), 0).is_ok());
  EXPECT_TRUE(rec.close().is_ok());
  return name;
}

pivot::RunInfo push_info(const std::string& version) {
  pivot::RunInfo info;
  info.set_command("pivot sim push");
  info.set_version(version);
  for (const char* a : {"pivot", "sim", "push", "--seed", "3", "--duration", "0.05"})
    info.add_argv(a);
  return info;
}

// The error line, the exit status 1, and nothing written.
void expect_error(const std::string& args, const std::string& line) {
  fs::remove(kDir + "/bad.replay.mcap");
  const Result r = run(pivot("replay " + args + " --out bad.replay.mcap"));
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_EQ(r.output, line + "\n");
  EXPECT_FALSE(fs::exists(kDir + "/bad.replay.mcap"));
  EXPECT_FALSE(fs::exists(kDir + "/bad.replay.mcap.partial"));
}

TEST_F(Replay, BadLogsAreOneLineErrors) {
  expect_error("none.mcap", "pivot: error: none.mcap: no such file");
  expect_error(write_log("no_info.mcap", nullptr),
               "pivot: error: no_info.mcap has no /run/info: it does not say which command "
               "wrote it");
  pivot::RunInfo old;
  old.set_command("pivot sim push");
  old.set_version("0.1.0");
  expect_error(write_log("old.mcap", &old),
               "pivot: error: old.mcap: its /run/info records no command line (written by pivot "
               "0.1.0 before logs recorded theirs): rerun 'pivot sim push' by hand");
  pivot::RunInfo unknown = push_info("0.1.0");
  unknown.clear_argv();
  for (const char* a : {"pivot", "log", "info", "x.mcap"}) unknown.add_argv(a);
  expect_error(write_log("unknown.mcap", &unknown),
               "pivot: error: unknown.mcap: unknown command 'log info x.mcap' in /run/info (replay "
               "reruns sim push, sim scene, skill, run, demo, perceive)");
  const pivot::RunInfo other = push_info("0.0.9");
  expect_error(write_log("other.mcap", &other),
               "pivot: error: other.mcap was written by pivot 0.0.9, this is pivot 0.1.0: another "
               "version's log differs by design (--tolerance or --force compares anyway)");
  // Forced, it runs and compares: the hand-written log has none of the rerun's messages.
  const Result forced = run(pivot("replay other.mcap --force --out forced.mcap"));
  EXPECT_EQ(forced.rc, 1);
  EXPECT_NE(forced.output.find("pivot replay: warning: other.mcap was written by pivot 0.0.9, "
                               "this is pivot 0.1.0\n"),
            std::string::npos)
      << forced.output;
  EXPECT_NE(forced.output.find("/sim/world                         0 equal"), std::string::npos)
      << forced.output;
  pivot::RunInfo failing = push_info("0.1.0");
  failing.set_argv(4, "three");
  const std::string f = write_log("failing.mcap", &failing);
  const Result r = run(pivot("replay failing.mcap --out bad.replay.mcap"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("pivot: Could not convert: --seed = three (see --help)\npivot: error: "
                          "replay: the rerun exited with 104; nothing written\n"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(kDir + "/bad.replay.mcap"));
  EXPECT_FALSE(fs::exists(kDir + "/bad.replay.mcap.partial"));
}

TEST_F(Replay, ATruncatedLogAsksForRecovery) {
  ASSERT_EQ(run("cd first && " + pivot(kPush)).rc, 0);
  const std::string whole = bytes(kDir + "/first/push.mcap");
  std::ofstream(kDir + "/cut.mcap", std::ios::binary) << whole.substr(0, whole.size() / 2);
  const Result r = run(pivot("replay cut.mcap --out bad.replay.mcap"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("pivot: error: cut.mcap: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("; to replay it, `pivot log recover cut.mcap FIXED.mcap` first and "
                          "replay FIXED.mcap\n"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(kDir + "/bad.replay.mcap"));
}

TEST_F(Replay, BadTolerancesAndOutputsAreRefused) {
  ASSERT_EQ(run("cd first && " + pivot(kPush)).rc, 0);
  for (const char* t : {"x", "-1", "1,", "1,2,3", "nan"}) {
    const Result r = run(pivot(std::string("replay first/push.mcap --tolerance ") + t));
    EXPECT_EQ(r.rc, 1);
    EXPECT_EQ(r.output,
              "pivot: error: --tolerance: expected ABS[,REL], non-negative numbers, got '" +
                  std::string(t) + "'\n");
  }
  const Result same = run(pivot("replay first/push.mcap --out first/../first/push.mcap"));
  EXPECT_EQ(same.rc, 1);
  EXPECT_EQ(same.output,
            "pivot: error: replay: --out must differ from LOG (the input is never overwritten)\n");
}

}  // namespace
}  // namespace pivot
