// Writers for the formats in export.h. Doubles go out in shortest round-trip form
// (std::to_chars), so a reader using correctly rounded parsing gets the same bits back.
#include "export/export.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "export/atomic_file.h"

namespace sb::core {

namespace {

void put(std::string* out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out->append(buf, r.ptr);
}

void put_point(std::string* out, const double* p, int n) {
  for (int i = 0; i < n; ++i) {
    if (i) *out += ' ';
    put(out, p[i]);
  }
  *out += '\n';
}

bool fail(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

bool all_finite(const std::vector<glm::dvec4>& ps) {
  for (const auto& p : ps)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(p.w)) return false;
  return true;
}

bool is_3d(const Surface& s) {
  if (s.source_dim != 3) return false;
  for (const auto& p : s.positions)
    if (p.w != 0.0) return false;
  return true;
}

std::string label(const std::string& name) { return name.empty() ? "unnamed" : name; }

}  // namespace

std::string format_4off(const Surface& s) {
  const bool three = is_3d(s);
  std::string out = three ? "OFF\n" : "4OFF\n";
  out += "# " + label(s.name) + ", written by Shadowbench\n";
  out += std::to_string(s.positions.size()) + " " + std::to_string(s.triangles.size()) + " 0\n";
  for (const auto& p : s.positions) {
    const double v[4] = {p.x, p.y, p.z, p.w};
    put_point(&out, v, three ? 3 : 4);
  }
  for (const auto& t : s.triangles)
    out += "3 " + std::to_string(t.x) + " " + std::to_string(t.y) + " " + std::to_string(t.z) + "\n";
  return out;
}

bool write_4off(const Surface& s, const std::string& path, std::string* error) {
  if (!all_finite(s.positions)) return fail(error, "surface '" + label(s.name) + "' has non-finite vertices");
  for (const auto& t : s.triangles)
    if (t.x >= s.positions.size() || t.y >= s.positions.size() || t.z >= s.positions.size())
      return fail(error, "surface '" + label(s.name) + "' has a triangle index out of range");
  return write_file_atomic(path, format_4off(s), error);
}

std::string format_4mesh(const Surface& s) {
  if (s.grid_u == 0 || s.grid_v == 0 || uint64_t(s.grid_u) * s.grid_v != s.positions.size()) return {};
  std::string out = std::string("4") + (s.wrap_u ? "u" : "") + (s.wrap_v ? "v" : "") + "MESH\n";
  out += "# " + label(s.name) + ", written by Shadowbench\n";
  out += std::to_string(s.grid_u) + " " + std::to_string(s.grid_v) + "\n";
  for (const auto& p : s.positions) {
    const double v[4] = {p.x, p.y, p.z, p.w};
    put_point(&out, v, 4);
  }
  return out;
}

bool write_4mesh(const Surface& s, const std::string& path, std::string* error) {
  if (s.grid_u == 0 || s.grid_v == 0)
    return fail(error, "surface '" + label(s.name) +
                           "' is not a (u,v) grid, so it has no MESH form; export it as 4OFF instead");
  if (uint64_t(s.grid_u) * s.grid_v != s.positions.size())
    return fail(error, "surface '" + label(s.name) + "' claims a " + std::to_string(s.grid_u) + " x " +
                           std::to_string(s.grid_v) + " grid but has " + std::to_string(s.positions.size()) +
                           " vertices; export it as 4OFF instead");
  if (!all_finite(s.positions)) return fail(error, "surface '" + label(s.name) + "' has non-finite vertices");
  return write_file_atomic(path, format_4mesh(s), error);
}

bool write_obj_shadow(const Geometry& g, const View4& view, const std::string& path, std::string* error) {
  if (g.surfaces.empty() && g.curves.empty()) return fail(error, "nothing to export: the geometry is empty");
  std::string out = "# Shadowbench: 3D shadow of a 4D scene (orthographic or perspective, as viewed)\n";
  size_t base = 1;  // OBJ indices are 1-based and global
  for (const auto& s : g.surfaces) {
    out += "o " + label(s.name) + "\n";
    for (const auto& p : s.positions) {
      const glm::dvec3 q = project(view, p).position;
      out += "v ";
      const double v[3] = {q.x, q.y, q.z};
      put_point(&out, v, 3);
    }
    for (const auto& t : s.triangles)
      out += "f " + std::to_string(base + t.x) + " " + std::to_string(base + t.y) + " " + std::to_string(base + t.z) + "\n";
    base += s.positions.size();
  }
  for (const auto& c : g.curves) {
    out += "o " + label(c.name) + "\n";
    for (const auto& p : c.positions) {
      const glm::dvec3 q = project(view, p).position;
      out += "v ";
      const double v[3] = {q.x, q.y, q.z};
      put_point(&out, v, 3);
    }
    if (c.positions.size() >= 2) {
      out += "l";
      for (size_t i = 0; i < c.positions.size(); ++i) out += ' ', out += std::to_string(base + i);
      if (c.closed) out += ' ', out += std::to_string(base);
      out += "\n";
    }
    base += c.positions.size();
  }
  return write_file_atomic(path, out, error);
}

bool write_stl_shadow(const Geometry& g, const View4& view, const std::string& path, std::string* error,
                      StlEncoding encoding) {
  const size_t n = g.triangle_count();
  if (n == 0) return fail(error, "nothing to export as STL: the geometry has no triangles (curves cannot be printed as STL)");
  if (n > UINT32_MAX) return fail(error, "too many triangles for STL");
  std::string out;
  const bool bin = encoding == StlEncoding::Binary;
  if (bin) {
    out.assign(80, '\0');
    const char head[] = "Shadowbench 3D shadow";
    std::memcpy(out.data(), head, sizeof head - 1);
    const uint32_t count = uint32_t(n);
    for (int i = 0; i < 4; ++i) out += char((count >> (8 * i)) & 0xff);  // little-endian
    out.reserve(84 + n * 50);
  } else {
    out = "solid shadowbench\n";
  }
  auto f32 = [&](double v) {
    const float f = float(v);
    uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int i = 0; i < 4; ++i) out += char((u >> (8 * i)) & 0xff);
  };
  for (const auto& s : g.surfaces) {
    std::vector<glm::dvec3> q(s.positions.size());
    for (size_t i = 0; i < q.size(); ++i) q[i] = project(view, s.positions[i]).position;
    for (const auto& t : s.triangles) {
      if (t.x >= q.size() || t.y >= q.size() || t.z >= q.size())
        return fail(error, "surface '" + label(s.name) + "' has a triangle index out of range");
      const glm::dvec3 a = q[t.x], b = q[t.y], c = q[t.z];
      glm::dvec3 nrm = glm::cross(b - a, c - a);
      const double len = glm::length(nrm);
      nrm = len > 0 ? nrm / len : glm::dvec3(0.0);  // degenerate shadow triangle: zero normal
      if (bin) {
        for (const glm::dvec3& v : {nrm, a, b, c}) f32(v.x), f32(v.y), f32(v.z);
        out += '\0';
        out += '\0';
      } else {
        auto vec = [&](const glm::dvec3& v) {
          const double d[3] = {v.x, v.y, v.z};
          put_point(&out, d, 3);
        };
        out += "facet normal ";
        vec(nrm);
        out += "outer loop\n";
        for (const glm::dvec3& v : {a, b, c}) out += "vertex ", vec(v);
        out += "endloop\nendfacet\n";
      }
    }
  }
  if (!bin) out += "endsolid shadowbench\n";
  return write_file_atomic(path, out, error);
}

