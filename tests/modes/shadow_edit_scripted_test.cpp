// The shadow_edit plugin in a scripted run (scripted_mode_rig.h): the simulated device
// follows a path file that presses the grab button on a point of 5_2, drags it and lets
// go. The scene then holds the item edited and still 5_2, the hidden depth kept; the grab
// is one undo step, and undo and redo restore the geometry bit for bit.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include <core/bead_relax.h>

#include "knot_name.h"
#include "scripted_mode_rig.h"

namespace sb::modes_test {
namespace {

namespace fs = std::filesystem;

struct Drag {
  double dx = 0, dy = 0, dz = 0;  // the probe's move while the button is held [su]
  uint32_t buttons = 1;           // held during the drag: 1 grab, 3 grab + depth modifier
};

// A path: rest on shadow point p, press, move by the drag over 1 s, hold, release.
std::string write_path(const std::string& name, const double* p, const Drag& d) {
  const fs::path file = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".csv");
  std::ofstream out(file);
  auto line = [&](double t, double ox, double oy, double oz, uint32_t b) {
    out << t << "," << ScriptedModeRig::to_m(p[0] + ox) << "," << ScriptedModeRig::to_m(p[1] + oy) << ","
        << ScriptedModeRig::to_m(p[2] + oz) << "," << b << "\n";
  };
  out << "# t_s,x_m,y_m,z_m,buttons\n";
  line(0.0, 0, 0, 0, 0);
  line(0.5, 0, 0, 0, d.buttons);
  line(1.5, d.dx, d.dy, d.dz, d.buttons);
  line(2.0, d.dx, d.dy, d.dz, 0);
  return file.string();
}

struct EditedRun {
  std::vector<double> before, after;
  ScriptedModeRig rig;
  uint32_t grabbed = 0;
};

// The point of 5_2 with the largest x inside the workspace: the probe starts on it.
void run_drag(EditedRun& r, const Drag& d, const std::string& name) {
  r.rig.add("knot", {{"name", "5_2"}, {"points", "120"}});
  r.before = r.rig.curves().at(0);
  double best = -1e9;
  for (uint32_t v = 0; v < r.before.size() / 3; ++v) {
    const double* q = &r.before[size_t(v) * 3];
    if (std::fabs(q[0]) < 1.6 && std::fabs(q[1]) < 1.6 && std::fabs(q[2]) < 1.6 && q[0] > best)
      best = q[0], r.grabbed = v;
  }
  ASSERT_GT(best, -1e9) << "no point of the knot inside the workspace";
  const std::string path = write_path(name, &r.before[size_t(r.grabbed) * 3], d);
  r.rig.start("shadow_edit", {{"capture", "0.3"}, {"radius", "0.6"}}, path);
  r.rig.run(2.3);
  r.after = r.rig.curves().at(0);
  fs::remove(path);
}

TEST(shadow_edit_scripted, a_drag_on_5_2_edits_it_keeps_5_2_and_its_depth_and_undoes_bit_for_bit) {
  EditedRun r;
  run_drag(r, {0.25, 0.2, 0.0, 1}, "drag52");
  ASSERT_EQ(r.before.size(), r.after.size());
  const double* b = &r.before[size_t(r.grabbed) * 3];
  const double* a = &r.after[size_t(r.grabbed) * 3];
  // The grabbed point followed the probe in the shadow plane (the hand lags the path a
  // little, and the nearest point may be a neighbour: a loose bound).
  EXPECT_GT(std::hypot(a[0] - b[0], a[1] - b[1]), 0.15);
  for (size_t v = 0; v < r.before.size() / 3; ++v)
    EXPECT_EQ(r.after[v * 3 + 2], r.before[v * 3 + 2]) << "point " << v << ": the hidden depth (z) moved";
  EXPECT_TRUE(r.rig.scene.items().at(0).edited);
  EXPECT_EQ(test::knot_type(r.after, 3).name, "5_2");
  ASSERT_EQ(r.rig.scene.undo_count(), 1u) << "one grab, one undo step";
  ASSERT_TRUE(r.rig.scene.undo());
  const auto undone = r.rig.curves().at(0);
  EXPECT_EQ(std::memcmp(undone.data(), r.before.data(), r.before.size() * sizeof(double)), 0);
  ASSERT_TRUE(r.rig.scene.redo());
  const auto redone = r.rig.curves().at(0);
  EXPECT_EQ(std::memcmp(redone.data(), r.after.data(), r.after.size() * sizeof(double)), 0);
  EXPECT_TRUE(r.rig.refusals.empty()) << r.rig.refusals.front();
}

TEST(shadow_edit_scripted, with_the_depth_button_the_point_moves_along_its_shadow_ray) {
  EditedRun r;
  run_drag(r, {0.0, 0.0, 0.3, 3}, "depth52");
  const double* b = &r.before[size_t(r.grabbed) * 3];
  const double* a = &r.after[size_t(r.grabbed) * 3];
  EXPECT_GT(std::fabs(a[2] - b[2]), 0.1) << "the depth did not follow the probe";
  // The shadow (x, y) of every point stayed: only depths changed.
  for (size_t v = 0; v < r.before.size() / 3; ++v) {
    EXPECT_EQ(r.after[v * 3], r.before[v * 3]);
    EXPECT_EQ(r.after[v * 3 + 1], r.before[v * 3 + 1]);
  }
  EXPECT_EQ(test::knot_type(r.after, 3).name, "5_2");
}

TEST(shadow_edit_scripted, relax_lowers_the_energy_keeps_5_2_and_is_one_undo_step) {
  ScriptedModeRig rig;
  rig.add("knot", {{"name", "5_2"}, {"points", "120"}});
  const auto before = rig.curves().at(0);
  // The relaxer fixes the rest length at the start: the mean segment length then.
  core::BeadParams bp;
  for (size_t v = 0, n = before.size() / 3; v < n; ++v)
    bp.rest_length += std::hypot(before[(v + 1) % n * 3] - before[v * 3], before[(v + 1) % n * 3 + 1] - before[v * 3 + 1],
                                 before[(v + 1) % n * 3 + 2] - before[v * 3 + 2]) / double(n);
  const double e0 = core::bead_energy(core::BeadChain{3, true, before}, bp).total();
  const fs::path path = fs::temp_directory_path() / ("still_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << "0,0.09,0.09,0.09\n";  // a corner, far from the knot: nothing grabbed
  rig.start("shadow_edit", {{"relax", "on"}, {"relax_steps", "200"}, {"relax_per_frame", "20"}}, path.string());
  rig.run(0.5);
  fs::remove(path);
  const auto after = rig.curves().at(0);
  sb::IParameters* p = rig.mode->get()->parameters();
  double energy = 0, progress = 0, relaxing = 1;
  for (uint32_t i = 0; i < p->count(); ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    p->info(i, &info);
    if (std::strcmp(info.id, "energy") == 0) p->get(i, &energy);
    if (std::strcmp(info.id, "relax_progress") == 0) p->get(i, &progress);
    if (std::strcmp(info.id, "relax") == 0) p->get(i, &relaxing);
  }
  EXPECT_EQ(relaxing, 0.0) << "the run ends by itself";
  EXPECT_GT(progress, 0.0);
  EXPECT_LT(energy, e0);
  EXPECT_NEAR(energy, core::bead_energy(core::BeadChain{3, true, after}, bp).total(), 1e-9 * e0);
  EXPECT_NE(std::memcmp(after.data(), before.data(), before.size() * sizeof(double)), 0);
  EXPECT_EQ(test::knot_type(after, 3).name, "5_2");
  ASSERT_EQ(rig.scene.undo_count(), 1u);
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_EQ(std::memcmp(rig.curves().at(0).data(), before.data(), before.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace sb::modes_test
