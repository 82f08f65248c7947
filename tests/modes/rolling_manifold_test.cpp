// rolling_manifold through the ABI (thesis 4.5.1-4.5.4): from random views the
// interest facet comes to lie in the screen plane (3D normal on the view axis, 4D plane
// orthogonal to w) with P at the view centre; no frame turns the view by more than
// max_step or moves the centre by more than max_centre_step; the walk crosses only into
// edge neighbours; the rubber band is alpha r^4 towards the centre; without the view
// centre service the old rotation-only behaviour remains; the facet rotation equals the
// thesis' Rotate(acos(T . T'), T x T') for a walk across an edge at a right angle.
#include <cmath>

#include <gtest/gtest.h>

#include <shadowbench/shadowbench.h>
#include <shadowbench/view_centre.h>

#include "rolling_manifold_state.h"
#include "rolling_math.h"
#include "test_util.h"

namespace sb::modes_test {
namespace {

// The largest principal rotation angle of Q in SO(4) [rad]: acos of the smallest
// eigenvalue of (Q + Q^T) / 2 (cyclic Jacobi on the symmetric 4 by 4).
double principal_angle(const glm::dmat4& q) {
  double a[4][4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) a[i][j] = 0.5 * (q[j][i] + q[i][j]);
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) off += a[i][j] * a[i][j];
    if (off < 1e-30) break;
    for (int p = 0; p < 4; ++p)
      for (int r = p + 1; r < 4; ++r) {
        if (std::abs(a[p][r]) < 1e-300) continue;
        const double theta = (a[r][r] - a[p][p]) / (2 * a[p][r]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {  // A <- J^T A J
          const double akp = a[k][p], akr = a[k][r];
          a[k][p] = c * akp - s * akr, a[k][r] = s * akp + c * akr;
        }
        for (int k = 0; k < 4; ++k) {
          const double apk = a[p][k], ark = a[r][k];
          a[p][k] = c * apk - s * ark, a[r][k] = s * apk + c * ark;
        }
      }
  }
  double lo = 1;
  for (int i = 0; i < 4; ++i) lo = std::min(lo, a[i][i]);
  return std::acos(std::max(-1.0, std::min(1.0, lo)));
}

struct FakeScene final : sb::IScene {
  glm::dmat4 rotation{1.0};
  int sets = 0;
  double max_angle = 0;  // largest principal angle between consecutive views
  void get_view(double* m) noexcept override {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[r * 4 + c] = rotation[c][r];
  }
  int32_t set_view(const double* m) noexcept override {
    glm::dmat4 n(1.0);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) n[c][r] = m[r * 4 + c];
    n = core::reorthonormalize(n);
    max_angle = std::max(max_angle, principal_angle(n * glm::transpose(rotation)));
    rotation = n;
    ++sets;
    return SB_OK;
  }
  void post_event(const SbEvent*) noexcept override {}
};

struct FakeCentre final : sb::IViewCentre {
  glm::dvec3 centre{0.0};
  double max_step = 0;  // largest move between consecutive set_centre calls [su]
  int sets = 0;
  void get_centre(double* c) noexcept override {
    for (int i = 0; i < 3; ++i) c[i] = centre[i];
  }
  int32_t set_centre(const double* c) noexcept override {
    const glm::dvec3 n(c[0], c[1], c[2]);
    max_step = std::max(max_step, glm::length(n - centre));
    centre = n;
    ++sets;
    return SB_OK;
  }
};

// The host's services for one test: scene always, the centre service when asked.
struct Services {
  FakeScene scene;
  FakeCentre centre;
  explicit Services(bool with_centre) {
    harness().services.set(SB_SERVICE_SCENE, static_cast<sb::IScene*>(&scene));
    harness().services.set(SB_SERVICE_VIEW_CENTRE, with_centre ? static_cast<sb::IViewCentre*>(&centre) : nullptr);
  }
  ~Services() {
    harness().services.set(SB_SERVICE_SCENE, nullptr);
    harness().services.set(SB_SERVICE_VIEW_CENTRE, nullptr);
  }
};

constexpr double MAX_STEP = 0.03;          // rad, the default
constexpr double MAX_CENTRE_STEP = 0.05;   // su, the default

