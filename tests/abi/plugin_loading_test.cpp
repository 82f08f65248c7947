// The loader refuses every kind of broken plugin with the file and the reason, loads the
// rest, and drives each plugin kind through the ABI only.
#include <gtest/gtest.h>

#include <elf.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::loader {
namespace {

std::vector<std::string> shipped_ids() {
  std::vector<std::string> ids;
  std::stringstream ss(SB_TEST_SHIPPED);
  for (std::string id; std::getline(ss, id, ',');) ids.push_back(id);
  return ids;
}

const PluginRecord* record_for_file(const PluginRegistry& reg, const std::string& file) {
  for (const PluginRecord& r : reg.records())
    if (r.path.size() >= file.size() && r.path.compare(r.path.size() - file.size(), file.size(), file) == 0) return &r;
  return nullptr;
}

struct Harness {
  PluginRegistry registry;
  HostLog log;
  ServiceTable services;
  PluginHost host{registry, log, services, "/nonexistent-assets"};
  Harness() { log.set_echo(false); }
};

TEST(plugin_loading, every_shipped_plugin_loads) {
  PluginRegistry reg;
  reg.scan({SB_TEST_PLUGIN_DIR});
  const auto ids = shipped_ids();
  ASSERT_FALSE(ids.empty());
  for (const std::string& id : ids) {
    const PluginRecord* r = reg.find(id);
    ASSERT_NE(r, nullptr) << id << " did not load";
    EXPECT_EQ(r->abi_major, SB_ABI_MAJOR);
  }
  for (const PluginRecord& r : reg.records()) EXPECT_TRUE(r.loaded) << r.path << ": " << r.reason;
}

TEST(plugin_loading, broken_plugins_are_refused_with_file_and_reason_and_the_rest_load) {
  PluginRegistry reg;
  reg.scan({SB_TEST_PLUGIN_DIR, SB_TEST_FIXTURE_DIR});
  struct Expect {
    const char* file;
    const char* reason;
  };
  const Expect cases[] = {
      {"fixture_wrong_major.so", "built for ABI 2.0"},
      {"fixture_short.so", "descriptor too short"},
      {"fixture_null_id.so", "null id"},
      {"fixture_duplicate.so", "duplicate id 'flat_torus'"},
      {"fixture_no_entry.so", "no entry symbol"},
      {"fixture_not_elf.so", "not an ELF shared library"},
      {"fixture_zero_size.so", "descriptor too short (0 bytes)"},
      {"fixture_future_minor.so", "built for ABI 1.9, newer than this host's 1.1"},
      {"fixture_dangling_name.so", "descriptor's name points outside the library"},
      {"fixture_dangling_create.so", "descriptor's create function is not code in the library"},
      {"fixture_data_create.so", "descriptor's create function is not code in the library"},
  };
  for (const Expect& e : cases) {
    const PluginRecord* r = record_for_file(reg, e.file);
    ASSERT_NE(r, nullptr) << e.file << " was not seen";
    EXPECT_FALSE(r->loaded) << e.file;
    EXPECT_NE(r->reason.find(e.reason), std::string::npos) << e.file << ": " << r->reason;
    EXPECT_NE(r->path.find(SB_TEST_FIXTURE_DIR), std::string::npos);
  }
  for (const std::string& id : shipped_ids()) EXPECT_NE(reg.find(id), nullptr) << id;
  // A longer descriptor than this host's (a later minor's appended fields) is read as far
  // as this host knows.
  EXPECT_NE(reg.find("fixture_long"), nullptr);
  // The duplicate did not replace the original.
  EXPECT_EQ(reg.find("flat_torus")->path.find(SB_TEST_FIXTURE_DIR), std::string::npos);
}

// Broken copies of a real plugin, made here: a half-finished copy into the plugin folder,
// libraries for another class or machine, and names that are not files. dlopen would map
// the truncated ones and die of SIGBUS; the loader must refuse each from its headers.
TEST(plugin_loading, truncated_foreign_and_non_regular_files_are_refused_before_dlopen) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("sb_abi_broken_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path real = fs::path(SB_TEST_PLUGIN_DIR) / "flat_torus.so";
  std::ifstream in(real, std::ios::binary);
  const std::string bytes(std::istreambuf_iterator<char>(in), {});
  ASSERT_GT(bytes.size(), 2000u) << real;
  auto write = [&](const char* name, std::string b) { std::ofstream(dir / name, std::ios::binary) << b; };
  write("cut_1000.so", bytes.substr(0, 1000));
  write("cut_100.so", bytes.substr(0, 100));  // inside the program header table
  write("cut_10.so", bytes.substr(0, 10));    // inside the ELF header
  std::string other = bytes;
  other[EI_CLASS] = ELFCLASS32;
  write("class_32.so", other);
  other = bytes;
  const uint16_t machine = EM_X86_64 == reinterpret_cast<const Elf64_Ehdr*>(bytes.data())->e_machine ? EM_AARCH64 : EM_X86_64;
  std::memcpy(&other[offsetof(Elf64_Ehdr, e_machine)], &machine, sizeof machine);
  write("other_machine.so", other);
  write("whole_copy.so", bytes);
  ASSERT_EQ(::mkfifo((dir / "fifo.so").c_str(), 0600), 0);
  fs::create_directory(dir / "folder.so");

  PluginRegistry reg;
  reg.scan({dir.string()});  // returns (no SIGBUS, no FIFO wait) and records every entry
  const std::string full = std::to_string(bytes.size());
  struct Expect {
    const char* file;
    std::string reason;
  };
  const Expect cases[] = {
      {"cut_1000.so", "truncated: 1000 bytes, its headers need "},
      {"cut_100.so", "truncated: 100 bytes, its headers need "},
      {"cut_10.so", "truncated: 10 bytes, its headers need 64"},
      {"class_32.so", "not a 64-bit ELF file (ELF class 1)"},
      {"other_machine.so", machine == EM_AARCH64 ? "built for AArch64, this host is x86-64" : "built for x86-64"},
      {"fifo.so", "not a regular file"},
      {"folder.so", "not a regular file (a folder)"},
  };
  for (const Expect& e : cases) {
    const PluginRecord* r = record_for_file(reg, e.file);
    ASSERT_NE(r, nullptr) << e.file << " was not seen";
    EXPECT_FALSE(r->loaded) << e.file;
    EXPECT_EQ(r->reason.rfind(e.reason, 0), 0u) << e.file << ": " << r->reason;
    EXPECT_EQ(r->handle, nullptr) << e.file << " was mapped";
  }
  // What the truncated copies need is past their end and within the whole library.
  for (const char* f : {"cut_1000.so", "cut_100.so"}) {
    const std::string& reason = record_for_file(reg, f)->reason;
    const uint64_t need = std::stoull(reason.substr(reason.rfind(' ') + 1));
    EXPECT_GT(need, std::stoull(reason.substr(reason.find(':') + 2)));
    EXPECT_LE(need, bytes.size()) << reason << " (the whole file has " << full << ")";
  }
  const PluginRecord* whole = record_for_file(reg, "whole_copy.so");
  ASSERT_NE(whole, nullptr);
  EXPECT_TRUE(whole->loaded) << whole->reason;
  fs::remove_all(dir);
}

TEST(plugin_loading, a_method_that_throws_disables_the_instance_and_names_file_and_reason) {
  Harness h;
  h.registry.scan({SB_TEST_FIXTURE_DIR});
  std::string error;
  auto obj = h.host.create_object("fixture_throwing", &error);
  ASSERT_TRUE(obj) << error;
  core::Geometry g;
  EXPECT_FALSE(build_geometry(*obj, &g, &error));
  EXPECT_TRUE(obj->disabled());
  EXPECT_EQ(obj->get(), nullptr);
  EXPECT_NE(obj->disabled_reason().find("fixture_throwing.so"), std::string::npos) << obj->disabled_reason();
  EXPECT_NE(obj->disabled_reason().find("fixture failure on purpose"), std::string::npos) << obj->disabled_reason();
  const PluginRecord* r = record_for_file(h.registry, "fixture_throwing.so");
  ASSERT_NE(r, nullptr);
  EXPECT_FALSE(r->loaded);
  EXPECT_EQ(h.registry.find("fixture_throwing"), nullptr);
}

TEST(plugin_loading, object_flat_torus_builds_through_the_abi) {
  Harness h;
  h.registry.scan({SB_TEST_PLUGIN_DIR});
  std::string error;
  auto obj = h.host.create_object("flat_torus", &error);
  ASSERT_TRUE(obj) << error;
  ASSERT_TRUE(set_param_text(obj->get()->parameters(), "resolution_u", "12", &error)) << error;
  core::Geometry g;
  ASSERT_TRUE(build_geometry(*obj, &g, &error)) << error;
  ASSERT_EQ(g.surfaces.size(), 1u);
  const core::Surface& s = g.surfaces[0];
  EXPECT_EQ(s.positions.size(), 12u * 30u);
  EXPECT_EQ(s.triangles.size(), 2u * 12u * 30u);
  EXPECT_EQ(s.euler_characteristic, 0);
  for (const glm::dvec4& p : s.positions) {
    EXPECT_NEAR(p.x * p.x + p.y * p.y, 1.0, 1e-12);  // on the Clifford torus
    EXPECT_NEAR(p.z * p.z + p.w * p.w, 1.0, 1e-12);
  }
  // Bad parameter values are refused with the key and the reason.
  EXPECT_FALSE(set_param_text(obj->get()->parameters(), "resolution_u", "abc", &error));
  EXPECT_NE(error.find("resolution_u"), std::string::npos);
  EXPECT_FALSE(set_param_text(obj->get()->parameters(), "resolution_u", "1", &error));
  EXPECT_NE(error.find("outside"), std::string::npos);
  EXPECT_FALSE(set_param_text(obj->get()->parameters(), "no_such", "1", &error));
  EXPECT_NE(error.find("no parameter 'no_such'"), std::string::npos);
}

// A fractional value for an integer, choice or bool parameter was rounded by the plugin,
// so "resolution_u: 3.5" in a scene was taken silently as 4.
TEST(plugin_loading, whole_number_parameters_refuse_fractions) {
  Harness h;
  h.registry.scan({SB_TEST_PLUGIN_DIR});
  std::string error;
  auto obj = h.host.create_object("flat_torus", &error);
  ASSERT_TRUE(obj) << error;
  sb::IParameters* params = obj->get()->parameters();
  EXPECT_FALSE(set_param_text(params, "resolution_u", "3.5", &error));
  EXPECT_NE(error.find("value 3.5 for 'resolution_u' is not a whole number (the parameter is an integer)"),
            std::string::npos) << error;
  EXPECT_TRUE(set_param_text(params, "resolution_u", "12.0", &error)) << error;  // whole, written as a float
  for (const ParamValue& v : read_params(params)) {
    if (v.id == "resolution_u") {
      EXPECT_EQ(v.number, 12.0);
    }
  }
}

TEST(plugin_loading, mode_inspect_ticks_through_the_abi_with_a_viscous_force) {
  Harness h;
  h.registry.scan({SB_TEST_PLUGIN_DIR});
  std::string error;
  auto mode = h.host.create_mode("inspect", &error);
  ASSERT_TRUE(mode) << error;
  ASSERT_EQ(mode->get()->activate(), SB_OK);
  SbShadowView view{};
  view.struct_size = sizeof view;
  for (int i = 0; i < 4; ++i) view.rotation[i * 5] = 1;
  SbTickInput in{};
  in.struct_size = sizeof in;
  in.view = &view;
  in.probe.struct_size = sizeof in.probe;
  in.probe.su_per_m = 10;
  in.probe.velocity[0] = 1.0;  // 0.1 m/s
  SbTickOutput out{};
  out.struct_size = sizeof out;
  ASSERT_EQ(mode->get()->tick(&in, &out), SB_OK);
  EXPECT_LT(out.force_n[0], 0.0);  // opposes motion
  EXPECT_NEAR(out.force_n[0], -0.4 * 0.1, 1e-12);
  EXPECT_EQ(out.force_n[1], 0.0);
  mode->get()->deactivate();
}

TEST(plugin_loading, device_mouse_without_a_window_fails_to_open_with_a_sentence) {
  Harness h;
  h.registry.scan({SB_TEST_PLUGIN_DIR});
  std::string error;
  auto dev = h.host.create_device("mouse", &error);
  ASSERT_TRUE(dev) << error;
  EXPECT_NE(dev->get()->open(), SB_OK);
  EXPECT_NE(dev->context().last_error().find("needs a window"), std::string::npos);
}

TEST(plugin_loading, a_plugin_built_by_clang_with_only_the_abi_headers_loads) {
  if (std::string(SB_TEST_CLANG_PLUGIN).empty()) GTEST_SKIP() << "clang++ was not found at configure time";
  Harness h;
  h.registry.load_file(SB_TEST_CLANG_PLUGIN);
  ASSERT_EQ(h.registry.records().size(), 1u);
  ASSERT_TRUE(h.registry.records()[0].loaded) << h.registry.records()[0].reason;
  std::string error;
  auto obj = h.host.create_object("hello_curve", &error);
  ASSERT_TRUE(obj) << error;
  core::Geometry g;
  ASSERT_TRUE(build_geometry(*obj, &g, &error)) << error;
  ASSERT_EQ(g.curves.size(), 1u);
  EXPECT_EQ(g.curves[0].positions.size(), 120u);
  EXPECT_TRUE(g.curves[0].closed);
}

TEST(plugin_loading, wrong_kind_and_unknown_ids_are_refused_with_a_sentence) {
  Harness h;
  h.registry.scan({SB_TEST_PLUGIN_DIR});
  std::string error;
  EXPECT_FALSE(h.host.create_mode("flat_torus", &error));
  EXPECT_NE(error.find("is of kind object, not mode"), std::string::npos) << error;
  EXPECT_FALSE(h.host.create_object("no_such_object", &error));
  EXPECT_NE(error.find("no loaded plugin"), std::string::npos) << error;
}

// An instance from create that is none, or whose method table holds something that is no
// code: refused at creation (before any call would crash the host), the plugin disabled.
TEST(plugin_loading, an_instance_that_is_no_instance_is_refused_and_its_plugin_disabled) {
  const std::pair<const char*, const char*> cases[] = {
      {"fixture_bad_instance", "create returned a pointer that is no instance"},
      {"fixture_null_method", "create returned an instance whose build is not code"},
  };
  for (const auto& [id, reason] : cases) {
    Harness h;
    h.registry.scan({SB_TEST_FIXTURE_DIR});
    ASSERT_NE(h.registry.find(id), nullptr) << id << " did not load";
    std::string error;
    EXPECT_EQ(h.host.create_object(id, &error), nullptr) << id;
    EXPECT_NE(error.find(reason), std::string::npos) << id << ": " << error;
    EXPECT_NE(error.find(std::string(id) + ".so"), std::string::npos) << error;
    EXPECT_EQ(h.registry.find(id), nullptr) << id << " is still loaded";
  }
  // A real plugin's instance passes: every shipped kind is created in the tests above.
}

// What the ABI calls a static string (SbEvent::name): inside a loaded object's image.
TEST(plugin_loading, a_static_string_is_one_in_a_loaded_image_and_nothing_else_is) {
  EXPECT_TRUE(is_static_string("a literal"));
  EXPECT_FALSE(is_static_string(nullptr));
  EXPECT_FALSE(is_static_string(reinterpret_cast<const char*>(uintptr_t(16))));
  const std::string heap(64, 'h');
  EXPECT_FALSE(is_static_string(heap.c_str()));
  char stack[8] = "stack";
  EXPECT_FALSE(is_static_string(stack));
}

TEST(plugin_loading, path_lists_split_on_colons) {
  EXPECT_EQ(split_path_list("a:b::c"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_TRUE(split_path_list("").empty());
}

}  // namespace
}  // namespace sb::loader
