// The plugin authors' tools as a user runs them (the shadowbench executable): --describe
// and --list-plugins --json say what the plugin itself declares, and --validate-plugin
// passes every shipped plugin and fails each broken fixture at the rule it breaks.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace {

struct CliRun {
  int status = -1;
  std::string out;
};

CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(SB_BIN) + " " + args + " 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::vector<std::string> shipped() {
  std::vector<std::string> ids;
  std::stringstream ss(SB_TEST_SHIPPED);
  for (std::string id; std::getline(ss, id, ',');) ids.push_back(id);
  return ids;
}

const std::string kPath = std::string("--plugin-path ") + SB_TEST_PLUGIN_DIR;

// The parameters as an instance declares them, through the ABI.
std::vector<SbParamInfo> declared(const std::string& id, sb::loader::PluginRegistry& reg) {
  sb::loader::HostLog log;
  log.set_echo(false);
  sb::loader::ServiceTable services;
  sb::loader::PluginHost host(reg, log, services, "/nonexistent");
  std::string error;
  std::vector<SbParamInfo> out;
  auto collect = [&](sb::IParameters* p) {
    for (uint32_t i = 0; p && i < p->count(); ++i) {
      SbParamInfo info{};
      info.struct_size = sizeof info;
      if (p->info(i, &info) == SB_OK) out.push_back(info);
    }
  };
  const sb::loader::PluginRecord* r = reg.find(id);
  if (!r) return out;
  if (r->kind == SB_KIND_OBJECT) { auto in = host.create_object(id, &error); collect(in->raw()->parameters()); }
  if (r->kind == SB_KIND_MODE) { auto in = host.create_mode(id, &error); collect(in->raw()->parameters()); }
  if (r->kind == SB_KIND_DEVICE) { auto in = host.create_device(id, &error); collect(in->raw()->parameters()); }
  if (r->kind == SB_KIND_SONIFIER) { auto in = host.create_sonifier(id, &error); collect(in->raw()->parameters()); }
  return out;
}

void expect_matches(const nlohmann::json& d, const sb::loader::PluginRecord& r, const std::vector<SbParamInfo>& params) {
  EXPECT_EQ(d.value("id", ""), r.id);
  EXPECT_EQ(d.value("name", ""), r.name);
  EXPECT_EQ(d.value("description", ""), r.description);
  EXPECT_EQ(d.value("kind", ""), sb::loader::kind_name(r.kind));
  ASSERT_TRUE(d.contains("parameters")) << r.id;
  ASSERT_EQ(d["parameters"].size(), params.size()) << r.id;
  for (size_t i = 0; i < params.size(); ++i) {
    const nlohmann::json& p = d["parameters"][i];
    const SbParamInfo& q = params[i];
    EXPECT_EQ(p.value("id", ""), q.id);
    EXPECT_EQ(p.value("unit", "?"), q.unit ? q.unit : "");
    EXPECT_EQ(p["flags"].size(), size_t(__builtin_popcount(q.flags & 7u))) << r.id << "." << q.id;
    const std::string type = p.value("type", "");
    if (q.type == SB_PARAM_DOUBLE || q.type == SB_PARAM_INT) {
      EXPECT_EQ(type, q.type == SB_PARAM_DOUBLE ? "double" : "int");
      EXPECT_DOUBLE_EQ(p["min"].get<double>(), q.min_value) << r.id << "." << q.id;
      EXPECT_DOUBLE_EQ(p["max"].get<double>(), q.max_value) << r.id << "." << q.id;
      EXPECT_DOUBLE_EQ(p["default"].get<double>(), q.default_value) << r.id << "." << q.id;
    } else if (q.type == SB_PARAM_BOOL) {
      EXPECT_EQ(type, "bool");
      EXPECT_EQ(p["default"].get<bool>(), q.default_value != 0);
    } else if (q.type == SB_PARAM_CHOICE) {
      EXPECT_EQ(type, "choice");
      std::string joined;
      for (const auto& c : p["choices"]) joined += (joined.empty() ? "" : "|") + c.get<std::string>();
      EXPECT_EQ(joined, q.choices);
      EXPECT_EQ(p["default"].get<std::string>(), p["choices"][size_t(q.default_value)].get<std::string>());
    } else {
      EXPECT_EQ(type, "string");
      EXPECT_EQ(p["default"].get<std::string>(), q.default_string ? q.default_string : "");
    }
  }
}

