// The report and the saved files are JSON with whatever text the run produced: a file name
// or a plugin's message with invalid UTF-8 must not abort the program (nlohmann throws
// type_error 316 when dumping one).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "report.h"
#include "workshop_files.h"

namespace sb::app {
namespace {

const std::string BAD_UTF8 = "scene-\xff\xfe.json: caf\xc3\x28";

TEST(report, a_message_with_invalid_utf8_is_written_with_replacement_characters) {
  Report r;
  r.messages.push_back(BAD_UTF8);
  r.screenshot = "shot-\xe9.png";
  std::string text;
  ASSERT_NO_THROW(text = r.to_json());
  const nlohmann::json j = nlohmann::json::parse(text);  // valid UTF-8 again
  const std::string m = j["messages"][0].get<std::string>();
  EXPECT_EQ(m.rfind("scene-", 0), 0u) << m;
  EXPECT_NE(m.find("\xef\xbf\xbd"), std::string::npos) << m;  // U+FFFD
}

TEST(report, saved_scenes_and_profiles_with_invalid_utf8_text_are_written) {
  SceneSpec s;
  s.items.push_back({"oogl_file", {{"file", BAD_UTF8}}});
  std::string text;
  ASSERT_NO_THROW(text = scene_to_json(s));
  std::string error;
  EXPECT_TRUE(parse_scene_text(text, "s.json", &error)) << error;
  ProfileSpec p;
  p.name = BAD_UTF8;
  p.scene = "/tmp/\xff.json";
  ASSERT_NO_THROW(text = profile_to_json(p));
  EXPECT_TRUE(parse_profile_text(text, "p.json", &error)) << error;
}

}  // namespace
}  // namespace sb::app
