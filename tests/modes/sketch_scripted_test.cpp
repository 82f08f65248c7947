// The sketch plugin in scripted runs (scripted_mode_rig.h): the simulated device follows a
// committed path file (tests/data/sketch, written by make_paths.py) that draws a knot's
// shadow on the sketch plane, and the mode parameter `choices` says over or under at each
// crossing in the order the pen makes them. The scene's curve is then named by the host's
// invariants: the trefoil's shadow drawn alternating is 3_1 with an alternating Gauss
// code, the same shadow with every crossing over is the unknot, and the figure-eight's
// shadow drawn alternating is 4_1. Each closed stroke is one undo step.
#include <cstdlib>
#include <sstream>

#include <gtest/gtest.h>

#include "knot_name.h"
#include "scripted_mode_rig.h"

namespace sb::modes_test {
namespace {

struct Sketched {
  std::vector<std::vector<double>> curves;
  test::KnotType type;
  size_t undo_steps = 0;
};

Sketched sketch(const std::string& path, const std::string& choices) {
  Sketched out;
  ScriptedModeRig rig;
  rig.scene.publish();  // an empty scene's first frame
  rig.start("sketch", {{"choices", choices}}, std::string(SB_TEST_DATA) + "/sketch/" + path);
  rig.run(9.5);
  out.curves = rig.curves();
  if (out.curves.size() == 1) out.type = test::knot_type(out.curves[0], 3);
  out.undo_steps = rig.scene.undo_count();
  return out;
}

// A classical Gauss code ("1 -2 3 ...": a sign per passage, over positive) alternates when
// the signs do, cyclically.
bool alternating(const std::string& gauss) {
  std::istringstream in(gauss);
  std::vector<int> v;
  for (int x; in >> x;) v.push_back(x);
  if (v.empty()) return false;
  for (size_t i = 0; i < v.size(); ++i)
    if ((v[i] > 0) == (v[(i + 1) % v.size()] > 0)) return false;
  return true;
}

TEST(sketch_scripted, the_trefoil_shadow_drawn_alternating_is_3_1_with_an_alternating_gauss_code) {
  const Sketched s = sketch("trefoil.csv", "uou");
  ASSERT_EQ(s.curves.size(), 1u) << "the stroke did not close";
  EXPECT_EQ(s.type.name, "3_1") << s.type.error << " gauss " << s.type.gauss;
  EXPECT_TRUE(alternating(s.type.gauss)) << s.type.gauss;
  EXPECT_EQ(s.undo_steps, 1u);
}

TEST(sketch_scripted, the_trefoil_shadow_with_every_crossing_over_is_the_unknot) {
  const Sketched s = sketch("trefoil.csv", "ooo");
  ASSERT_EQ(s.curves.size(), 1u) << "the stroke did not close";
  EXPECT_EQ(s.type.name, "0_1") << s.type.error << " gauss " << s.type.gauss;
}

TEST(sketch_scripted, the_figure_eight_shadow_drawn_alternating_is_4_1) {
  const Sketched s = sketch("figure_eight.csv", "uuou");
  ASSERT_EQ(s.curves.size(), 1u) << "the stroke did not close";
  EXPECT_EQ(s.type.name, "4_1") << s.type.error << " gauss " << s.type.gauss;
  EXPECT_TRUE(alternating(s.type.gauss)) << s.type.gauss;
}

}  // namespace
}  // namespace sb::modes_test
