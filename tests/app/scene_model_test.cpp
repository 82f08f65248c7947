// The scene model's loading cost: a frame analyses the whole scene (sheet crossings are
// pairwise over its surfaces), so loading must publish a constant number of frames, not
// one per item. Counted, not timed.
#include <gtest/gtest.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

using Harness = SceneHarness;

std::vector<SceneItemSpec> small_tori(size_t n) {
  std::vector<SceneItemSpec> specs;
  for (size_t i = 0; i < n; ++i)
    specs.push_back({"flat_torus", {{"resolution_u", "4"}, {"resolution_v", "4"}, {"radius_u", std::to_string(0.5 + 0.01 * double(i))}}});
  return specs;
}

TEST(scene_model, loading_n_items_publishes_one_frame_whatever_n) {
  for (size_t n : {1u, 10u, 40u}) {
    Harness h;
    const uint64_t before = h.scene.publish_count();
    std::vector<std::string> errors;
    ASSERT_TRUE(h.scene.add_items(h.host, small_tori(n), [&](size_t, const std::string& e) { errors.push_back(e); }));
    EXPECT_TRUE(errors.empty()) << errors.front();
    EXPECT_EQ(h.scene.publish_count() - before, 1u) << n << " items";
    ASSERT_EQ(h.scene.items().size(), n);
    const core::ShadowFrame* f = h.frames.latest();
    ASSERT_NE(f, nullptr);
    EXPECT_EQ(f->items().size(), n);  // the one frame holds them all
    EXPECT_EQ(f->generation(), h.scene.publish_count());
  }
}

TEST(scene_model, a_failing_item_is_left_out_with_its_index_and_the_rest_load) {
  Harness h;
  std::vector<SceneItemSpec> specs = small_tori(3);
  specs.insert(specs.begin() + 1, SceneItemSpec{"flat_torus", {{"resolution_u", "1"}}});  // below the range
  specs.insert(specs.begin() + 2, SceneItemSpec{"no_such_object", {}});
  std::vector<std::pair<size_t, std::string>> errors;
  ASSERT_TRUE(h.scene.add_items(h.host, specs, [&](size_t i, const std::string& e) { errors.emplace_back(i, e); }));
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].first, 1u);
  EXPECT_NE(errors[0].second.find("resolution_u"), std::string::npos) << errors[0].second;
  EXPECT_EQ(errors[1].first, 2u);
  EXPECT_EQ(h.scene.items().size(), 3u);
  EXPECT_EQ(h.scene.publish_count(), 1u);
}

TEST(scene_model, a_stop_request_ends_the_load_between_items_without_publishing) {
  Harness h;
  size_t asked = 0;
  EXPECT_FALSE(h.scene.add_items(h.host, small_tori(20), {}, [&] { return ++asked > 5; }));
  EXPECT_EQ(h.scene.items().size(), 5u);  // asked before each item: the sixth question stopped it
  EXPECT_EQ(h.scene.publish_count(), 0u);  // quitting: no frame analysed for nothing
}

}  // namespace
}  // namespace sb::app
