// The inference queue (one worker, in order, bounded, exceptions to the caller) and the session
// store (unique ids, idle expiry, eviction of the longest idle when full).
#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <thread>

#include "server/inference_queue.h"
#include "server/sessions.h"

namespace slv::server {
namespace {

TEST(InferenceQueue, RunsJobsOnOneWorkerInOrderAndReturnsTheirResults) {
  InferenceQueue queue(8);
  std::vector<std::thread::id> workers(4);
  std::vector<int> order;
  std::vector<std::thread> clients;
  for (int i = 0; i < 4; ++i) {
    clients.emplace_back([&, i] {
      const int r = queue.run([&, i] {
        workers[size_t(i)] = std::this_thread::get_id();
        order.push_back(i);  // only the worker touches it
        return i * 10;
      });
      EXPECT_EQ(r, i * 10);
    });
  }
  for (auto& c : clients) c.join();
  EXPECT_EQ(order.size(), 4u);
  for (const auto& w : workers) EXPECT_EQ(w, workers[0]);
  EXPECT_NE(workers[0], std::this_thread::get_id());
}

TEST(InferenceQueue, AJobsExceptionReachesItsCaller) {
  InferenceQueue queue(1);
  EXPECT_THROW(queue.run([]() -> int { throw std::invalid_argument("bad"); }),
               std::invalid_argument);
  EXPECT_EQ(queue.run([] { return 3; }), 3);
}

TEST(InferenceQueue, AFullQueueRefusesAtOnce) {
  InferenceQueue queue(2);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> started{0};
  std::vector<std::thread> clients;
  clients.emplace_back([&] {
    queue.run([&] {
      ++started;
      released.wait();
      return 0;
    });
  });
  while (started == 0) std::this_thread::yield();  // the worker is busy now
  for (int i = 0; i < 2; ++i) clients.emplace_back([&] { queue.run([] { return 0; }); });
  while (queue.waiting() < 2) std::this_thread::yield();
  EXPECT_THROW(queue.run([] { return 0; }), QueueFull);
  release.set_value();
  for (auto& c : clients) c.join();
  EXPECT_EQ(queue.waiting(), 0u);
}

TEST(SessionStore, IdsAreUniqueHexAndSessionsCanBeFoundAndErased) {
  SessionStore store(100, std::chrono::hours(1));
  std::set<std::string> ids;
  for (int i = 0; i < 50; ++i) {
    const auto s = store.create({}, nlohmann::json::object());
    EXPECT_TRUE(std::regex_match(s->id, std::regex("[0-9a-f]{32}"))) << s->id;
    ids.insert(s->id);
  }
  EXPECT_EQ(ids.size(), 50u);
  const std::string id = *ids.begin();
  EXPECT_NE(store.find(id), nullptr);
  EXPECT_TRUE(store.erase(id));
  EXPECT_EQ(store.find(id), nullptr);
  EXPECT_FALSE(store.erase(id));
  EXPECT_EQ(store.size(), 49u);
}

TEST(SessionStore, IdleSessionsExpire) {
  // Wide margins: a loaded machine may oversleep by tens of milliseconds.
  SessionStore store(10, std::chrono::milliseconds(300));
  const std::string idle = store.create({}, {})->id, used = store.create({}, {})->id;
  for (int i = 0; i < 8; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_NE(store.find(used), nullptr);
  }
  EXPECT_EQ(store.find(idle), nullptr);
  EXPECT_EQ(store.size(), 1u);
  EXPECT_EQ(store.evicted(), 1u);
}

TEST(SessionStore, WhenFullTheLongestIdleGoes) {
  SessionStore store(2, std::chrono::hours(1));
  const std::string a = store.create({}, {})->id;
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const std::string b = store.create({}, {})->id;
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_NE(store.find(a), nullptr);  // now b is the longest idle
  const std::string c = store.create({}, {})->id;
  EXPECT_NE(store.find(a), nullptr);
  EXPECT_EQ(store.find(b), nullptr);
  EXPECT_NE(store.find(c), nullptr);
  EXPECT_EQ(store.evicted(), 1u);
}

}  // namespace
}  // namespace slv::server
