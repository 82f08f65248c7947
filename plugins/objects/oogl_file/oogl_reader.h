// Geomview OOGL reader (OFF, MESH, VECT, QUAD, SKEL, LIST, includes), standard library only,
// so the oogl_file plugin, the host and the tests can all link it. Formats: docs/OOGL.md.
//
// A `4` prefix is read as Euclidean R^4 (x y z w), as Geomview's ND mode and MeshView do,
// not as Geomview's homogeneous 3D coordinates.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sb::oogl {

// One polygonal surface (OFF, MESH, QUAD). Arrays are row-major.
struct Surface {
  std::string name;                     // "<file stem>" or "<file stem> 2" ...
  std::string source;                   // "FILE:LINE" of its keyword
  uint32_t dim = 3;                     // 3 or 4 components per position
  std::vector<double> positions;        // #V by dim
  std::vector<double> normals;          // #V by 3, or empty
  std::vector<float> colors;            // #V by 4 RGBA in 0..1, or empty
  std::vector<double> texcoords;        // #V by 2 (s, t), or empty
  std::vector<uint32_t> polygon_sizes;  // #P: the file's polygons (OFF faces, MESH quads)
  std::vector<uint32_t> polygon_indices;  // sum of polygon_sizes
  std::vector<uint32_t> triangles;      // #T by 3: polygons fan-triangulated, degenerate ones dropped
  uint32_t grid_u = 0, grid_v = 0;      // MESH grid size (u fastest), 0 otherwise
  bool wrap_u = false, wrap_v = false;  // MESH `u` / `v` prefixes
  size_t vertex_count() const { return dim ? positions.size() / dim : 0; }
};

// One polyline (a VECT or SKEL polyline).
struct Curve {
  std::string name;
  std::string source;
  uint32_t dim = 3;
  std::vector<double> positions;  // #P by dim
  std::vector<float> colors;      // #P by 4, 4 (one colour), or empty
  bool closed = false;            // VECT: negative vertex count
  size_t point_count() const { return dim ? positions.size() / dim : 0; }
};

struct Parts {
  std::vector<Surface> surfaces;
  std::vector<Curve> curves;
  std::vector<std::string> warnings;  // "FILE:LINE: what was skipped and why"
};

// Limits (docs/FORMATS.md) hold for one file with everything it includes, so a file
// pasted into itself many times costs a message, not the memory.
struct ReadOptions {
  bool follow_includes = true;      // `< file` inside a LIST or block, relative to the includer
  uint32_t max_include_depth = 16;
  uint64_t max_file_bytes = uint64_t(256) << 20;  // 256 MiB, the file and its includes together
  uint64_t max_vertices = 2000000;   // surface vertices
  uint64_t max_faces = 2000000;      // polygons (OFF faces, MESH and QUAD quads)
  uint64_t max_triangles = 4000000;  // after fan triangulation
  uint64_t max_points = 2000000;     // curve points (VECT, SKEL)
};

// Reads an OOGL file (a regular file: no directory, FIFO or device). On failure returns
// false and sets *error to "FILE:LINE: reason" ("FILE: reason" when it cannot be read);
// *out is then unspecified. A file with nothing readable in it (only INST, BEZ, ...) fails.
bool read_file(const std::string& path, Parts* out, std::string* error, const ReadOptions& options = {});

// Same for text already in memory; `name` is used in messages and for `.off` suffix guessing,
// and includes resolve against its directory.
bool read_text(std::string_view text, const std::string& name, Parts* out, std::string* error,
               const ReadOptions& options = {});

}  // namespace sb::oogl
