// refuse_on_haptic: the check [main] host services make in every build.
#include "core/thread_role.h"

#include <algorithm>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace sb::core {
namespace {

// Runs fn on a thread that says it is the haptic thread, as the servo loop's does.
template <class Fn>
void on_haptic_thread(Fn fn) {
  std::thread t([&] {
    this_thread_role() = ThreadRole::Haptic;
    fn();
  });
  t.join();
}

TEST(refuse_on_haptic, only_the_haptic_thread_is_refused) {
  EXPECT_FALSE(refuse_on_haptic("Test::main_only"));
  this_thread_role() = ThreadRole::Main;
  EXPECT_FALSE(refuse_on_haptic("Test::main_only"));
  EXPECT_EQ(haptic_refusals("Test::main_only"), 0u);
  bool refused = false;
  on_haptic_thread([&] { refused = refuse_on_haptic("Test::main_only"); });
  EXPECT_TRUE(refused);
  EXPECT_EQ(haptic_refusals("Test::main_only"), 1u);
}

TEST(refuse_on_haptic, each_method_is_reported_once_with_its_count) {
  on_haptic_thread([] {
    for (int i = 0; i < 1000; ++i) refuse_on_haptic("Test::set_something");
    refuse_on_haptic("Test::other");
  });
  std::vector<std::string> reported;
  report_new_haptic_refusals([&](const char* m, uint64_t calls) {
    reported.push_back(std::string(m) + " " + std::to_string(calls));
  });
  EXPECT_NE(std::find(reported.begin(), reported.end(), "Test::set_something 1000"), reported.end());
  EXPECT_NE(std::find(reported.begin(), reported.end(), "Test::other 1"), reported.end());
  // Later refusals are counted, not reported again.
  on_haptic_thread([] { refuse_on_haptic("Test::set_something"); });
  reported.clear();
  report_new_haptic_refusals([&](const char* m, uint64_t) { reported.push_back(m); });
  EXPECT_EQ(std::count(reported.begin(), reported.end(), "Test::set_something"), 0);
  EXPECT_EQ(haptic_refusals("Test::set_something"), 1001u);
  // The same name from another string (another translation unit) is the same method.
  const std::string copy = "Test::other";
  EXPECT_EQ(haptic_refusals(copy.c_str()), 1u);
}

}  // namespace
}  // namespace sb::core
