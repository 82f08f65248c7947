// Saved geometry: a scene with edited and added items saves and reloads bit for bit (ids,
// flags, every coordinate), and a malformed inline curve or 4OFF file leaves that item out
// with the file, the line and the reason while the rest loads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <unistd.h>

#include <scene_edit_service.h>
#include <scene_parts.h>

#include "scene_harness.h"

namespace sb::app {
namespace {
namespace fs = std::filesystem;

struct Part {
  uint64_t id;
  bool surface;
  std::vector<glm::dvec4> positions;
  std::vector<glm::u32vec3> triangles;
  bool closed;
  uint32_t dim;
};

struct ItemView {
  std::string object;
  bool edited;
  std::vector<Part> parts;
};

std::vector<ItemView> snapshot(const SceneModel& scene) {
  std::vector<ItemView> out;
  for (const SceneItem& it : scene.items()) {
    ItemView v{it.object ? it.object->id() : "", it.edited, {}};
    for (size_t k = 0; k < it.surfaces.size(); ++k)
      v.parts.push_back({it.surface_meta[k].id, true, it.surfaces[k]->positions, it.surfaces[k]->triangles,
                         it.surfaces[k]->closed, it.surfaces[k]->source_dim});
    for (size_t k = 0; k < it.curves.size(); ++k)
      v.parts.push_back({it.curve_meta[k].id, false, it.curves[k]->positions, {}, it.curves[k]->closed,
                         it.curves[k]->source_dim});
    out.push_back(std::move(v));
  }
  return out;
}

void expect_same(const std::vector<ItemView>& a, const std::vector<ItemView>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].object, b[i].object) << "item " << i;
    EXPECT_EQ(a[i].edited, b[i].edited) << "item " << i;
    ASSERT_EQ(a[i].parts.size(), b[i].parts.size()) << "item " << i;
    for (size_t k = 0; k < a[i].parts.size(); ++k) {
      const Part &p = a[i].parts[k], &q = b[i].parts[k];
      EXPECT_EQ(p.id, q.id);
      EXPECT_EQ(p.surface, q.surface);
      EXPECT_EQ(p.closed, q.closed);
      EXPECT_EQ(p.dim, q.dim);
      ASSERT_EQ(p.positions.size(), q.positions.size());
      EXPECT_EQ(0, std::memcmp(p.positions.data(), q.positions.data(), p.positions.size() * sizeof(glm::dvec4)))
          << "item " << i << " part " << k << " differs in its bits";
      EXPECT_EQ(p.triangles, q.triangles);
    }
  }
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("sb_scene_parts_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(std::random_device{}()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// A scene of a knot and a torus, both edited with awkward doubles, a sketched 4D curve and
// a sketched surface; saved as --save-scene does.
struct Saved : SceneHarness {
  SceneEditService edit{scene};
  TempDir dir;
  std::string file = (dir.path / "edited.json").string();
  std::vector<ItemView> before;
  Saved() {
    std::string error;
    EXPECT_TRUE(scene.add_item(host, {"torus_knot", {}}, &error)) << error;
    EXPECT_TRUE(scene.add_item(host, {"flat_torus", {{"resolution_u", "12"}, {"resolution_v", "8"}}}, &error)) << error;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    // Values that a short decimal form would not round-trip: random doubles, a subnormal, -0.
    for (size_t i = 0; i < 2; ++i) {
      const uint64_t id = edit.item_id_at(uint32_t(i));
      uint32_t n = 0;
      edit.read_positions(id, nullptr, 0, &n);
      std::vector<double> p(size_t(n) * 4);
      edit.read_positions(id, p.data(), n, &n);
      for (double& x : p) x += u(rng) * 1e-3;
      p[0] = 4.9e-324;
      p[1] = -0.0;
      EXPECT_EQ(SB_OK, edit.replace_positions(id, p.data(), n, 4));
    }
    std::vector<double> sketch;
    for (int i = 0; i < 40; ++i) {
      const double t = 2 * M_PI * i / 40;
      sketch.insert(sketch.end(), {std::cos(t) / 3, std::sin(2 * t) / 7, u(rng), u(rng) * 0.1});
    }
    SbCurve c{};
    c.struct_size = sizeof c;
    c.dim = 4;
    c.point_count = 40;
    c.positions = sketch.data();
    c.closed = 1;
    EXPECT_EQ(SB_OK, edit.add_curve(&c, nullptr));
    const double quad[] = {0, 0, 0, 0.1, 1, 0, 0, 1.0 / 3, 1, 1, 0, -0.0, 0, 1, 1e-300, 0.7};
    const uint32_t tris[] = {0, 1, 2, 0, 2, 3};
    SbSurface s{};
    s.struct_size = sizeof s;
    s.dim = 4;
    s.vertex_count = 4;
    s.positions = quad;
    s.triangle_count = 2;
    s.triangles = tris;
    EXPECT_EQ(SB_OK, edit.add_surface(&s, nullptr));
    before = snapshot(scene);
    SceneSpec spec;
    EXPECT_TRUE(scene_items_spec(scene, file, &spec.items, &error)) << error;
    EXPECT_TRUE(save_atomically(file, scene_to_json(spec), &error)) << error;
  }
};

TEST(scene_parts, an_edited_and_sketched_scene_reloads_bit_for_bit_with_its_ids_and_flags) {
  Saved saved;
  ASSERT_EQ(saved.before.size(), 4u);
  EXPECT_TRUE(saved.before[0].edited && saved.before[1].edited);
  std::string error;
  const auto spec = read_scene(saved.file, &error);
  ASSERT_TRUE(spec) << error;
  ASSERT_EQ(spec->items.size(), 4u);
  EXPECT_EQ(spec->items[0].object, "torus_knot");  // the edited item keeps its object and parameters
  EXPECT_FALSE(spec->items[0].params.empty());
  EXPECT_TRUE(spec->items[0].edited);
  EXPECT_TRUE(spec->items[2].object.empty());  // the sketch has no object, and still reloads
  SceneHarness other;
  std::vector<std::string> errors;
  ASSERT_TRUE(other.scene.add_items(other.host, spec->items, [&](size_t, const std::string& e) { errors.push_back(e); }));
  EXPECT_TRUE(errors.empty()) << errors[0];
  expect_same(saved.before, snapshot(other.scene));
  // An edited item's object is there for a rebuild from its parameters.
  ASSERT_TRUE(other.scene.items()[0].object);
  // A second save of the reloaded scene writes the same file.
  SceneSpec again;
  const std::string file2 = (saved.dir.path / "edited.json").string();
  std::ifstream in1(saved.file);
  const std::string text1((std::istreambuf_iterator<char>(in1)), {});
  ASSERT_TRUE(scene_items_spec(other.scene, file2, &again.items, &error)) << error;
  EXPECT_EQ(text1, scene_to_json(again));
}

TEST(scene_parts, new_ids_never_take_a_saved_one) {
  Saved saved;
  std::string error;
  auto spec = read_scene(saved.file, &error);
  ASSERT_TRUE(spec) << error;
  // An item without saved ids comes first: the saved ids are still the saved items'.
  spec->items.insert(spec->items.begin(), SceneItemSpec{"flat_torus", {}});
  SceneHarness other;
  ASSERT_TRUE(other.scene.add_items(other.host, spec->items, {}));
  std::set<uint64_t> ids;
  size_t parts = 0;
  for (const SceneItem& it : other.scene.items()) {
    for (const PartMeta& m : it.surface_meta) ids.insert(m.id), ++parts;
    for (const PartMeta& m : it.curve_meta) ids.insert(m.id), ++parts;
  }
  EXPECT_EQ(ids.size(), parts);
  std::vector<ItemView> after = snapshot(other.scene);
  after.erase(after.begin());
  expect_same(saved.before, after);
}

// The text of a file, and writes it back with one line replaced.
void replace_in_file(const std::string& path, const std::string& from, const std::string& to) {
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  std::ofstream(path) << text;
}

TEST(scene_parts, a_malformed_inline_curve_leaves_its_item_out_naming_file_line_and_reason) {
  Saved saved;
  // The sketched curve's third point loses a coordinate.
  std::ifstream in(saved.file);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const size_t curve = text.find("\"kind\": \"curve\"", text.find("\"kind\": \"curve\"") + 1);  // the sketch's
  ASSERT_NE(curve, std::string::npos);
  const size_t pts = text.find("\"points\"", curve);
  size_t p = pts;
  for (int k = 0; k < 3; ++k) p = text.find('[', p + 1);  // "[" of the list, of point 0, of point 1
  p = text.find('[', p + 1);                               // point 2
  const size_t comma = text.find(',', p);
  text.replace(p + 1, comma - p - 1, "\"oops\"");  // its first number becomes a string
  std::ofstream(saved.file) << text;
  int line = 1;
  for (size_t i = 0; i < text.find("oops", p); ++i) line += text[i] == '\n';
  std::string error;
  const auto spec = read_scene(saved.file, &error);
  ASSERT_TRUE(spec) << error;  // the file still reads: one item is bad
  SceneHarness other;
  std::vector<std::string> errors;
  ASSERT_TRUE(other.scene.add_items(other.host, spec->items, [&](size_t, const std::string& e) { errors.push_back(e); }));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(saved.file + ":" + std::to_string(line) + ":"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("point 2: not a finite number"), std::string::npos) << errors[0];
  EXPECT_EQ(other.scene.items().size(), 3u);  // the rest loads
}

TEST(scene_parts, a_malformed_4off_file_leaves_its_item_out_naming_the_4off_file_and_line) {
  Saved saved;
  std::string off;
  for (const auto& e : fs::directory_iterator(saved.dir.path))
    if (e.path().extension() == ".4off" && e.path().string().find("edited.") != std::string::npos) {
      std::ifstream in(e.path());
      std::string t((std::istreambuf_iterator<char>(in)), {});
      if (t.find("\n4 2 0\n") != std::string::npos) off = e.path().string();  // the sketched quad
    }
  ASSERT_FALSE(off.empty());
  replace_in_file(off, "\n4 2 0\n", "\n4 2 0\n0 0 zero 0.1\n");
  std::string error;
  const auto spec = read_scene(saved.file, &error);
  ASSERT_TRUE(spec) << error;
  SceneHarness other;
  std::vector<std::string> errors;
  ASSERT_TRUE(other.scene.add_items(other.host, spec->items, [&](size_t, const std::string& e) { errors.push_back(e); }));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(off + ":4:"), std::string::npos) << errors[0];
  EXPECT_EQ(other.scene.items().size(), 3u);
  // A missing 4OFF file: named too.
  fs::remove(off);
  SceneHarness third;
  errors.clear();
  ASSERT_TRUE(third.scene.add_items(third.host, spec->items, [&](size_t, const std::string& e) { errors.push_back(e); }));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find(off), std::string::npos) << errors[0];
  EXPECT_EQ(third.scene.items().size(), 3u);
}