TEST(plugin_tools, describe_says_what_each_shipped_plugin_declares) {
  sb::loader::PluginRegistry reg;
  reg.scan({SB_TEST_PLUGIN_DIR});
  for (const std::string& id : shipped()) {
    const CliRun r = run(kPath + " --describe " + id + " --json");
    ASSERT_EQ(r.status, 0) << id;
    const nlohmann::json d = nlohmann::json::parse(r.out, nullptr, false);
    ASSERT_FALSE(d.is_discarded()) << r.out;
    expect_matches(d, *reg.find(id), declared(id, reg));
  }
  // The text form names every parameter.
  const CliRun text = run(kPath + " --describe flat_torus");
  ASSERT_EQ(text.status, 0);
  for (const SbParamInfo& q : declared("flat_torus", reg)) EXPECT_NE(text.out.find(q.id), std::string::npos) << q.id;
}

TEST(plugin_tools, describe_of_an_unknown_id_fails) {
  EXPECT_EQ(run(kPath + " --describe no_such_plugin").status, 1);
}

TEST(plugin_tools, list_plugins_json_carries_the_descriptions) {
  sb::loader::PluginRegistry reg;
  reg.scan({SB_TEST_PLUGIN_DIR});
  const CliRun r = run(kPath + " --list-plugins --json");
  ASSERT_EQ(r.status, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.contains("plugins"));
  ASSERT_EQ(j["plugins"].size(), reg.records().size());
  for (const nlohmann::json& d : j["plugins"]) {
    const sb::loader::PluginRecord* rec = reg.find(d.value("id", ""));
    ASSERT_NE(rec, nullptr) << d.dump();
    expect_matches(d, *rec, declared(rec->id, reg));
  }
}

// budget_us: the shipped plugins are held to a budget no machine load can break (timings
// do not decide pass or fail in tests); the sleeper fixture's 5 ms sleep exceeds the
// default 1000 us on any machine.
TEST(plugin_tools, a_plugin_that_crashes_when_created_costs_only_its_own_parameters) {
  // The fixture folder holds it beside plugins that work; the listing and --describe
  // create instances in a child process, so the host lists everything and exits 0.
  const CliRun r = run(kPath + " --plugin-dir " + SB_TEST_VALIDATOR_FIXTURES + " --list-plugins --json");
  ASSERT_EQ(r.status, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.contains("plugins")) << r.out;
  bool crashed = false, others = false;
  for (const nlohmann::json& d : j["plugins"]) {
    if (d.value("id", "") == "broken_crash_create") {
      crashed = true;
      EXPECT_FALSE(d.contains("parameters"));
      EXPECT_NE(d.value("parameters_error", "").find("crashed"), std::string::npos) << d.dump();
      EXPECT_EQ(d.value("state", ""), "loaded");
    } else if (d.value("id", "") == "broken_random_build") {
      others = d.contains("parameters") && d["parameters"].size() == 2;
    }
  }
  EXPECT_TRUE(crashed);
  EXPECT_TRUE(others);
  const CliRun d = run(kPath + " --plugin-dir " + SB_TEST_VALIDATOR_FIXTURES + " --describe broken_crash_create");
  EXPECT_EQ(d.status, 0);
  EXPECT_NE(d.out.find("crashed"), std::string::npos) << d.out;
}

