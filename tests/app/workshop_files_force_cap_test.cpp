// Workshop profiles: the host's force cap, haptics.max_force_n, is read, refused with a
// sentence naming the file, the line and the key when it is not a number of newtons above
// 0, and never used above the host's absolute cap (the run says so).
#include "workshop_files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "haptics/safety_filter.h"

namespace {

namespace fs = std::filesystem;
using sb::app::read_profile;

class ProfileForceCap : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sb_app_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // A profile whose "haptics" is the given JSON text; returns its path.
  std::string profile(const std::string& haptics) const {
    const std::string path = (dir_ / "p.json").string();
    std::ofstream(path) << "{\n  \"shadowbench_profile\": 1,\n  \"name\": \"cap\",\n  \"haptics\": " << haptics
                        << "\n}\n";
    return path;
  }
  fs::path dir_;
};

TEST_F(ProfileForceCap, a_number_of_newtons_above_zero_is_read) {
  std::string error;
  const auto p = read_profile(profile("{\"max_force_n\": 2.5}"), &error);
  ASSERT_TRUE(p) << error;
  ASSERT_TRUE(p->max_force_n);
  EXPECT_EQ(*p->max_force_n, 2.5);
  EXPECT_EQ(sb::haptics::effective_force_cap_n(*p->max_force_n), 2.5);
}

TEST_F(ProfileForceCap, without_the_key_the_default_cap_applies) {
  std::string error;
  const auto p = read_profile(profile("{}"), &error);
  ASSERT_TRUE(p) << error;
  EXPECT_FALSE(p->max_force_n);
}

TEST_F(ProfileForceCap, zero_negative_and_non_numbers_are_refused_with_file_line_and_key) {
  for (const char* bad : {"0", "-1", "-0.0", "\"5\"", "true", "null", "[5]", "{\"n\": 5}"}) {
    std::string error;
    const std::string path = profile(std::string("{\"max_force_n\": ") + bad + "}");
    EXPECT_FALSE(read_profile(path, &error)) << bad;
    EXPECT_EQ(error.rfind(path + ":4: ", 0), 0u) << bad << ": " << error;  // file and line first
    EXPECT_NE(error.find("newtons above 0"), std::string::npos) << bad << ": " << error;
    EXPECT_NE(error.find("/haptics/max_force_n"), std::string::npos) << bad << ": " << error;
  }
  std::string error;
  EXPECT_FALSE(read_profile(profile("5"), &error));  // "haptics" itself must be an object
  EXPECT_NE(error.find("/haptics"), std::string::npos) << error;
}

TEST_F(ProfileForceCap, a_cap_above_the_absolute_limit_is_used_at_the_limit_and_non_finite_ones_never) {
  // JSON has no NaN or infinity, so a file cannot give one; a cap the loop is handed
  // anyway is never used as it is.
  using sb::haptics::effective_force_cap_n;
  EXPECT_EQ(effective_force_cap_n(1000.0), sb::haptics::ABSOLUTE_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(1e300), sb::haptics::ABSOLUTE_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(std::numeric_limits<double>::infinity()), sb::haptics::DEFAULT_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(std::numeric_limits<double>::quiet_NaN()), sb::haptics::DEFAULT_FORCE_CAP_N);
  EXPECT_EQ(effective_force_cap_n(-3.0), sb::haptics::DEFAULT_FORCE_CAP_N);

  std::string error;
  const auto p = read_profile(profile("{\"max_force_n\": 1000}"), &error);
  ASSERT_TRUE(p) << error;
  EXPECT_EQ(*p->max_force_n, 1000.0);  // read as written; the run caps it, and says so

  const std::string report = (dir_ / "r.json").string();
  const std::string cmd = std::string(SB_BIN) + " --headless --profile " + (dir_ / "p.json").string() +
                          " --object flat_torus --device simulated --no-sonifier --ticks 200 --report " + report +
                          " 2>&1";
  std::string out;
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_TRUE(pipe);
  std::array<char, 4096> buf;
  for (size_t n; (n = fread(buf.data(), 1, buf.size(), pipe)) > 0;) out.append(buf.data(), n);
  ASSERT_EQ(pclose(pipe), 0) << out;
  EXPECT_NE(out.find("haptics.max_force_n"), std::string::npos) << out;
  EXPECT_NE(out.find("above the host's absolute limit; forces are capped at 40 N"), std::string::npos) << out;
  std::ifstream in(report);
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["safety"]["force_cap_n"].get<double>(), sb::haptics::ABSOLUTE_FORCE_CAP_N);
}

}  // namespace
