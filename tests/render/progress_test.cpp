// The progress bar's logic: when it shows, that its fraction only grows, that it hides.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "render/progress.h"

namespace sb::render {
namespace {

TEST(Progress, shows_only_after_the_work_has_run_for_0_3_s_and_hides_when_done) {
  Progress p;
  EXPECT_FALSE(p.visible(0.0));
  p.begin("best view", 10.0);
  EXPECT_TRUE(p.active());
  EXPECT_FALSE(p.visible(10.0));
  EXPECT_FALSE(p.visible(10.0 + 0.29));
  EXPECT_TRUE(p.visible(10.0 + Progress::show_after_s));
  EXPECT_TRUE(p.visible(12.0));
  p.end();
  EXPECT_FALSE(p.visible(12.0));
  EXPECT_FALSE(p.active());
  // A restart counts from its own start.
  p.begin("again", 20.0);
  EXPECT_FALSE(p.visible(20.1));
  EXPECT_TRUE(p.visible(20.5));
}

TEST(Progress, the_fraction_is_monotone_clamped_and_unknown_until_reported) {
  Progress p;
  p.begin("analyses", 0.0);
  EXPECT_FALSE(p.known());
  EXPECT_EQ(p.fraction(), 0.0f);
  p.report(-1.0);  // unknown stays unknown
  EXPECT_FALSE(p.known());
  p.report(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(p.known());
  float last = 0;
  for (double f : {0.1, 0.4, 0.2, 0.4, 0.9, 0.5, 3.0}) {
    p.report(f);
    EXPECT_TRUE(p.known());
    EXPECT_GE(p.fraction(), last) << f;
    EXPECT_LE(p.fraction(), 1.0f);
    last = p.fraction();
  }
  EXPECT_EQ(p.fraction(), 1.0f);
  // A new piece of work starts from zero again.
  p.begin("next", 1.0);
  EXPECT_EQ(p.fraction(), 0.0f);
  EXPECT_FALSE(p.known());
}

}  // namespace
}  // namespace sb::render
