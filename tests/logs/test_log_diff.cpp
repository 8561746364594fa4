// diff_logs: equal logs agree; one changed number, string, count or log time is found with its
// topic, index, time, field path and both values; the tolerance absorbs numbers only.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "pivot/RunInfo.pb.h"
#include "pivot/SimState.pb.h"
#include "pivot/logs/log_diff.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot::logs {
namespace {

// A log of one RunInfo and `n` SimStates at 10 ms steps; `edit` may change the k-th state.
std::string write_log(const std::string& name, int n,
                      const std::function<void(int, pivot::SimState&)>& edit = {}) {
  const std::string path = std::string(PIVOT_TEST_SCRATCH_DIR) + "/log_diff_" + name + ".mcap";
  Recorder rec;
  EXPECT_TRUE(rec.open(path).is_ok());
  pivot::RunInfo info;
  info.set_command("test");
  info.add_argv("pivot");
  info.add_argv(name);
  EXPECT_TRUE(rec.write("/run/info", info, 0).is_ok());
  for (int k = 0; k < n; ++k) {
    pivot::SimState s;
    s.set_time(0.01 * k);
    for (int j = 0; j < 7; ++j) s.add_joint_positions(0.1 * j + 0.001 * k);
    if (edit) edit(k, s);
    EXPECT_TRUE(rec.write("/sim/state", s, 10'000'000ull * k).is_ok());
  }
  EXPECT_TRUE(rec.close().is_ok());
  return path;
}

DiffOptions ignoring_argv() {
  DiffOptions o;
  o.ignore["/run/info"] = {"argv"};
  return o;
}

TEST(LogDiff, AGivenLogAgreesWithItsCopy) {
  const std::string a = write_log("a", 20), b = write_log("b", 20);
  DiffReport r;
  ASSERT_TRUE(diff_logs(a, b, ignoring_argv(), r).is_ok());
  EXPECT_TRUE(r.equal());
  EXPECT_EQ(r.topics.at("/sim/state").equal, 20u);
  EXPECT_EQ(r.topics.at("/run/info").equal, 1u);
  // Without the ignore, the argv element that differs is named.
  ASSERT_TRUE(diff_logs(a, b, {}, r).is_ok());
  ASSERT_FALSE(r.equal());
  EXPECT_EQ(r.first->topic, "/run/info");
  EXPECT_EQ(r.first->field, "argv[1]");
  EXPECT_EQ(r.first->a, "\"a\"");
  EXPECT_EQ(r.first->b, "\"b\"");
}

TEST(LogDiff, OneChangedNumberIsNamedAndTheToleranceAbsorbsIt) {
  const std::string a = write_log("a", 20);
  const std::string b = write_log("changed", 20, [](int k, pivot::SimState& s) {
    if (k == 12) s.set_joint_positions(3, s.joint_positions(3) + 1e-9);
  });
  DiffReport r;
  ASSERT_TRUE(diff_logs(a, b, ignoring_argv(), r).is_ok());
  ASSERT_FALSE(r.equal());
  EXPECT_EQ(r.first->topic, "/sim/state");
  EXPECT_EQ(r.first->index, 12u);
  EXPECT_EQ(r.first->log_time, 120'000'000u);
  EXPECT_EQ(r.first->field, "joint_positions[3]");
  EXPECT_EQ(r.first->a, "0.31200000000000006");  // 0.1 · 3 + 0.001 · 12
  EXPECT_EQ(r.first->b, "0.31200000100000008");
  EXPECT_EQ(r.topics.at("/sim/state").equal, 19u);
  EXPECT_EQ(r.topics.at("/sim/state").differing, 1u);
  DiffOptions o = ignoring_argv();
  o.tolerance = Tolerance{1e-8, 0};
  ASSERT_TRUE(diff_logs(a, b, o, r).is_ok());
  EXPECT_TRUE(r.equal());
  o.tolerance = Tolerance{0, 1e-8};  // relative: 1e-9 / 0.312 is 3.2e-9
  ASSERT_TRUE(diff_logs(a, b, o, r).is_ok());
  EXPECT_TRUE(r.equal());
  o.tolerance = Tolerance{1e-10, 1e-10};
  ASSERT_TRUE(diff_logs(a, b, o, r).is_ok());
  EXPECT_FALSE(r.equal());
}

TEST(LogDiff, StringsAndCountsMustMatchUnderATolerance) {
  const std::string a = write_log("a", 20);
  const std::string b = write_log("fewer", 20, [](int k, pivot::SimState& s) {
    if (k == 5) s.mutable_joint_positions()->RemoveLast();
  });
  DiffOptions o = ignoring_argv();
  o.tolerance = Tolerance{1, 1};
  DiffReport r;
  ASSERT_TRUE(diff_logs(a, b, o, r).is_ok());
  ASSERT_FALSE(r.equal());
  EXPECT_EQ(r.first->field, "joint_positions");
  EXPECT_EQ(r.first->a, "7 elements");
  EXPECT_EQ(r.first->b, "6 elements");
  o.ignore["/run/info"].clear();
  const std::string c = write_log("c", 20);
  ASSERT_TRUE(diff_logs(a, c, o, r).is_ok());
  ASSERT_FALSE(r.equal());
  EXPECT_EQ(r.first->topic, "/run/info");
  EXPECT_EQ(r.first->field, "argv[1]");
}

TEST(LogDiff, MissingAndExtraMessagesAreCounted) {
  const std::string a = write_log("a", 20), shorter = write_log("shorter", 17);
  DiffReport r;
  ASSERT_TRUE(diff_logs(a, shorter, ignoring_argv(), r).is_ok());
  ASSERT_FALSE(r.equal());
  EXPECT_EQ(r.topics.at("/sim/state").missing, 3u);
  EXPECT_EQ(r.first->field, "(missing)");
  EXPECT_EQ(r.first->index, 17u);
  EXPECT_EQ(r.first->log_time, 170'000'000u);
  ASSERT_TRUE(diff_logs(shorter, a, ignoring_argv(), r).is_ok());
  EXPECT_EQ(r.topics.at("/sim/state").extra, 3u);
  EXPECT_EQ(r.first->field, "(extra)");
}

TEST(LogDiff, TheEarliestDivergenceWinsAcrossTopics) {
  const std::string a = write_log("a", 20);
  const std::string b = write_log("late", 20, [](int k, pivot::SimState& s) {
    if (k >= 15) s.set_time(-1);
  });
  DiffReport r;
  ASSERT_TRUE(diff_logs(a, b, {}, r).is_ok());  // /run/info differs at t = 0, before /sim/state
  EXPECT_EQ(r.first->topic, "/run/info");
  ASSERT_TRUE(diff_logs(a, b, ignoring_argv(), r).is_ok());
  EXPECT_EQ(r.first->topic, "/sim/state");
  EXPECT_EQ(r.first->field, "time");
  EXPECT_EQ(r.topics.at("/sim/state").differing, 5u);
}

TEST(LogDiff, AnUnreadableLogIsAnErrorNamingIt) {
  DiffReport r;
  const Status s = diff_logs("/nonexistent.mcap", write_log("a", 1), {}, r);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("/nonexistent.mcap: "), std::string::npos) << s.message();
}

}  // namespace
}  // namespace pivot::logs