TEST(scene_parts, an_edited_item_whose_object_plugin_is_missing_loads_from_its_saved_geometry) {
  Saved saved;
  std::string error;
  auto spec = read_scene(saved.file, &error);
  ASSERT_TRUE(spec) << error;
  ASSERT_TRUE(spec->items[1].has_parts);
  spec->items[1].object = "no_such_object";  // the flat torus's plugin is not installed here
  SceneHarness other;
  std::vector<std::string> errors;
  ASSERT_TRUE(other.scene.add_items(other.host, spec->items, [&](size_t, const std::string& e) { errors.push_back(e); }));
  EXPECT_TRUE(errors.empty()) << errors[0];
  const std::vector<std::string> notes = other.scene.take_notes();
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("'no_such_object' is missing"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("saved geometry"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("rebuilding"), std::string::npos) << notes[0];
  // Its geometry and ids as saved, bit for bit; it says it was edited and names its object.
  std::vector<ItemView> expected = saved.before;
  expected[1].object = "";  // no instance
  expect_same(expected, snapshot(other.scene));
  EXPECT_EQ(other.scene.items()[1].object_id(), "no_such_object");
  // A rebuild from its parameters is refused naming the plugin; the geometry stays.
  EXPECT_FALSE(other.scene.rebuild(1, &error));
  EXPECT_NE(error.find("no_such_object"), std::string::npos) << error;
  expect_same(expected, snapshot(other.scene));
  // Saved again, it keeps its object and parameters for when the plugin is back.
  std::vector<SceneItemSpec> again;
  ASSERT_TRUE(scene_items_spec(other.scene, (saved.dir.path / "again.json").string(), &again, &error)) << error;
  ASSERT_EQ(again.size(), 4u);
  EXPECT_EQ(again[1].object, "no_such_object");
  EXPECT_EQ(again[1].params, spec->items[1].params);
  EXPECT_TRUE(again[1].edited && again[1].has_parts);
  // Without saved geometry there is nothing to load: the item is left out, naming the plugin.
  SceneItemSpec bare;
  bare.object = "no_such_object";
  SceneHarness third;
  errors.clear();
  EXPECT_TRUE(third.scene.add_items(third.host, {bare}, [&](size_t, const std::string& e) { errors.push_back(e); }));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("no_such_object"), std::string::npos) << errors[0];
  EXPECT_TRUE(third.scene.items().empty());
}

}  // namespace
}  // namespace sb::app
