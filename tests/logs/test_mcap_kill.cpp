// A writer process killed with SIGKILL mid-stream: `pivot log recover` brings back every message of
// every chunk that had completed, and the recovered file is complete and valid (the independent
// Node reader checks it too, through the sidecar written here).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "mcap_test_util.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {
namespace {

// Message i's payload, a pure function of i, so the parent knows what every message held.
Bytes payload(std::uint32_t i) {
  Bytes b(64 + i % 200);
  for (std::size_t k = 0; k < b.size(); ++k)
    b[k] = static_cast<std::uint8_t>((i * 31 + k * 7) & 0xFF);
  return b;
}

// Child: writes messages until killed, reporting on `fd` the message count after each chunk.
[[noreturn]] void run_writer(const std::string& path, int fd) {
  McapWriter w;
  WriterOptions o;
  o.chunk_size = 16 * 1024;
  o.compression = Compression::kZstd;
  o.on_chunk_written = [fd](std::uint64_t, std::uint64_t messages) {
    if (::write(fd, &messages, sizeof messages) != sizeof messages) _exit(3);
  };
  if (!w.open(path, o).is_ok()) _exit(2);
  std::uint16_t s = 0, c = 0;
  if (!w.add_schema("kill.Test", "x-test", Bytes{1, 2}, s).is_ok() ||
      !w.add_channel(s, "/stream", "x-test", {}, c).is_ok())
    _exit(2);
  for (std::uint32_t i = 0; i < 50000000; ++i) {
    const Bytes data = payload(i);
    if (!w.write({c, i, 1000000ull * i, 1000000ull * i, data}).is_ok()) _exit(4);
  }
  _exit(5);  // never reached in the test: the parent kills us first
}

TEST(Kill, RecoverBringsBackEveryCompletedChunk) {
  const std::string killed = testing::log_dir() + "/kill_partial.bin";
  const std::string recovered = testing::log_dir() + "/kill_recovered.mcap";
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[0]);
    run_writer(killed, pipefd[1]);
  }
  ::close(pipefd[1]);
  // Let at least 20 chunks complete, then kill without warning.
  std::uint64_t messages = 0, reports = 0;
  while (reports < 20 && ::read(pipefd[0], &messages, sizeof messages) == sizeof messages)
    ++reports;
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "the writer finished before it was killed";
  // Reports that were in flight when we stopped reading are chunks that completed too.
  std::uint64_t late = 0;
  while (::read(pipefd[0], &late, sizeof late) == sizeof late) messages = late;
  ::close(pipefd[0]);
  ASSERT_GE(reports, 20u);

  // The killed file is not a complete MCAP file; the command-line recovery makes it one.
  McapReader broken;
  EXPECT_FALSE(broken.open(killed).is_ok());
  const std::string cmd =
      std::string(PIVOT_BINARY) + " log recover " + killed + " " + recovered + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const Status valid = validate_mcap(recovered);
  ASSERT_TRUE(valid.is_ok()) << valid.message();

  McapReader r;
  ASSERT_TRUE(r.open(recovered).is_ok());
  testing::Sidecar truth;
  truth.schema_names = {"kill.Test"};
  std::uint32_t next = 0;
  ASSERT_TRUE(r.read_messages({}, [&](const MessageEvent& e) {
                 EXPECT_EQ(e.message.sequence, next);
                 EXPECT_EQ(Bytes(e.message.data.begin(), e.message.data.end()), payload(next));
                 ++next;
                 return true;
               }).is_ok());
  // Every message of every completed chunk; at most the chunk being written when killed is lost.
  EXPECT_GE(next, messages);
  for (std::uint32_t i = 0; i < next; ++i) {
    truth.messages.push_back({"/stream", 0, i, 1000000ull * i, 1000000ull * i, payload(i), ""});
  }
  truth.write(recovered);
  std::remove(killed.c_str());
}

}  // namespace
}  // namespace pivot::logs