namespace {
bool knot_text(const std::vector<const Curve*>& curves, const View4* view, std::string* out, std::string* error) {
  if (curves.empty()) return fail(error, "no curves to export");
  bool first = true;
  for (const Curve* c : curves) {
    if (!c || c->positions.empty()) continue;
    if (!first) *out += '\n';  // a blank line separates components
    first = false;
    size_t n = c->positions.size();
    if (c->closed && n > 1 && c->positions.front() == c->positions.back()) --n;
    for (size_t i = 0; i < n; ++i) {
      const glm::dvec4& p = c->positions[i];
      glm::dvec3 q(p);
      if (view) {
        q = project(*view, p).position;
      } else if (p.w != 0.0) {
        return fail(error, "curve '" + label(c->name) +
                               "' leaves R^3 (w != 0): knot text is 3D, export its shadow under a view instead");
      }
      const double d[3] = {q.x, q.y, q.z};
      put_point(out, d, 3);
    }
  }
  if (first) return fail(error, "no curves to export: all are empty");
  return true;
}
}  // namespace

bool write_knot_txt(const std::vector<const Curve*>& curves, const std::string& path, std::string* error) {
  std::string out;
  return knot_text(curves, nullptr, &out, error) && write_file_atomic(path, out, error);
}

bool write_knot_txt(const std::vector<const Curve*>& curves, const View4& view, const std::string& path,
                    std::string* error) {
  std::string out;
  return knot_text(curves, &view, &out, error) && write_file_atomic(path, out, error);
}

}  // namespace sb::core