nlohmann::json validate(const std::string& file, const char* budget_us = "1000") {
  const CliRun r = run("--validate-plugin " + file + " --json --validate-tick-samples 300 --tick-budget-us " + budget_us);
  nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  if (j.is_discarded()) return nlohmann::json{{"verdict", "unparsable"}, {"output", r.out}};
  j["exit_status"] = r.status;
  return j;
}

class ShippedPlugin : public testing::TestWithParam<std::string> {};

TEST_P(ShippedPlugin, passes_the_validator) {
  // oogl_file builds nothing until it is given a file.
  const std::string extra =
      GetParam() == "oogl_file" ? std::string(" --validate-params path=") + SB_TEST_DATA_DIR + "/meshview/4torus.4mesh" : "";
  const nlohmann::json j = validate(std::string(SB_TEST_PLUGIN_DIR) + "/" + GetParam() + ".so" + extra, "1000000");
  ASSERT_EQ(j.value("verdict", ""), "pass") << j.dump(2);
  EXPECT_EQ(j["exit_status"], 0);
  EXPECT_EQ(j["checks"].size(), 12u);
  EXPECT_EQ(j["checks"][0]["verdict"], "pass");  // it loaded
}
INSTANTIATE_TEST_SUITE_P(validator, ShippedPlugin, testing::ValuesIn(shipped()),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

struct Broken {
  std::string file;
  std::string check;
  std::string also = "";  // a later check the same broken rule fails too
};
void PrintTo(const Broken& b, std::ostream* os) { *os << b.file; }
class BrokenPlugin : public testing::TestWithParam<Broken> {};

TEST_P(BrokenPlugin, fails_the_check_for_the_rule_it_breaks_and_no_other) {
  const nlohmann::json j = validate(GetParam().file);
  ASSERT_EQ(j.value("verdict", ""), "fail") << j.dump(2);
  EXPECT_EQ(j["exit_status"], 1);
  bool seen = false;
  for (const nlohmann::json& c : j["checks"]) {
    if (c["name"] == GetParam().check) {
      EXPECT_EQ(c["verdict"], "fail") << c.dump();
      seen = true;
    } else if (!(seen && c["name"] == GetParam().also)) {
      EXPECT_NE(c["verdict"], "fail") << c.dump();
    }
  }
  EXPECT_TRUE(seen);
}

std::vector<Broken> broken() {
  const std::string v = SB_TEST_VALIDATOR_FIXTURES, m = SB_TEST_MODE_FIXTURES;
  return {{v + "/broken_leaky_create.so", "create_destroy"},   {v + "/broken_crash_restart.so", "call_order"},
          {v + "/broken_forgetful_param.so", "params_round_trip", "params_out_of_range"}, {v + "/broken_unclamped_param.so", "params_out_of_range"},
          {v + "/broken_random_build.so", "build_deterministic"},  {m + "/test_sleeper.so", "tick_budget"},
          {v + "/broken_thread_bound.so", "tick_thread"},      {v + "/broken_reads_past.so", "struct_size_smaller"},
          {v + "/broken_exact_size.so", "struct_size_larger"}, {v + "/broken_escaping_throw.so", "exceptions"}};
}
INSTANTIATE_TEST_SUITE_P(validator, BrokenPlugin, testing::ValuesIn(broken()),
                         [](const testing::TestParamInfo<Broken>& i) { return i.param.check; });

TEST(plugin_tools, a_file_that_is_not_a_plugin_fails_load_and_skips_the_rest) {
  const nlohmann::json j = validate(std::string(SB_TEST_ABI_FIXTURES) + "/fixture_not_elf.so");
  ASSERT_EQ(j.value("verdict", ""), "fail");
  EXPECT_EQ(j["checks"][0]["verdict"], "fail");
  for (size_t i = 1; i < j["checks"].size(); ++i) EXPECT_EQ(j["checks"][i]["verdict"], "skip");
}

}  // namespace
