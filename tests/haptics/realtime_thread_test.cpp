// make_this_thread_realtime: what it says it got is what the thread has.
#include "haptics/realtime_thread.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace sb::haptics {
namespace {

TEST(RealtimeThread, GrantTextMatchesTheThreadsScheduling) {
  RealtimeGrant g;
  int policy = -1, nice = 99;
  sched_param sp{};
  std::thread t([&] {
    RealtimeRequest r;
    r.lock_memory = false;  // process-wide: not for a unit test
    r.pin = false;
    g = make_this_thread_realtime(r);
    pthread_getschedparam(pthread_self(), &policy, &sp);
    nice = getpriority(PRIO_PROCESS, id_t(syscall(SYS_gettid)));
  });
  t.join();
  std::printf("the servo thread would get: %s\n", g.text.c_str());
  if (g.fifo) {
    EXPECT_EQ(policy, SCHED_FIFO);
    EXPECT_EQ(sp.sched_priority, g.priority);
    EXPECT_EQ(g.text.find("SCHED_FIFO " + std::to_string(g.priority)), 0u) << g.text;
  } else {
    EXPECT_EQ(policy, SCHED_OTHER);
    EXPECT_EQ(nice, g.nice);
    EXPECT_EQ(g.text.find("SCHED_OTHER nice " + std::to_string(g.nice) + " (SCHED_FIFO "), 0u) << g.text;
  }
  EXPECT_NE(g.text.find("memory not locked (not asked for)"), std::string::npos) << g.text;
  EXPECT_NE(g.text.find("not pinned (not asked for)"), std::string::npos) << g.text;
  EXPECT_EQ(g.core, -1);
}

TEST(RealtimeThread, NotAskedLeavesTheThreadAlone) {
  RealtimeGrant g;
  int policy = -1;
  sched_param sp{};
  std::thread t([&] {
    RealtimeRequest r;
    r.enabled = false;
    g = make_this_thread_realtime(r);
    pthread_getschedparam(pthread_self(), &policy, &sp);
  });
  t.join();
  EXPECT_FALSE(g.fifo);
  EXPECT_EQ(policy, SCHED_OTHER);
  EXPECT_EQ(g.text, "SCHED_OTHER (real-time scheduling not asked for)");
}

}  // namespace
}  // namespace sb::haptics
