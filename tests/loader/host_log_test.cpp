// The host log: what the haptic thread's full ring loses is counted and said.
#include "loader/host_log.h"

#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <shadowbench/abi.h>

#include "core/thread_role.h"

namespace sb::loader {
namespace {

std::vector<LogLine> drain_all(HostLog& log) {
  std::vector<LogLine> lines;
  log.drain([&](const LogLine& l) { lines.push_back(l); });
  return lines;
}

size_t count_containing(const std::vector<LogLine>& lines, const std::string& part) {
  size_t n = 0;
  for (const LogLine& l : lines) n += l.text.find(part) != std::string::npos;
  return n;
}

TEST(host_log, lines_the_haptic_ring_drops_are_counted_and_said_in_the_log) {
  HostLog log;
  log.set_echo(false);
  // One tick that logs 5000 lines: the ring keeps the first ones, the rest are lost.
  std::thread haptic([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    for (int i = 0; i < 5000; ++i) log.write(SB_LOG_INFO, "mode", ("line " + std::to_string(i)).c_str());
  });
  haptic.join();
  const size_t kept = HostLog::ring_capacity();
  const uint64_t lost = 5000 - kept;
  EXPECT_EQ(log.dropped(), lost);
  const std::vector<LogLine> lines = drain_all(log);
  ASSERT_EQ(lines.size(), kept + 1);
  EXPECT_EQ(lines.front().text, "[mode] line 0");
  // After the lines that came through: how many did not, as a warning.
  EXPECT_EQ(lines.back().level, SB_LOG_WARN);
  EXPECT_EQ(lines.back().text.find("[host] " + std::to_string(lost) + " log lines dropped"), 0u) << lines.back().text;
  // Said once: the next drain has nothing new to report.
  EXPECT_TRUE(drain_all(log).empty());
  // A later loss is reported with its own count.
  std::thread again([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    for (size_t i = 0; i < kept + 3; ++i) log.write(SB_LOG_INFO, "mode", "x");
  });
  again.join();
  const std::vector<LogLine> later = drain_all(log);
  EXPECT_EQ(count_containing(later, "[host] 3 log lines dropped"), 1u);
  EXPECT_EQ(log.dropped(), lost + 3);
}

TEST(host_log, a_refused_haptic_call_is_said_once) {
  HostLog log;
  log.set_echo(false);
  std::thread haptic([] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    for (int i = 0; i < 50; ++i) core::refuse_on_haptic("ITest::main_only");
  });
  haptic.join();
  const std::vector<LogLine> lines = drain_all(log);
  EXPECT_EQ(count_containing(lines, "ITest::main_only is main-thread only"), 1u);
  EXPECT_EQ(count_containing(lines, "50 calls"), 1u);
  EXPECT_EQ(count_containing(drain_all(log), "ITest::main_only"), 0u);
}

}  // namespace
}  // namespace sb::loader
