// The OOGL reader on every real Geomview and MeshView file, on hand-broken files, and on
// random corruptions of small ones.
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "formats_fixture.h"

namespace sb::test {
namespace {

namespace fs = std::filesystem;

oogl::Parts must_read(const std::string& path) {
  oogl::Parts p;
  std::string error;
  EXPECT_TRUE(oogl::read_file(path, &p, &error)) << error;
  return p;
}

std::vector<std::string> all_files(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(oogl_read_file, every_real_file_loads_or_fails_naming_file_and_line) {
  SB_NEED_GEOMVIEW();
  std::vector<std::string> files = all_files(geomview_dir());
  if (have_meshview())
    for (const auto& f : all_files(meshview_dir())) files.push_back(f);
  ASSERT_GT(files.size(), 80u);
  size_t loaded = 0;
  for (const std::string& f : files) {
    oogl::Parts p;
    std::string error;
    if (oogl::read_file(f, &p, &error)) {
      ++loaded;
      EXPECT_FALSE(p.surfaces.empty() && p.curves.empty()) << f;
      for (const auto& s : p.surfaces) {
        ASSERT_TRUE(s.dim == 3 || s.dim == 4) << f;
        ASSERT_EQ(s.positions.size() % s.dim, 0u) << f;
        for (uint32_t i : s.triangles) ASSERT_LT(i, s.vertex_count()) << f;
        for (double x : s.positions) ASSERT_TRUE(std::isfinite(x)) << f;
      }
    } else {
      EXPECT_TRUE(names_file_and_line(error, f)) << error;
    }
  }
  EXPECT_GE(loaded, 85u);  // 89 of the 122 load today; the rest are INST/GROUP/BEZ/images/READMEs
}

struct Expect {
  const char* file;
  uint32_t dim;
  size_t surfaces, vertices, polygons, triangles, curves, points;
};

void check(const std::string& path, const Expect& e) {
  const oogl::Parts p = must_read(path);
  size_t v = 0, poly = 0, tri = 0, pts = 0;
  uint32_t dim = 0;
  for (const auto& s : p.surfaces) {
    v += s.vertex_count(), poly += s.polygon_sizes.size(), tri += s.triangles.size() / 3;
    dim = std::max(dim, s.dim);
  }
  for (const auto& c : p.curves) pts += c.point_count(), dim = std::max(dim, c.dim);
  EXPECT_EQ(dim, e.dim) << e.file;
  EXPECT_EQ(p.surfaces.size(), e.surfaces) << e.file;
  EXPECT_EQ(v, e.vertices) << e.file;
  EXPECT_EQ(poly, e.polygons) << e.file;
  EXPECT_EQ(tri, e.triangles) << e.file;
  EXPECT_EQ(p.curves.size(), e.curves) << e.file;
  EXPECT_EQ(pts, e.points) << e.file;
}

TEST(oogl_read_file, geomview_files_load_with_their_header_counts) {
  SB_NEED_GEOMVIEW();
  const Expect cases[] = {
      {"hypercube.off", 4, 1, 16, 12, 24, 0, 0},
      {"trapezoid.4d.off", 4, 1, 8, 6, 12, 0, 0},
      {"moebius.4d.mesh", 4, 1, 121, 100, 200, 0, 0},
      {"spherical/flattorus.mesh", 4, 1, 256, 256, 512, 0, 0},
      {"spherical/ruledtorus.mesh", 4, 1, 400, 400, 800, 0, 0},  // vertices wrap across lines
      {"spherical/tetraplex.off", 4, 1, 120, 1200, 1200, 0, 0},
      {"tri.4d.vect", 4, 0, 0, 0, 0, 1, 3},
      {"tref.off", 3, 1, 1280, 320, 640, 0, 0},
      {"tref.mesh", 3, 1, 480, 480, 960, 0, 0},
      {"cube.off", 3, 1, 8, 6, 12, 0, 0},
      {"pieces/cube1.off", 3, 1, 8, 6, 12, 0, 0},  // no OFF keyword: the suffix says it
      {"vertcube.off", 3, 1, 8, 6, 12, 0, 0},
      {"facecube.off", 3, 1, 8, 6, 12, 0, 0},
      {"sample.mesh", 3, 1, 400, 361, 722, 0, 0},
      {"tent.mesh", 3, 1, 9, 4, 8, 0, 0},
      {"wraptent.mesh", 3, 1, 9, 6, 12, 0, 0},
      {"sph12.mesh", 3, 1, 169, 144, 288, 0, 0},
      {"xyz.vect", 3, 0, 0, 0, 0, 8, 19},
      {"xwyezed.vect", 3, 0, 0, 0, 0, 14, 41},
      {"moebius.skel", 3, 0, 0, 0, 0, 208, 624},
      {"square.quad", 3, 1, 4, 1, 2, 0, 0},
      {"ref.list", 3, 2, 244, 61, 122, 8, 19},  // includes xyz.vect and dodec.quad
  };
  for (const Expect& e : cases) check(geomview_dir() + "/" + e.file, e);
}

TEST(oogl_read_file, meshview_files_load_as_4d_grids) {
  SB_NEED_MESHVIEW();
  check(meshview_dir() + "/Spin.4mesh", {"Spin.4mesh", 4, 1, 2800, 40 * 69, 2 * 40 * 69, 0, 0});
  check(meshview_dir() + "/4torus.4mesh", {"4torus.4mesh", 4, 1, 900, 900, 1800, 0, 0});
  check(meshview_dir() + "/Klein1.4mesh", {"Klein1.4mesh", 4, 1, 1225, 34 * 34, 2 * 34 * 34, 0, 0});
  const oogl::Parts spin = must_read(meshview_dir() + "/Spin.4mesh");
  ASSERT_EQ(spin.surfaces.size(), 1u);
  EXPECT_EQ(spin.surfaces[0].grid_u, 40u);
  EXPECT_EQ(spin.surfaces[0].grid_v, 70u);
  EXPECT_TRUE(spin.surfaces[0].wrap_u);
  EXPECT_FALSE(spin.surfaces[0].wrap_v);
}

TEST(oogl_read_file, 4d_files_keep_w_as_a_euclidean_coordinate) {
  SB_NEED_GEOMVIEW();
  // flattorus.mesh is the Clifford torus of radius 1/sqrt 2 in each plane: if `4` were
  // read as homogeneous, x^2 + y^2 would not be 1/2 everywhere.
  const oogl::Parts t = must_read(geomview_dir() + "/spherical/flattorus.mesh");
  ASSERT_EQ(t.surfaces.size(), 1u);
  const auto& s = t.surfaces[0];
  EXPECT_TRUE(s.wrap_u && s.wrap_v);
  for (size_t i = 0; i < s.vertex_count(); ++i) {
    const double* p = &s.positions[4 * i];
    EXPECT_NEAR(p[0] * p[0] + p[1] * p[1], 0.5, 1e-12);
    EXPECT_NEAR(p[2] * p[2] + p[3] * p[3], 0.5, 1e-12);
  }
  const oogl::Parts h = must_read(geomview_dir() + "/hypercube.off");
  for (double x : h.surfaces[0].positions) EXPECT_EQ(std::fabs(x), 1.0);
}

TEST(oogl_read_file, unsupported_files_are_refused_with_file_line_and_reason) {
  SB_NEED_GEOMVIEW();
  const std::pair<const char*, const char*> cases[] = {
      {"torus3.oogl", "torus3.oogl:1: INST skipped"},
      {"teapot.bez", "teapot.bez:1: BBP skipped"},
      {"camera-frustum", "camera-frustum:7: unknown OOGL keyword '(camera-prop'"},
      {"unit.sphere", "unit.sphere:1: SPHERE skipped"},
  };
  for (const auto& [file, msg] : cases) {
    oogl::Parts p;
    std::string error;
    EXPECT_FALSE(oogl::read_file(geomview_dir() + "/" + file, &p, &error)) << file;
    EXPECT_NE(error.find(msg), std::string::npos) << error;
  }
}

// A 4MESH pasted into itself many times reached 1.5 GB: the element limits hold for the
// file with all it includes, with the limit in the message.
TEST(oogl_read_text, element_counts_are_limited_per_file) {
  const std::string mesh = "4MESH\n2 2\n0 0 0 0\n1 0 0 0\n0 1 0 0\n1 1 0 0\n";  // 4 vertices, 1 quad
  std::string pasted;
  for (int i = 0; i < 10; ++i) pasted += mesh;
  oogl::ReadOptions o;
  o.max_vertices = 40;
  oogl::Parts p;
  std::string error;
  EXPECT_TRUE(oogl::read_text(pasted, "p.4mesh", &p, &error, o)) << error;
  EXPECT_EQ(p.surfaces.size(), 10u);
  o.max_vertices = 39;
  EXPECT_FALSE(oogl::read_text(pasted, "p.4mesh", &p, &error, o));
  EXPECT_EQ(error, "p.4mesh:56: more than 39 vertices in the file with its includes (the limit for one OOGL file)");
  o = {};
  o.max_faces = 3;
  EXPECT_FALSE(oogl::read_text(pasted, "p.4mesh", &p, &error, o));
  EXPECT_NE(error.find("p.4mesh:20: more than 3 faces"), std::string::npos) << error;
  o = {};
  o.max_triangles = 1;
  EXPECT_FALSE(oogl::read_text("OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n", "q.off", &p, &error, o));
  EXPECT_EQ(error, "q.off:7: more than 1 triangles in the file with its includes (the limit for one OOGL file)");
  o = {};
  o.max_points = 2;
  EXPECT_FALSE(oogl::read_text("VECT\n1 3 0\n3\n0\n0 0 0\n1 0 0\n2 0 0\n", "v.vect", &p, &error, o));
  EXPECT_NE(error.find("v.vect:2: more than 2 curve points"), std::string::npos) << error;
  // The defaults, as docs/FORMATS.md gives them.
  o = {};
  EXPECT_EQ(o.max_file_bytes, uint64_t(256) << 20);
  EXPECT_EQ(o.max_vertices, 2000000u);
  EXPECT_EQ(o.max_faces, 2000000u);
  EXPECT_EQ(o.max_triangles, 4000000u);
  EXPECT_EQ(o.max_points, 2000000u);
}

TEST(oogl_read_text, numbers_beyond_a_double_are_refused) {
  oogl::Parts p;
  std::string error;
  EXPECT_FALSE(oogl::read_text("OFF\n3 1 0\n0 0 0\n1e400 0 0\n0 1 0\n3 0 1 2\n", "t.off", &p, &error));
  EXPECT_EQ(error, "t.off:4: vertex 1: expected a number, got '1e400'");
  EXPECT_FALSE(oogl::read_text("OFF\n" + std::string(310, '3') + " 1 0\n", "t.off", &p, &error));
  EXPECT_NE(error.find("t.off:2: expected the vertex count (an integer)"), std::string::npos) << error;
}

// A FIFO (given, or included) blocked the reader forever; a directory read as empty.
TEST(oogl_read_file, only_regular_files_are_read) {
  const fs::path dir = temp_dir();
  const std::string fifo = (dir / "f.off").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  oogl::Parts p;
  std::string error;
  EXPECT_FALSE(oogl::read_file(fifo, &p, &error));
  EXPECT_EQ(error, fifo + ": is not a regular file (a FIFO)");
  EXPECT_FALSE(oogl::read_file(dir.string(), &p, &error));
  EXPECT_EQ(error, dir.string() + ": is a directory");
  EXPECT_FALSE(oogl::read_file("/dev/zero", &p, &error));
  EXPECT_EQ(error, "/dev/zero: is not a regular file (a character device)");
  const std::string list = (dir / "l.list").string();
  std::ofstream(list) << "LIST\n< f.off\n";
  EXPECT_FALSE(oogl::read_file(list, &p, &error));
  EXPECT_EQ(error.rfind(list + ":2: ", 0), 0u) << error;
  oogl::ReadOptions small;
  small.max_file_bytes = 8;
  EXPECT_FALSE(oogl::read_file(list, &p, &error, small));
  EXPECT_EQ(error, list + ": is 13 bytes, over the limit of 8 bytes for an OOGL file with its includes");
}

TEST(oogl_read_file, a_missing_file_is_named) {
  oogl::Parts p;
  std::string error;
  EXPECT_FALSE(oogl::read_file("/nonexistent/x.off", &p, &error));
  EXPECT_NE(error.find("/nonexistent/x.off: cannot open: "), std::string::npos) << error;
}

TEST(oogl_read_text, malformed_files_give_file_line_and_reason) {
  const std::pair<std::string, std::string> cases[] = {
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "t.off:6: face 0: vertex index 5 out of range 0..2"},
      {"OFF\n1000000000 1 0\n0 0 0\n", "t.off:2: vertex count 1000000000 cannot fit"},
      {"4MESH\n100000 100000\n0 0 0 0\n", "t.off:2: mesh grid 100000 x 100000 is too large"},
      {"4MESH\n1000 1000\n0 0 0 0\n", "t.off:2: mesh vertex count 1000000 cannot fit in the 9 bytes left"},
      {"VECT\n1 3 0\n2\n0\n0 0 0 1 1 1\n", "t.off:2: polyline sizes add up to 2, the header says 3"},
      {"VECT\n2 4 0\n2 2\n0 0\n0 0 0 1 1 1 2 2 2\n", "t.off:5: unexpected end of file"},
      {"\n\nFOO 1 2\n", "t.off:3: unknown OOGL keyword 'FOO'"},
      {"\x1f\x8b\x08\x08 gzip", "t.off:1: not an OOGL text file (binary data; compressed?)"},
      {"{ OFF\n3 1 0\n0 0 0 1 0 0 0 1 0\n3 0 1 2\n", "t.off:1: missing '}' for the '{' opened here"},
      {std::string("OFF BINARY\n\0\0\0\3", 15), "t.off:1: vertex count 3 cannot fit in the 0 bytes left"},
      {std::string("OFF BINARY\n\0\0\0\1\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0", 31),
       "t.off:1: binary data ends before vertex data"},
      {"nOFF 5\n1 0 0\n1 2 3 4 5\n", "t.off:1: vertices with 5 components are not supported"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 x\n3 0 1 2\n", "t.off:5: vertex 2: expected a number, got 'x'"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 1 1 1 1 1 1 1 1 1\n", "t.off:6: face 0: more than 8 colour values"},
      {"", "t.off:1: no geometry in the file"},
      {"# only a comment\n", "t.off:1: no geometry in the file"},
      {"LIST { : handle }\n", "t.off:1: named handle reference skipped; nothing else to read"},
  };
  for (const auto& [text, msg] : cases) {
    oogl::Parts p;
    std::string error;
    EXPECT_FALSE(oogl::read_text(text, "t.off", &p, &error)) << msg;
    EXPECT_NE(error.find(msg), std::string::npos) << "got: " << error << "\nwanted: " << msg;
  }
}

TEST(oogl_read_file, a_dropped_coordinate_is_reported_on_its_own_line) {
  SB_NEED_GEOMVIEW();
  // trapezoid.4d.off line 7 loses its w: the message names line 7, not where the shifted
  // read gave up.
  std::string text = slurp(geomview_dir() + "/trapezoid.4d.off");
  size_t at = 0;
  for (int line = 1; line < 7; ++line) at = text.find('\n', at) + 1;
  const size_t end = text.find('\n', at);
  std::string row = text.substr(at, end - at);
  row = row.substr(0, row.find_last_not_of(" \t") + 1);
  row = row.substr(0, row.find_last_of(" \t"));  // drop the last number
  text = text.substr(0, at) + row + text.substr(end);
  const std::string path = write_text(temp_dir() / "trapezoid.4d.off", text);
  oogl::Parts p;
  std::string error;
  EXPECT_FALSE(oogl::read_file(path, &p, &error));
  EXPECT_NE(error.find("trapezoid.4d.off:7: expected 4 coordinates, got 3"), std::string::npos) << error;
}

TEST(oogl_read_text, prefixes_colours_normals_and_texture_are_read_in_order) {
  const std::string text =
      "STCNOFF\n3 1 0\n"
      "0 0 0  0 0 1  1 0 0 1  0.25 0.5\n"
      "1 0 0  0 0 1  0 1 0 1  1 0\n"
      "0 1 0  0 0 1  0 0 1 0.5  0 1\n"
      "3 0 1 2  1 0 0\n";
  oogl::Parts p;
  std::string error;
  ASSERT_TRUE(oogl::read_text(text, "t.off", &p, &error)) << error;
  const auto& s = p.surfaces.at(0);
  EXPECT_EQ(s.positions, (std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
  EXPECT_EQ(s.normals.size(), 9u);
  EXPECT_EQ(s.colors, (std::vector<float>{1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0.5f}));
  EXPECT_EQ(s.texcoords, (std::vector<double>{0.25, 0.5, 1, 0, 0, 1}));
  // nOFF with Ndim 4 and MeshView's postfix object colour.
  ASSERT_TRUE(oogl::read_text("nOFFC\n1 1 1 1\n4\n2 1 0\n1 2 3 4\n5 6 7 8\n2 0 1\n", "n.off", &p, &error)) << error;
  EXPECT_EQ(p.surfaces.at(0).dim, 4u);
  EXPECT_EQ(p.surfaces.at(0).positions, (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_TRUE(p.surfaces.at(0).triangles.empty());  // an edge, not a face
  // A pentagon fans into 3 triangles and keeps its polygon.
  ASSERT_TRUE(oogl::read_text("{ = OFF 5 1 0 0 0 0 1 0 0 2 1 0 1 2 0 0 1 0\n5 0 1 2 3 4}", "p.off", &p, &error))
      << error;
  EXPECT_EQ(p.surfaces.at(0).triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  EXPECT_EQ(p.surfaces.at(0).polygon_sizes, (std::vector<uint32_t>{5}));
}

TEST(oogl_read_text, mesh_prefixes_z_wrap_and_closed_vect) {
  oogl::Parts p;
  std::string error;
  ASSERT_TRUE(oogl::read_text("ZuvMESH 3 2\n1 2 3\n4 5 6\n", "z.mesh", &p, &error)) << error;
  const auto& s = p.surfaces.at(0);
  EXPECT_EQ(s.positions, (std::vector<double>{0, 0, 1, 1, 0, 2, 2, 0, 3, 0, 1, 4, 1, 1, 5, 2, 1, 6}));
  EXPECT_TRUE(s.wrap_u);
  EXPECT_TRUE(s.wrap_v);
  EXPECT_EQ(s.triangles.size() / 3, 3u * 1u * 2u);  // v wraps only with more than 2 rows
  ASSERT_TRUE(oogl::read_text("4VECT 2 5 1\n-3 2\n1 0\n0 0 0 0 1 0 0 0 0 1 0 0\n0 0 1 1 0 0 0 2\n1 0 0 1\n",
                              "c.vect", &p, &error))
      << error;
  ASSERT_EQ(p.curves.size(), 2u);
  EXPECT_TRUE(p.curves[0].closed);
  EXPECT_FALSE(p.curves[1].closed);
  EXPECT_EQ(p.curves[0].point_count(), 3u);
  EXPECT_EQ(p.curves[1].positions, (std::vector<double>{0, 0, 1, 1, 0, 0, 0, 2}));
  EXPECT_EQ(p.curves[0].colors, (std::vector<float>{1, 0, 0, 1}));
}

std::string be32(uint32_t v) {
  return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}
std::string bef(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return be32(u);
}

TEST(oogl_read_text, binary_off_and_mesh_mix_with_ascii_in_a_list) {
  std::string t = "LIST\n{ = 4OFF BINARY # comment\n";
  t += be32(3) + be32(1) + be32(0);
  for (float f : {0.f, 0.f, 0.f, 1.f, 1.5f, 0.f, 0.f, 2.f, 0.f, 2.25f, 0.f, 3.f}) t += bef(f);
  t += be32(3) + be32(0) + be32(1) + be32(2) + be32(4) + bef(1) + bef(0) + bef(0) + bef(1);
  t += "}\n{ MESH BINARY\n" + be32(2) + be32(2);
  for (int i = 0; i < 12; ++i) t += bef(float(i));
  t += "}\n{ VECT 1 2 0 2 0 0 0 0 1 1 1 }\n";
  oogl::Parts p;
  std::string error;
  ASSERT_TRUE(oogl::read_text(t, "b.list", &p, &error)) << error;
  ASSERT_EQ(p.surfaces.size(), 2u);
  EXPECT_EQ(p.surfaces[0].dim, 4u);
  EXPECT_EQ(p.surfaces[0].positions, (std::vector<double>{0, 0, 0, 1, 1.5, 0, 0, 2, 0, 2.25, 0, 3}));
  EXPECT_EQ(p.surfaces[0].triangles, (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(p.surfaces[1].vertex_count(), 4u);
  EXPECT_EQ(p.surfaces[1].positions.back(), 11.0);
  EXPECT_EQ(p.curves.size(), 1u);
}

TEST(oogl_read_file, includes_resolve_beside_the_includer_and_cycles_are_refused) {
  const fs::path d = temp_dir();
  fs::create_directories(d / "sub");
  write_text(d / "sub" / "tri.off", "OFF 3 1 0  0 0 0 1 0 0 0 1 0  3 0 1 2\n");
  const std::string top = write_text(d / "top.list", "LIST\n< sub/tri.off\n{ < sub/tri.off }\n");
  oogl::Parts p;
  std::string error;
  ASSERT_TRUE(oogl::read_file(top, &p, &error)) << error;
  EXPECT_EQ(p.surfaces.size(), 2u);
  const std::string loop = write_text(d / "loop.list", "LIST\n< loop.list\n");
  EXPECT_FALSE(oogl::read_file(loop, &p, &error));
  EXPECT_NE(error.find("loop.list:2: include cycle"), std::string::npos) << error;
  const std::string missing = write_text(d / "missing.list", "LIST\n\n< nothere.off\n");
  EXPECT_FALSE(oogl::read_file(missing, &p, &error));
  EXPECT_NE(error.find("missing.list:3: cannot open included file 'nothere.off'"), std::string::npos) << error;
}

TEST(oogl_read_text, random_corruptions_never_crash_and_always_name_a_line) {
  // The fuzz target does this at scale; here a fixed seed keeps it in every test run.
  const std::string seeds[] = {
      "4OFF\n4 2 0\n0 0 0 0\n1 0 0 1\n0 1 0 2\n0 0 1 3\n3 0 1 2\n3 0 2 3 1 0 0\n",
      "CuvMESH\n2 2\n0 0 0 1 0 0 1  1 0 0 0 1 0 1\n0 1 0 0 0 1 1  1 1 0 1 1 1 1\n",
      "LIST { VECT 2 3 1 -2 1 1 0 0 0 0 1 1 1 2 2 2 1 0 0 1 } { appearance { +edge } QUAD 0 0 0 1 0 0 1 1 0 0 1 0 }\n",
      "SKEL 3 2 0 0 0 1 1 1 2 2 2 2 0 1 3 0 1 2 1 0 0\n",
  };
  std::mt19937 rng(12345);
  const char alphabet[] = " \n\t0123456789-.e#{}<=:@OFFMESHVECTLIST4nCNUZuv";
  for (const std::string& seed : seeds) {
    for (int iter = 0; iter < 1500; ++iter) {
      std::string t = seed;
      const int edits = 1 + int(rng() % 4);
      for (int e = 0; e < edits && !t.empty(); ++e) {
        const size_t at = rng() % t.size();
        switch (rng() % 3) {
          case 0: t[at] = alphabet[rng() % (sizeof alphabet - 1)]; break;
          case 1: t.erase(at, 1 + rng() % 3); break;
          default: t.insert(at, 1, alphabet[rng() % (sizeof alphabet - 1)]); break;
        }
      }
      oogl::Parts p;
      std::string error;
      oogl::ReadOptions opt;
      opt.follow_includes = false;
      if (!oogl::read_text(t, "fz.off", &p, &error, opt)) {
        ASSERT_TRUE(names_file_and_line(error, "fz.off")) << error << "\n--- input:\n" << t;
      }
    }
  }
}

}  // namespace
}  // namespace sb::test