SbRollingState state_of(loader::ModeInstance& mode) {
  auto* st = static_cast<sb::IRollingState*>(mode.get()->query_interface(SB_INTERFACE_ROLLING_STATE));
  SbRollingState s{};
  s.struct_size = sizeof s;
  EXPECT_TRUE(st);
  if (st) {
    EXPECT_EQ(st->get_state(&s), SB_OK);
  }
  return s;
}

// Runs frames as the host does: each frame a tick with the probe at hand_offset from the
// view centre (the servo loop adds the centre to the calibrated hand), then frame().
// after_frame(k) sees each frame's result.
void run_frames(loader::ModeInstance& mode, const std::shared_ptr<const core::Surface>& s, Services& sv, int count,
                double t0, const glm::dvec3& hand_offset, const std::function<void(int)>& after_frame = {}) {
  static uint64_t gen = 0;
  for (int k = 0; k < count; ++k) {
    core::View4 view;
    view.rotation = sv.scene.rotation;
    auto f = frame_of(s, view, ++gen);
    SbTickInput ti{};
    ti.struct_size = sizeof ti;
    ti.view = &f->abi();
    const glm::dvec3 probe = sv.centre.centre + hand_offset;
    for (int i = 0; i < 3; ++i) ti.probe.position[i] = probe[i];
    SbTickOutput to{};
    to.struct_size = sizeof to;
    ASSERT_EQ(mode.get()->tick(&ti, &to), SB_OK);
    SbFrameInput in{};
    in.struct_size = sizeof in;
    in.t_s = t0 + k / 60.0;
    in.view = &f->abi();
    ASSERT_EQ(mode.get()->frame(&in), SB_OK);
    if (after_frame) after_frame(k);
  }
}

// What a user sees of the interest facet under the scene's current view.
struct FacetView {
  double normal_angle;   // between its 3D shadow normal and the view axis z [rad]
  double w_component;    // |w axis projected onto its 4D plane| (0: maximally projected)
  glm::dvec3 p_shadow;   // P's shadow position [su]
};

FacetView facet_view(const core::Surface& s, const SbRollingState& st, const glm::dmat4& rotation) {
  core::View4 view;
  view.rotation = rotation;
  const auto& t = s.triangles[st.face];
  glm::dvec3 q[3];
  glm::dvec4 p4(0.0);
  for (int k = 0; k < 3; ++k) {
    q[k] = core::project(view, s.positions[t[k]]).position;
    p4 += st.bary[k] * s.positions[t[k]];
  }
  FacetView out{};
  const glm::dvec3 n = glm::normalize(glm::cross(q[1] - q[0], q[2] - q[0]));
  out.normal_angle = std::acos(std::min(1.0, std::abs(n.z)));
  glm::dvec4 a = s.positions[t[1]] - s.positions[t[0]], b = s.positions[t[2]] - s.positions[t[0]];
  a = glm::normalize(a);
  b = glm::normalize(b - glm::dot(a, b) * a);
  const glm::dvec4 ew(rotation[0][3], rotation[1][3], rotation[2][3], rotation[3][3]);
  out.w_component = std::hypot(glm::dot(ew, a), glm::dot(ew, b));
  out.p_shadow = core::project(view, p4).position;
  return out;
}

std::shared_ptr<const core::Surface> surface_of(const std::string& id, const std::map<std::string, std::string>& p) {
  core::Geometry g = build(id, p);
  return std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
}

// [SECTION] the facet in the screen plane at the view centre

