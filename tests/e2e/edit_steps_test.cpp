// Edits in a scripted run, through the real binary: a mode's steps are undone by --step,
// a step due while the mode's edit is open is refused and said so, the edit left open is
// cancelled when the run (and the mode) ends, the saved scene holds the edited geometry
// and reloads bit for bit, and events carry the id of their item to the report.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string run(const std::string& args, int* rc) {
  const std::string cmd = std::string(SB_BIN) + " " + args + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return *rc = -1, out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string text_of(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The first vertex line of a 4OFF / OFF file, as written.
std::string first_vertex(const std::string& off) {
  std::istringstream in(off);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (++n == 3) return line;  // keyword, counts, then the vertices
  }
  return "";
}

TEST(EditSteps, undo_steps_saved_edits_and_event_item_ids_in_a_scripted_run) {
  const fs::path dir = fs::temp_directory_path() / ("sb_e2e_edit_steps_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string common = "--headless --object flat_torus:resolution_u=12 --device simulated:figure=still "
                             "--no-sonifier --plugin-dir " SB_FIXTURE_MODES_DIR;
  int rc = 0;
  std::string out = run(common + " --export 4off --out " + (dir / "orig.4off").string(), &rc);
  ASSERT_EQ(rc, 0) << out;
  out = run(common + " --mode test_editor --frames 6 --ticks 300 --step 120:undo --step 200:redo --save-scene " +
                (dir / "s.json").string() + " --report " + (dir / "r.json").string(),
            &rc);
  ASSERT_EQ(rc, 0) << out;
  const json report = json::parse(text_of(dir / "r.json"));
  ASSERT_EQ(report["steps"].size(), 2u) << report.dump(1);
  EXPECT_TRUE(report["steps"][0]["done"].get<bool>());
  EXPECT_EQ(report["steps"][0]["label"], "nudge 2");
  EXPECT_FALSE(report["steps"][1]["done"].get<bool>()) << "a redo while the mode's edit is open";
  EXPECT_NE(out.find("a mode's edit is open"), std::string::npos) << out;
  // Saved: nudge 1 only (nudge 2 undone, the open edit cancelled at the end).
  const json scene = json::parse(text_of(dir / "s.json"));
  const json& item = scene["items"][0];
  EXPECT_EQ(item["object"], "flat_torus");
  EXPECT_TRUE(item["edited"].get<bool>());
  ASSERT_EQ(item["parts"].size(), 1u);
  const fs::path off = dir / item["parts"][0]["file"].get<std::string>();
  std::istringstream a(first_vertex(text_of(dir / "orig.4off"))), b(first_vertex(text_of(off)));
  double xa = 0, xb = 0;
  a >> xa;
  b >> xb;
  EXPECT_EQ(xb, xa + 0.125) << "vertex 0 should carry exactly the one nudge left";
  // Events name their item: the contact by its index (filled by the host), the custom one
  // by the id the mode gave.
  const uint64_t id = item["parts"][0]["id"].get<uint64_t>();
  int named = 0;
  for (const json& e : report["events"])
    if ((e["type"] == "contact" || e["type"] == "tagged") && e.contains("item") && e["item"].get<uint64_t>() == id) ++named;
  EXPECT_EQ(named, 2) << report["events"].dump(1);
  // Reloaded and saved again: the same geometry, bit for bit, with the same id.
  out = run("--headless --no-sonifier --ticks 1 --scene " + (dir / "s.json").string() + " --save-scene " +
                (dir / "t.json").string(),
            &rc);
  ASSERT_EQ(rc, 0) << out;
  const json again = json::parse(text_of(dir / "t.json"));
  EXPECT_EQ(again["items"][0]["parts"][0]["id"], id);
  EXPECT_EQ(text_of(dir / again["items"][0]["parts"][0]["file"].get<std::string>()), text_of(off));
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
