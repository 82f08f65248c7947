// The stop flag: SIGINT and SIGTERM only raise it (the app acts on it), and say which.
#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>

#include <stop_signals.h>

namespace sb::app {
namespace {

TEST(stop_signals, a_signal_raises_the_flag_and_names_itself_and_the_process_lives_on) {
  install_stop_signals();
  install_stop_signals();  // idempotent
  EXPECT_FALSE(stop_requested());
  ASSERT_EQ(std::raise(SIGINT), 0);  // the default action would end this test here
  EXPECT_TRUE(stop_requested());
  EXPECT_EQ(stop_signal(), SIGINT);
  EXPECT_EQ(stopped_status(), 130);
  ASSERT_EQ(std::raise(SIGTERM), 0);
  EXPECT_EQ(stop_signal(), SIGTERM);
  EXPECT_EQ(stopped_status(), 143);
}

// Inside an ExitSafeSection (set-up, no device open) a stop the app does not act on in
// time ends the process: status 128 + signal and a line naming what it was doing. The
// child here never checks the flag, as a plugin's long build would not.
TEST(stop_signals_death, a_stop_not_honoured_inside_an_exit_safe_section_ends_the_process) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        install_stop_signals();
        ExitSafeSection s("building a test object");
        std::raise(SIGTERM);
        for (;;) ::pause();
      },
      ::testing::ExitedWithCode(143), "stopped by SIGTERM while building a test object");
  EXPECT_EXIT(
      {
        install_stop_signals();
        ExitSafeSection s("reading a scene");
        request_stop();
        for (;;) ::pause();
      },
      ::testing::ExitedWithCode(143), "stopped by a stop request while reading a scene");
}

}  // namespace
}  // namespace sb::app
