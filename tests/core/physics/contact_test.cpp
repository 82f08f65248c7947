// Contact in R^4 (thesis 5.3.3, 6.2.3.4): a ribbon linked with a sphere in R^4 lifts it; one
// that only looks linked in the 3D shadow (offset in w) slides free; cloth dropped on a
// ribbon slides off under gravity.
#include <gtest/gtest.h>

#include "core/physics/world.h"
#include "meshes.h"

namespace sb::core::physics {
namespace {

using glm::dvec4;

// Sphere of radius 0.3 about the origin (w = 0). Ribbon: the circle of radius 0.15 about
// the sphere's north pole in the (y, w) plane, 0.1 wide along x. At w = 0 the circle is at
// y = 0.45 (outside the ball) and y = 0.15 (inside): it pierces the ball once, so it links
// the sphere in R^4. Shifted by w_offset > 0.15 it never meets w = 0: same shadow, unlinked.
struct Hook {
  World world;
  size_t sphere = 0, ribbon = 0;
  uint32_t top = 0;  // the ribbon vertex the hand holds
};
Hook hook(double w_offset) {
  WorldParams wp;
  Hook h{World(wp)};
  BodyParams rigid;
  rigid.material = Material::Rigid;
  rigid.damping = 0.5;
  h.sphere = h.world.add_surface(test::sphere(6, 12, 0.3, dvec4(0)), rigid);
  const Surface r = test::ribbon(16, 1, 0.15, 0.1, dvec4(0, 0.3, 0, w_offset), dvec4(0, 1, 0, 0),
                                 dvec4(0, 0, 0, 1), dvec4(1, 0, 0, 0));
  h.ribbon = h.world.add_surface(r, rigid);
  h.top = 0;  // t = 0: the top of the circle
  return h;
}

// The hand holds the ribbon's top and raises it 0.4 su over 2 s, then holds for 1 s.
void lift(Hook& h) {
  const dvec4 start = h.world.positions(h.ribbon)[h.top];
  h.world.grab(h.ribbon, h.top, start, 2000);
  for (int k = 0; k < 3000; ++k) {
    const double rise = 0.4 * std::min(1.0, k / 2000.0);
    h.world.move_grab(start + dvec4(0, rise, 0, 0));
    h.world.step();
  }
}

// Coarse meshes on purpose: the sphere rests on the ribbon's lower crossing, where the
// closest points of two triangles are interior to an edge and a triangle (a contact only
// R^4 has); resting contact must not freeze either body.
TEST(PhysicsContact, RibbonLinkedInR4LiftsTheSphere) {
  Hook h = hook(0.0);
  const double y0 = h.world.center(h.sphere).y;
  lift(h);
  // The sphere hangs from the ribbon: it rose with it. The ribbon rises 0.4; its lower
  // crossing of w = 0 starts 0.15 below the ball's top, so the sphere can rise about 0.25
  // less what the hand's spring and the contact give.
  EXPECT_GT(h.world.center(h.sphere).y - y0, 0.15);
  EXPECT_GT(h.world.stats().contacts, 0u);
  // The hand feels the weight of both: about (m_sphere + m_ribbon) g upward pull.
  EXPECT_LT(h.world.grab_force().y, -5.0);
}

TEST(PhysicsContact, RibbonLinkedOnlyInTheShadowSlidesFree) {
  Hook h = hook(0.2);
  const double y0 = h.world.center(h.sphere).y;
  lift(h);
  // Nothing holds the sphere: it fell freely (the ribbon passed by it in w).
  EXPECT_LT(h.world.center(h.sphere).y - y0, -1.0);
  EXPECT_GT(h.world.center(h.ribbon).y, 0.5);
}

TEST(PhysicsContact, ClothDroppedOnARibbonSlidesOff) {
  WorldParams wp;
  World w(wp);
  BodyParams fixed;  // a band along z at y = 0, x in [0.05, 0.15] (the cloth hangs off one side)
  Surface bar;
  bar.positions = {dvec4(0.05, 0, -0.5, 0), dvec4(0.15, 0, -0.5, 0), dvec4(0.05, 0, 0.5, 0), dvec4(0.15, 0, 0.5, 0)};
  bar.triangles = {{0, 1, 3}, {0, 3, 2}};
  const size_t ribbon = w.add_surface(bar, fixed);
  BodyParams cloth;
  cloth.material = Material::Cloth;
  cloth.stiffness = 50;
  cloth.shear_stiffness = 10;
  cloth.bend_stiffness = 2;
  cloth.damping = 0.2;
  const size_t c = w.add_surface(test::cloth_grid(8, 0.4, dvec4(-0.2, 0.05, -0.2, 0)), cloth);
  (void)ribbon;
  bool touched = false;
  for (int k = 0; k < 3000; ++k) {
    w.step();
    touched = touched || w.stats().contacts > 0;
  }
  double lowest = 1e9, highest = -1e9;
  for (const auto& p : w.positions(c)) {
    lowest = std::min(lowest, p.y);
    highest = std::max(highest, p.y);
  }
  EXPECT_TRUE(touched);
  EXPECT_LT(highest, -0.05);  // all of it below the ribbon: it slid off
  EXPECT_LT(lowest, -0.3);
}

}  // namespace
}  // namespace sb::core::physics
