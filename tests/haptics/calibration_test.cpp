// Calibration: device metres <-> shadow units, with axis permutation and signs.
#include "haptics/calibration.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using namespace sb::haptics;

TEST(Calibration, MapsCentreScaleAndAxes) {
  Calibration c;
  c.centre_m[0] = 0.01;
  c.centre_m[1] = 0.02;
  c.centre_m[2] = 0.03;
  c.su_per_m = 10;
  c.axis[0] = 2;  // shadow x = device z
  c.axis[1] = 0;
  c.axis[2] = 1;
  c.sign[1] = -1;
  ASSERT_TRUE(calibration_valid(c));
  const double p[3] = {0.11, 0.02, 0.13};
  double s[3];
  device_to_shadow_position(c, p, s);
  EXPECT_NEAR(s[0], 1.0, 1e-12);
  EXPECT_NEAR(s[1], -1.0, 1e-12);
  EXPECT_NEAR(s[2], 0.0, 1e-12);
  const double v[3] = {1, 2, 3};
  device_to_shadow_velocity(c, v, s);
  EXPECT_DOUBLE_EQ(s[0], 30);
  EXPECT_DOUBLE_EQ(s[1], -10);
  EXPECT_DOUBLE_EQ(s[2], 20);
}

TEST(Calibration, ForceMapIsTheInverseRotation) {
  Calibration c;
  c.axis[0] = 1;
  c.axis[1] = 2;
  c.axis[2] = 0;
  c.sign[0] = -1;
  // A force along shadow +x pushes the probe along shadow +x: device -y here.
  const double fs[3] = {1, 0, 0};
  double fd[3];
  shadow_to_device_force(c, fs, fd);
  EXPECT_DOUBLE_EQ(fd[0], 0);
  EXPECT_DOUBLE_EQ(fd[1], -1);
  EXPECT_DOUBLE_EQ(fd[2], 0);
  // Consistency: the shadow velocity of a device moving along fd is along +x.
  double vs[3];
  device_to_shadow_velocity(c, fd, vs);
  EXPECT_GT(vs[0], 0);
}

TEST(Calibration, RejectsNonPermutations) {
  Calibration c;
  c.axis[2] = 0;
  EXPECT_FALSE(calibration_valid(c));
  Calibration d;
  d.sign[0] = 0.5;
  EXPECT_FALSE(calibration_valid(d));
  Calibration e;
  e.su_per_m = 0;
  EXPECT_FALSE(calibration_valid(e));
}

// A hostile or broken device declaring a NaN or infinite workspace got a NaN centre, and
// every probe position was NaN without a word.
TEST(Calibration, ForWorkspaceIgnoresABoxThatIsNotFinite) {
  for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    SbDeviceCaps caps{};
    caps.struct_size = sizeof caps;
    for (int i = 0; i < 3; ++i) caps.workspace_min_m[i] = -0.1, caps.workspace_max_m[i] = 0.1;
    caps.workspace_min_m[1] = bad;
    const Calibration c = calibration_for_workspace(caps, 1.0);
    EXPECT_TRUE(calibration_valid(c));
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isfinite(c.centre_m[i]));
    EXPECT_TRUE(std::isfinite(c.su_per_m));
  }
}

// Boxes no device has (inverted, a kilometre, 1e308 wide, a point, or the scene radius
// itself nonsense) give a valid calibration, the default one where the box says nothing.
TEST(Calibration, ForWorkspaceGivesAValidMappingWhateverTheBox) {
  struct Box {
    double lo, hi, radius;
    bool usable;
  };
  for (const Box& b : {Box{0.1, -0.1, 1.0, false}, Box{-500.0, 500.0, 1.0, false}, Box{-1e308, 1e308, 1.0, false},
                       Box{1e308, 1e308, 1.0, false}, Box{0.02, 0.02, 1.0, false}, Box{-0.1, 0.1, 1e308, true},
                       Box{-0.1, 0.1, -1.0, true}, Box{-1e-300, 1e-300, 1e300, true}}) {
    SbDeviceCaps caps{};
    for (int i = 0; i < 3; ++i) caps.workspace_min_m[i] = b.lo, caps.workspace_max_m[i] = b.hi;
    EXPECT_EQ(workspace_problem(caps) == nullptr, b.usable) << b.lo << " .. " << b.hi;
    const Calibration c = calibration_for_workspace(caps, b.radius);
    EXPECT_TRUE(calibration_valid(c)) << b.lo << " .. " << b.hi << ", radius " << b.radius;
    if (!b.usable) {
      EXPECT_EQ(c.su_per_m, Calibration{}.su_per_m);
      EXPECT_EQ(c.centre_m[0], 0.0);
    }
  }
}

TEST(Calibration, ForWorkspaceCentresAndScales) {
  SbDeviceCaps caps{};
  for (int i = 0; i < 3; ++i) {
    caps.workspace_min_m[i] = -0.1;
    caps.workspace_max_m[i] = 0.1;
  }
  caps.workspace_min_m[2] = -0.05;
  caps.workspace_max_m[2] = 0.05;
  const Calibration c = calibration_for_workspace(caps, 1.0);
  EXPECT_NEAR(c.su_per_m, 20.0, 1e-12);  // the smallest half-extent (0.05 m) -> 1 su
  EXPECT_TRUE(calibration_valid(c));
}

}  // namespace
