// Shared helpers for the formats tests: real-file locations, temp files, conversions.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "core/geometry.h"
#include "oogl_reader.h"

namespace sb::test {

inline std::string geomview_dir() { return SB_TEST_GEOMVIEW_DIR; }
inline std::string meshview_dir() { return SB_TEST_MESHVIEW_DIR; }
inline bool have_geomview() { return std::filesystem::is_directory(geomview_dir()); }
inline bool have_meshview() { return std::filesystem::is_directory(meshview_dir()); }
#define SB_NEED_GEOMVIEW() \
  if (!sb::test::have_geomview()) GTEST_SKIP() << "/usr/share/geomview/geom missing: install geomview (apt-get install geomview)"
// The MeshView samples ship with the tests (tests/data/meshview): missing is a failure, not a skip.
#define SB_NEED_MESHVIEW() \
  ASSERT_TRUE(sb::test::have_meshview()) << sb::test::meshview_dir() << " missing: the tests' own data"

// A fresh folder per test under the system temp dir.
inline std::filesystem::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto d = std::filesystem::temp_directory_path() /
           ("sb_formats_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

inline std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// "FILE:LINE: reason" with FILE the path given and LINE a number.
inline bool names_file_and_line(const std::string& error, const std::string& path) {
  if (error.rfind(path + ":", 0) != 0) return false;
  return std::regex_search(error.substr(path.size()), std::regex("^:[0-9]+: \\S"));
}

// The reader's part as the host keeps it (w = 0 for 3D files).
inline core::Surface to_core(const oogl::Surface& s) {
  core::Surface c;
  c.name = s.name;
  c.source_dim = s.dim;
  for (size_t i = 0; i < s.vertex_count(); ++i) {
    const double* p = &s.positions[i * s.dim];
    c.positions.emplace_back(p[0], p[1], p[2], s.dim == 4 ? p[3] : 0.0);
  }
  for (size_t t = 0; t + 2 < s.triangles.size(); t += 3)
    c.triangles.emplace_back(s.triangles[t], s.triangles[t + 1], s.triangles[t + 2]);
  c.grid_u = s.grid_u, c.grid_v = s.grid_v, c.wrap_u = s.wrap_u, c.wrap_v = s.wrap_v;
  return c;
}

}  // namespace sb::test
