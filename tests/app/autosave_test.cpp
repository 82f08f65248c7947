// The autosave's clean-up, with the files a killed session leaves lying as they would.
#include "autosave.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace fs = std::filesystem;

namespace {

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

}  // namespace

TEST(Autosave, forgetting_a_crashed_session_removes_its_parts_and_every_interrupted_save) {
  // A kill can land while the scene or any of its 4OFF parts is being written: each
  // leaves its own temporary file, and nobody else will ever remove it.
  const fs::path dir = fs::temp_directory_path() / ("sb_autosave_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string dead = "autosave-4242";
  for (const std::string& name : std::set<std::string>{"session-4242.lock", dead + ".json", "." + dead + ".json.tmpAbC123", dead + ".7.4off",
                                 "." + dead + ".7.4off.tmpXyZ789", dead + ".12.4off"})
    std::ofstream(dir / name) << "x\n";
  // Another session's files and a user's own file share the folder and must stay.
  const std::set<std::string> others = {"autosave-42421.json", ".autosave-42421.7.4off.tmpQwErTy",
                                        "autosave-42421.7.4off", "notes.txt"};
  for (const std::string& name : others) std::ofstream(dir / name) << "y\n";

  sb::app::Autosave autosave(dir.string());
  auto crashed = autosave.find_crashed();
  ASSERT_TRUE(crashed.has_value());
  EXPECT_EQ(fs::path(crashed->autosave).filename(), dead + ".json");
  sb::app::Autosave::forget_crashed(*crashed);
  EXPECT_EQ(names_in(dir), others);
  fs::remove_all(dir);
}