TEST(rolling_manifold, from_random_views_the_facet_faces_the_viewer_at_the_view_centre) {
  // Tolerances after 300 frames (5 s at 60 Hz) with a still hand: normal within 0.01 rad
  // (0.6 degrees) of the view axis, |w . facet| < 1e-3, |P - centre| < 1e-3 su.
  struct Model {
    const char* id;
    std::map<std::string, std::string> params;
  };
  const Model models[] = {{"flat_torus", {}}, {"spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}}}};
  std::mt19937 rng(17);
  for (const Model& m : models) {
    auto s = surface_of(m.id, m.params);
    for (int trial = 0; trial < 3; ++trial) {
      SCOPED_TRACE(std::string(m.id) + " view " + std::to_string(trial));
      Services sv(true);
      sv.scene.rotation = random_rotation(rng);
      // A centre off the origin to start from (as a scene file may give): the interest
      // point is picked near it, so P is off the origin and the rotations move it.
      std::uniform_real_distribution<double> u(-0.5, 0.5);
      sv.centre.centre = glm::dvec3(u(rng), u(rng), u(rng));
      std::string error;
      auto mode = harness().host.create_mode("rolling_manifold", &error);
      ASSERT_TRUE(mode) << error;
      ASSERT_EQ(mode->get()->activate(), SB_OK);
      run_frames(*mode, s, sv, 300, 0, glm::dvec3(0.0));
      const SbRollingState st = state_of(*mode);
      ASSERT_TRUE(st.has_point);
      EXPECT_EQ(st.uses_centre_service, 1u);
      const FacetView fv = facet_view(*s, st, sv.scene.rotation);
      EXPECT_LT(fv.normal_angle, 0.01) << "the facet does not face the viewer";
      EXPECT_LT(fv.w_component, 1e-3) << "the facet is not maximally projected from 4D";
      EXPECT_LT(glm::length(fv.p_shadow - sv.centre.centre), 1e-3) << "P is not at the view centre";
      // The rubber band's centre is the one the host was given.
      for (int i = 0; i < 3; ++i) EXPECT_EQ(st.centre[i], sv.centre.centre[i]);
      EXPECT_EQ(sv.scene.sets, 300);
      EXPECT_LE(sv.scene.max_angle, MAX_STEP * (1 + 1e-6)) << "a view step beyond max_step";
      EXPECT_LE(sv.centre.max_step, MAX_CENTRE_STEP * (1 + 1e-9)) << "a centre step beyond max_centre_step";
      mode->get()->deactivate();
    }
  }
}

TEST(rolling_manifold, a_displaced_stylus_walks_through_edge_neighbours_and_the_view_keeps_up) {
  Services sv(true);
  auto s = surface_of("flat_torus", {});
  std::mt19937 rng(5);
  sv.scene.rotation = random_rotation(rng);
  std::string error;
  auto mode = harness().host.create_mode("rolling_manifold", &error);
  ASSERT_TRUE(mode) << error;
  ASSERT_EQ(mode->get()->activate(), SB_OK);
  run_frames(*mode, s, sv, 300, 0, glm::dvec3(0.0));  // settle
  const uint64_t crossings0 = state_of(*mode).edge_crossings;
  sv.scene.max_angle = 0, sv.centre.max_step = 0;
  uint32_t last_face = state_of(*mode).face;
  int non_adjacent = 0;
  double worst_offset = 0, worst_normal = 0;
  // The hand held 0.1 su right and 0.05 su up of the centre for 4 s.
  run_frames(*mode, s, sv, 240, 10, glm::dvec3(0.1, 0.05, 0.0), [&](int k) {
    const SbRollingState st = state_of(*mode);
    if (st.face != last_face) {
      const auto& a = s->triangles[last_face];
      const auto& b = s->triangles[st.face];
      int shared = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) shared += a[i] == b[j];
      non_adjacent += shared != 2;
      last_face = st.face;
    }
    if (k >= 60) {  // after a second the centre and the view have caught up with the walk
      const FacetView fv = facet_view(*s, st, sv.scene.rotation);
      worst_offset = std::max(worst_offset, glm::length(fv.p_shadow - sv.centre.centre));
      worst_normal = std::max(worst_normal, fv.normal_angle);
    }
  });
  const SbRollingState st = state_of(*mode);
  mode->get()->deactivate();
  // 0.11 su at 2 /s for 4 s walks about 0.9 su: several 0.2 su facets of the 30 x 30 torus.
  EXPECT_GE(st.edge_crossings - crossings0, 3u) << "the walk did not move the interest point";
  EXPECT_EQ(non_adjacent, 0) << "the walk jumped to a facet that is not an edge neighbour";
  EXPECT_LE(sv.scene.max_angle, MAX_STEP * (1 + 1e-6));
  EXPECT_LE(sv.centre.max_step, MAX_CENTRE_STEP * (1 + 1e-9));
  // While walking, P stays near the screen centre and its facet near the screen plane.
  EXPECT_LT(worst_offset, 0.05) << "P drifted from the screen centre while rolling";
  EXPECT_LT(worst_normal, 0.35) << "the rolling view lost the facet (20 degrees)";
}

TEST(rolling_manifold, reset_centre_from_the_host_is_followed_back_in_bounded_steps) {
  // The host resets the centre to the origin (reset view): the mode starts from there and
  // brings P back without a jump.
  Services sv(true);
  auto s = surface_of("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}});
  std::mt19937 rng(99);
  sv.scene.rotation = random_rotation(rng);
  sv.centre.centre = glm::dvec3(0.4, 0.3, -0.2);  // P is picked off the origin
  std::string error;
  auto mode = harness().host.create_mode("rolling_manifold", &error);
  ASSERT_TRUE(mode) << error;
  ASSERT_EQ(mode->get()->activate(), SB_OK);
  run_frames(*mode, s, sv, 300, 0, glm::dvec3(0.0));
  const glm::dvec3 settled = sv.centre.centre;
  ASSERT_GT(glm::length(settled), 0.1) << "pick a view whose interest point is off the origin";
  sv.centre.centre = glm::dvec3(0.0);  // the host's reset
  sv.centre.max_step = 0;
  run_frames(*mode, s, sv, 1, 10, glm::dvec3(0.0));
  EXPECT_LE(glm::length(sv.centre.centre), MAX_CENTRE_STEP * (1 + 1e-9)) << "the mode jumped back";
  run_frames(*mode, s, sv, 200, 11, glm::dvec3(0.0));
  const FacetView fv = facet_view(*s, state_of(*mode), sv.scene.rotation);
  EXPECT_LT(glm::length(fv.p_shadow - sv.centre.centre), 1e-3);
  EXPECT_LE(sv.centre.max_step, MAX_CENTRE_STEP * (1 + 1e-9));
  mode->get()->deactivate();
}

// [SECTION] without the view centre service (an older host)

TEST(rolling_manifold, without_the_centre_service_the_view_rotates_the_facet_onto_the_line_of_sight) {
  Services sv(false);
  auto s = surface_of("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}});
  std::mt19937 rng(17);
  sv.scene.rotation = random_rotation(rng);
  std::string error;
  auto mode = harness().host.create_mode("rolling_manifold", &error);
  ASSERT_TRUE(mode) << error;
  ASSERT_EQ(mode->get()->activate(), SB_OK);
  run_frames(*mode, s, sv, 400, 0, glm::dvec3(0.0));
  const SbRollingState st = state_of(*mode);
  mode->get()->deactivate();
  ASSERT_TRUE(st.has_point);
  EXPECT_EQ(st.uses_centre_service, 0u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(st.centre[i], 0.0) << "no service: the centre is the origin";
  const FacetView fv = facet_view(*s, st, sv.scene.rotation);
  EXPECT_LT(fv.w_component, 1e-3) << "the facet is not maximally projected";
  EXPECT_LT(std::hypot(fv.p_shadow.x, fv.p_shadow.y), 1e-3) << "P is not on the line of sight";
  EXPECT_LE(sv.scene.max_angle, MAX_STEP * (1 + 1e-6)) << "a jump of the view";
}

// [SECTION] the rubber band [4.1], beta = 3 [4.5.4]

TEST(rolling_manifold, rubber_band_is_alpha_r4_towards_the_view_centre_within_1e_12_and_capped) {
  for (bool with_centre : {true, false}) {
    SCOPED_TRACE(with_centre ? "with the centre service" : "without it");
    Services sv(with_centre);
    sv.centre.centre = glm::dvec3(0.4, -0.2, 0.1);
    std::string error;
    auto mode = harness().host.create_mode("rolling_manifold", &error);
    ASSERT_TRUE(mode) << error;
    ASSERT_EQ(mode->get()->activate(), SB_OK);  // reads the host's centre
    const glm::dvec3 centre = with_centre ? sv.centre.centre : glm::dvec3(0.0);
    SbShadowView empty{};
    empty.struct_size = sizeof empty;
    auto force_at = [&](const glm::dvec3& offset) {
      SbTickInput in{};
      in.struct_size = sizeof in;
      in.view = &empty;
      for (int i = 0; i < 3; ++i) in.probe.position[i] = centre[i] + offset[i];
      SbTickOutput out{};
      EXPECT_EQ(mode->get()->tick(&in, &out), SB_OK);
      return glm::dvec3(out.force_n[0], out.force_n[1], out.force_n[2]);
    };
    const glm::dvec3 off(0.1, -0.05, 0.02);
    const double r = glm::length(off);
    const glm::dvec3 f = force_at(off);
    const double mag = 200 * std::pow(r, 4);  // alpha default 200 N/su^4
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(f[i], -mag * off[i] / r, 1e-12);
    // Far out the force is capped at max_force (2 N), still pointing at the centre.
    const glm::dvec3 far(1.0, 0.5, -0.5);
    const glm::dvec3 g = force_at(far);
    EXPECT_NEAR(glm::length(g), 2.0, 1e-12);
    EXPECT_NEAR(glm::dot(glm::normalize(g), -glm::normalize(far)), 1.0, 1e-12);
    EXPECT_EQ(glm::length(force_at(glm::dvec3(0.0))), 0.0);  // at the centre: nothing
    mode->get()->deactivate();
  }
}

// [SECTION] the rotation between facets [4.5.2]

TEST(rolling_manifold, facet_rotation_equals_the_thesis_axis_t_cross_t_prime_for_a_right_angle_crossing) {
  using namespace sb::rolling;
  // F in the screen plane (normal z), F' sharing the x axis edge, tilted by phi.
  for (double phi : {0.1, 0.7, 1.3, -0.9}) {
    const double t[3] = {0, 1, 0};  // the walk crosses the edge at a right angle
    const double t_new[3] = {0, std::cos(phi), std::sin(phi)};  // T projected onto F', unit
    const double q0[3] = {0, 0, 0}, q1[3] = {1, 0, 0}, q2[3] = {0, std::cos(phi), std::sin(phi)};
    double n[3], g_normal[9], g_thesis[9];
    ASSERT_TRUE(facet_normal_towards_viewer(q0, q1, q2, n));
    const double z[3] = {0, 0, 1};
    rotation_towards(n, z, angle_between3(n, z), g_normal);
    thesis_facet_rotation(t, t_new, g_thesis);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(g_normal[i], g_thesis[i], 1e-12) << "phi " << phi << " entry " << i;
    // Either one puts F' in the screen plane: its edge and T' get z = 0.
    for (const double* e : {q1, t_new}) EXPECT_NEAR(g_normal[6] * e[0] + g_normal[7] * e[1] + g_normal[8] * e[2], 0, 1e-12);
  }
  // Crossing obliquely, the thesis' rotation lines up T but leaves F' tilted; the normal
  // rotation puts F' in the screen plane (why the mode uses it, see its header).
  const double phi = 0.8, c = std::cos(phi), s = std::sin(phi);
  const double t[3] = {std::sqrt(0.5), std::sqrt(0.5), 0};
  const double raw[3] = {t[0], t[1] * c * c, t[1] * c * s};  // T minus its part along F''s normal
  const double lr = std::sqrt(dot3(raw, raw));
  const double t_new[3] = {raw[0] / lr, raw[1] / lr, raw[2] / lr};
  const double q0[3] = {0, 0, 0}, q1[3] = {1, 0, 0}, q2[3] = {0, c, s};
  double n[3], g_normal[9], g_thesis[9];
  ASSERT_TRUE(facet_normal_towards_viewer(q0, q1, q2, n));
  const double z[3] = {0, 0, 1};
  rotation_towards(n, z, angle_between3(n, z), g_normal);
  thesis_facet_rotation(t, t_new, g_thesis);
  auto z_of = [](const double* g, const double* v) { return g[6] * v[0] + g[7] * v[1] + g[8] * v[2]; };
  EXPECT_NEAR(z_of(g_normal, q1), 0, 1e-12);
  EXPECT_NEAR(z_of(g_normal, q2), 0, 1e-12);
  EXPECT_GT(std::abs(z_of(g_thesis, q1)) + std::abs(z_of(g_thesis, q2)), 0.05);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(g_thesis[3 * i] * t_new[0] + g_thesis[3 * i + 1] * t_new[1] + g_thesis[3 * i + 2] * t_new[2], t[i], 1e-12);
}

}  // namespace
}  // namespace sb::modes_test
