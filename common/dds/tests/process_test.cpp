// Unit tests of retarget/dds/process.hpp and blocking_queue.hpp (no DDS entities).
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <thread>

#include <gtest/gtest.h>

#include "retarget/dds/blocking_queue.hpp"
#include "retarget/dds/process.hpp"

namespace retarget::dds {
namespace {

using std::chrono::milliseconds;

TEST(StateNames, EveryRetargetStateRoundTrips) {
  const std::pair<msg::RetargetState, const char*> expected[] = {
      {msg::RetargetState::RECEIVED, "received"},   {msg::RetargetState::REJECTED, "rejected"},
      {msg::RetargetState::PLANNED, "planned"},     {msg::RetargetState::PLAN_FAILED, "plan_failed"},
      {msg::RetargetState::EXECUTING, "executing"}, {msg::RetargetState::COMPLETED, "completed"},
      {msg::RetargetState::ABORTED, "aborted"},     {msg::RetargetState::COMMAND_ACCEPTED, "command_accepted"},
      {msg::RetargetState::COMMAND_REFUSED, "command_refused"},
  };
  for (const auto& [state, name] : expected) {
    EXPECT_EQ(ToString(state), name);
    ASSERT_TRUE(RetargetStateFromString(name).has_value()) << name;
    EXPECT_EQ(*RetargetStateFromString(name), state);
  }
  EXPECT_EQ(ToString(static_cast<msg::RetargetState>(99)), "unknown");
  EXPECT_FALSE(RetargetStateFromString("Completed").has_value());
  EXPECT_FALSE(RetargetStateFromString("").has_value());
}

TEST(StateNames, FinalStates) {
  EXPECT_FALSE(IsFinal(msg::RetargetState::RECEIVED));
  EXPECT_FALSE(IsFinal(msg::RetargetState::PLANNED));
  EXPECT_FALSE(IsFinal(msg::RetargetState::EXECUTING));
  EXPECT_TRUE(IsFinal(msg::RetargetState::REJECTED));
  EXPECT_TRUE(IsFinal(msg::RetargetState::PLAN_FAILED));
  EXPECT_TRUE(IsFinal(msg::RetargetState::COMPLETED));
  EXPECT_TRUE(IsFinal(msg::RetargetState::ABORTED));
  // The plant's reports on commands are not request states.
  EXPECT_FALSE(IsFinal(msg::RetargetState::COMMAND_ACCEPTED));
  EXPECT_FALSE(IsFinal(msg::RetargetState::COMMAND_REFUSED));
}

TEST(StateNames, SourceNames) {
  EXPECT_EQ(ToString(msg::StatusSource::SOURCE_PLANNER), "planner");
  EXPECT_EQ(ToString(msg::StatusSource::SOURCE_EXECUTOR), "executor");
  EXPECT_EQ(ToString(msg::StatusSource::SOURCE_PLANT_SIM), "plant_sim");
  EXPECT_EQ(ToString(static_cast<msg::StatusSource>(42)), "unknown");
}

TEST(StateNames, InitialStateRoundTrips) {
  EXPECT_EQ(ToString(msg::InitialState::FROM_REST), "from_rest");
  EXPECT_EQ(ToString(msg::InitialState::FROM_CURRENT), "from_current");
  EXPECT_EQ(*InitialStateFromString("from_rest"), msg::InitialState::FROM_REST);
  EXPECT_EQ(*InitialStateFromString("from_current"), msg::InitialState::FROM_CURRENT);
  EXPECT_FALSE(InitialStateFromString("rest").has_value());
}

TEST(WallClock, IsSecondsSinceTheEpoch) {
  const double before = WallClockSeconds();
  EXPECT_NEAR(before, static_cast<double>(std::time(nullptr)), 2.0);
  std::this_thread::sleep_for(milliseconds(20));
  const double elapsed = WallClockSeconds() - before;  // sub-second resolution
  EXPECT_GE(elapsed, 0.015);
  EXPECT_LT(elapsed, 2.0);
}

TEST(BlockingQueue, FifoAndDropsTheOldestWhenFull) {
  BlockingQueue<int> queue(3);
  for (int i = 1; i <= 5; ++i) EXPECT_TRUE(queue.Push(i));
  EXPECT_EQ(queue.Size(), 3u);
  EXPECT_EQ(queue.Dropped(), 2u);
  EXPECT_EQ(*queue.TryPop(), 3);
  EXPECT_EQ(queue.PopAll(), (std::vector<int>{4, 5}));
  EXPECT_FALSE(queue.TryPop().has_value());
  EXPECT_EQ(BlockingQueue<int>(0).Capacity(), 1u);
}

TEST(BlockingQueue, PopForTimesOutAndWakesOnPush) {
  BlockingQueue<int> queue;
  const auto started = std::chrono::steady_clock::now();
  EXPECT_FALSE(queue.PopFor(milliseconds(50)).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - started, milliseconds(50));

  std::thread producer([&queue] {
    std::this_thread::sleep_for(milliseconds(20));
    queue.Push(7);
  });
  const auto value = queue.PopFor(std::chrono::seconds(10));
  producer.join();
  ASSERT_TRUE(value.has_value());
  EXPECT_EQ(*value, 7);
}

TEST(BlockingQueue, CloseWakesWaitersAndRefusesPushes) {
  BlockingQueue<int> queue;
  queue.Push(1);
  std::thread closer([&queue] {
    std::this_thread::sleep_for(milliseconds(20));
    queue.Close();
  });
  EXPECT_EQ(*queue.PopFor(std::chrono::seconds(10)), 1);  // still drains what is queued
  const auto started = std::chrono::steady_clock::now();
  EXPECT_FALSE(queue.PopFor(std::chrono::seconds(10)).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(5));
  closer.join();
  EXPECT_FALSE(queue.Push(2));
}

// Shutdown state is process-wide and sticky, so each case runs in its own child process
// (gtest death tests, "threadsafe" style: re-executed, not just forked).
class Shutdown : public ::testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

TEST_F(Shutdown, SigtermRequestsShutdownAndWakesTheWaiter) {
  EXPECT_EXIT(
      {
        InstallShutdownHandlers();
        if (ShutdownRequested() || WaitForShutdownFor(milliseconds(20))) std::_Exit(10);
        std::thread sender([] {
          std::this_thread::sleep_for(milliseconds(30));
          ::kill(::getpid(), SIGTERM);
        });
        const bool woke = WaitForShutdownFor(std::chrono::seconds(20));
        sender.join();
        std::_Exit(woke && ShutdownRequested() && ShutdownSignal() == SIGTERM ? 0 : 11);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST_F(Shutdown, SigintRequestsShutdownForAnUnboundedWait) {
  EXPECT_EXIT(
      {
        InstallShutdownHandlers();
        InstallShutdownHandlers();  // idempotent
        std::thread sender([] {
          std::this_thread::sleep_for(milliseconds(30));
          ::kill(::getpid(), SIGINT);
        });
        WaitForShutdown();
        sender.join();
        std::_Exit(ShutdownSignal() == SIGINT ? 0 : 12);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST_F(Shutdown, SecondSignalTerminatesAtOnce) {
  EXPECT_EXIT(
      {
        InstallShutdownHandlers();
        ::raise(SIGINT);
        ::raise(SIGINT);
        std::this_thread::sleep_for(std::chrono::seconds(5));
        std::_Exit(13);
      },
      ::testing::KilledBySignal(SIGINT), "");
}

TEST_F(Shutdown, RequestShutdownFromCode) {
  EXPECT_EXIT(
      {
        std::thread requester([] {
          std::this_thread::sleep_for(milliseconds(30));
          RequestShutdown();
        });
        const bool woke = WaitForShutdownFor(std::chrono::duration<double>(20.0));
        requester.join();
        std::_Exit(woke && ShutdownSignal() == 0 && WaitForShutdownFor(milliseconds(0)) ? 0 : 14);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST_F(Shutdown, TimedWaitReturnsFalseWithoutRequest) {
  EXPECT_EXIT(
      {
        const auto started = std::chrono::steady_clock::now();
        const bool woke = WaitForShutdownFor(milliseconds(50));
        const bool waited = std::chrono::steady_clock::now() - started >= milliseconds(50);
        std::_Exit(!woke && waited ? 0 : 15);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace retarget::dds
