// host/app/cli.cpp: the command line's numbers mean what they say; a hostile one is refused
// with a sentence naming the option.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli.h"

namespace {

std::optional<sb::app::Options> parse(std::vector<std::string> args, std::string* error) {
  args.insert(args.begin(), "shadowbench");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  return sb::app::parse_command_line(int(argv.size()), argv.data(), error);
}

// from_chars reads "inf", and "> 0" let it through: a servo rate of inf Hz (a tick period
// of 0) or 1e300 Hz (1.7e298 ticks a frame).
TEST(cli, a_servo_rate_must_be_finite_and_from_1_to_100000_hz) {
  std::string error;
  const auto ok = parse({"--servo-rate", "2000"}, &error);
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(ok->servo_rate_hz, 2000);
  for (const char* bad : {"inf", "1e300", "0.5", "100001"}) {
    EXPECT_FALSE(parse({"--servo-rate", bad}, &error)) << bad;
    EXPECT_NE(error.find("--servo-rate"), std::string::npos) << error;
  }
  EXPECT_FALSE(parse({"--tick-budget-us", "inf"}, &error));
  EXPECT_EQ(error, "--tick-budget-us needs a positive number, got 'inf'");
}

}  // namespace
