// The colouring mode through the shadowbench binary (under xvfb-run): a surface with only
// the trivial colourings is drawn plain and the log says so once; a spun trefoil, knotted,
// is painted in a generic view and gets no such line (in a non-generic one it is plain, said).
// The same for curves: the trefoil's arcs are painted without a word, the unknot and 8_1
// (determinant 13, prime to 3, 5 and 7) are drawn plain and the log says why; a curve in
// R^4 is painted with the word that the colours are of its 3D shadow.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

// The log of one headless scripted run with the colouring mode; *picture whether it saved.
std::string colouring_run(const std::string& object, const std::string& view, bool* picture) {
  const fs::path dir = fs::temp_directory_path() / ("sb_colouring_" + std::to_string(::getpid()) + "_" + object);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string cmd = std::string(SB_BIN) + " --headless --no-sonifier --object " + object +
                          " --view " + view + " --render colouring --frames 3 --screenshot " + (dir / "shot.png").string() +
                          " --screenshot-size 128x128 >" + (dir / "log.txt").string() + " 2>&1";
  (void)std::system(cmd.c_str());
  *picture = fs::exists(dir / "shot.png");
  std::ifstream f(dir / "log.txt");
  std::stringstream ss;
  ss << f.rdbuf();
  fs::remove_all(dir);
  return ss.str();
}

TEST(colouring_run, a_round_sphere_is_drawn_plain_and_the_log_says_why) {
  if (!have_display()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  bool picture = false;
  const std::string log = colouring_run("sphere", "xw=0.6,yz=1.4,zx=0.2,yw=1.3", &picture);
  EXPECT_TRUE(picture) << log;
  const std::string line = "colouring: no non-trivial 3-, 5- or 7-colouring in this view: drawn plain";
  const size_t at = log.find(line);
  EXPECT_NE(at, std::string::npos) << log;
  EXPECT_EQ(log.find(line, at + 1), std::string::npos) << "said once: " << log;
}

TEST(colouring_run, a_spun_trefoil_is_painted_without_a_word) {
  if (!have_display()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  bool picture = false;
  // A generic view (the plugin's own is not: its double curves there are not a diagram).
  const std::string log = colouring_run("spun_knot", "xw=0.6,yz=1.4,zx=0.2,yw=1.3", &picture);
  EXPECT_TRUE(picture) << log;
  EXPECT_EQ(log.find("colouring:"), std::string::npos) << log;
  // And in the non-generic view the log says why it is drawn plain.
  const std::string plain = colouring_run("spun_knot", "xy=0", &picture);
  EXPECT_NE(plain.find("colouring: this view is not generic"), std::string::npos) << plain;
}

TEST(colouring_run, a_trefoil_is_painted_and_the_unknot_and_8_1_are_drawn_plain_with_a_word) {
  if (!have_display()) GTEST_SKIP() << "No DISPLAY: run under xvfb-run -a.";
  bool picture = false;
  const std::string log = colouring_run("knot:name=3_1", "xw=0.3,yz=0.4", &picture);
  EXPECT_TRUE(picture) << log;
  EXPECT_EQ(log.find("colouring:"), std::string::npos) << log;
  const std::string line = "colouring: no non-trivial 3-, 5- or 7-colouring in this view: drawn plain";
  for (const char* plain : {"knot:name=0_1", "knot:name=8_1"}) {
    const std::string said = colouring_run(plain, "xw=0.3,yz=0.4", &picture);
    EXPECT_TRUE(picture) << said;
    const size_t at = said.find(line);
    EXPECT_NE(at, std::string::npos) << plain << ": " << said;
    EXPECT_EQ(said.find(line, at + 1), std::string::npos) << "said once: " << said;
  }
  // A closed curve in R^4 is unknotted: its painted arcs are said to be its 3D shadow's.
  const std::string r4 = colouring_run("string4d", "xw=0.3,yz=0.4", &picture);
  EXPECT_NE(r4.find("colouring: these are the arcs of the 3D shadow's diagram in this view; the curve itself is "
                    "unknotted in R^4"),
            std::string::npos)
      << r4;
}

}  // namespace
