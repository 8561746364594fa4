// The server's dynamic batcher: batches fill up to max_params, never split a request, wait at most
// max_delay for company, keep FIFO order, hand out what is queued after close, and scene identity
// is by bytes.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "batcher.hpp"

namespace pivot::dds::internal {
namespace {

Job job(std::uint64_t id, int n, std::vector<float> object = {1, 2, 3}) {
  Job j;
  j.request_id = id;
  j.n = n;
  j.object_xyz = std::move(object);
  j.env_xyz = {4, 5, 6};
  j.received = std::chrono::steady_clock::now();
  j.scene_hash = scene_hash(j.object_xyz, j.env_xyz);
  return j;
}

std::vector<std::uint64_t> ids(const std::vector<Job>& batch) {
  std::vector<std::uint64_t> out;
  for (const Job& j : batch) out.push_back(j.request_id);
  return out;
}

TEST(ServeBatcher, FillsUpToMaxParamsInOrderWithoutSplitting) {
  Batcher b(10, 1000.0);  // a long delay: only the size limit ends these batches
  for (std::uint64_t i = 1; i <= 5; ++i) b.push(job(i, 4));
  std::vector<Job> batch;
  ASSERT_TRUE(b.pop_batch(&batch));
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{1, 2}));  // 8 params; a third would be 12
  ASSERT_TRUE(b.pop_batch(&batch));
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{3, 4}));
  b.push(job(6, 25));  // larger than max_params alone: a batch of its own
  ASSERT_TRUE(b.pop_batch(&batch));
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{5}));
  ASSERT_TRUE(b.pop_batch(&batch));
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{6}));
}

TEST(ServeBatcher, WaitsForCompanyAtMostMaxDelay) {
  Batcher b(100, 50.0);
  b.push(job(1, 1));
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    b.push(job(2, 1));
  });
  std::vector<Job> batch;
  ASSERT_TRUE(b.pop_batch(&batch));
  late.join();
  // The second request came within the delay, so both are in one batch.
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{1, 2}));
  // Alone, a request is handed out once the delay has passed since it arrived.
  b.push(job(3, 1));
  ASSERT_TRUE(b.pop_batch(&batch));
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{3}));
  EXPECT_GE(std::chrono::steady_clock::now() - batch[0].received, std::chrono::milliseconds(50));
}

TEST(ServeBatcher, CloseHandsOutQueuedJobsThenEnds) {
  Batcher b(100, 10000.0);
  b.push(job(1, 3));
  b.close();
  std::vector<Job> batch;
  ASSERT_TRUE(b.pop_batch(&batch));  // no 10 s wait after close
  EXPECT_EQ(ids(batch), (std::vector<std::uint64_t>{1}));
  EXPECT_FALSE(b.pop_batch(&batch));
  EXPECT_TRUE(batch.empty());
}

TEST(ServeBatcher, SceneIdentityIsByBytes) {
  EXPECT_TRUE(same_scene(job(1, 1), job(2, 1)));
  EXPECT_FALSE(same_scene(job(1, 1), job(2, 1, {1, 2, 3.5f})));
  // Moving a value from one cloud to the other changes the scene.
  Job a = job(1, 1, {1, 2});
  a.env_xyz = {3, 4, 5, 6};
  a.scene_hash = scene_hash(a.object_xyz, a.env_xyz);
  Job b = job(2, 1, {1, 2, 3});
  b.env_xyz = {4, 5, 6};
  b.scene_hash = scene_hash(b.object_xyz, b.env_xyz);
  EXPECT_NE(a.scene_hash, b.scene_hash);
  EXPECT_FALSE(same_scene(a, b));
}

}  // namespace
}  // namespace pivot::dds::internal
