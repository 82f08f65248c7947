// Geomview OOGL reader. Index:
//   [SECTION] Lexer      tokens with line numbers, comments, braces, big-endian binary reads
//   [SECTION] Keywords   prefix letters of OFF / MESH / VECT / QUAD / SKEL
//   [SECTION] Parser     objects, blocks, LIST, includes, skipped kinds
//   [SECTION] Formats    OFF, MESH, VECT, QUAD, SKEL
//   [SECTION] Entry      read_text, read_file
// Every count in a header is checked against the bytes left in the file before anything is
// allocated for it, so a lying header costs an error message, not memory.
#include "oogl_reader.h"

#include "read_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace sb::oogl {
namespace {

// [SECTION] Lexer ---------------------------------------------------------------------

struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Token {
  std::string_view text;
  uint32_t line = 0;
};

// Quotes a token for a message: printable ASCII only, at most 32 characters.
std::string show(std::string_view t) {
  std::string s;
  for (char c : t.substr(0, 32)) s += (c >= 32 && c < 127) ? c : '?';
  if (t.size() > 32) s += "...";
  return "'" + s + "'";
}

bool parse_double(std::string_view t, double* out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), *out);
  return r.ec == std::errc() && r.ptr == t.data() + t.size() && std::isfinite(*out);
}

bool parse_int(std::string_view t, int64_t* out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), *out);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

class Lexer {
 public:
  explicit Lexer(std::string_view s) : s_(s) {}

  struct State {
    size_t pos;
    uint32_t line;
  };
  State save() const { return {pos_, line_}; }
  void restore(State st) { pos_ = st.pos, line_ = st.line; }
  uint32_t line() const { return line_; }
  size_t remaining() const { return s_.size() - pos_; }

  bool next(Token* t) {
    skip_space();
    if (pos_ >= s_.size()) return false;
    const size_t start = pos_;
    t->line = line_;
    const char c = s_[pos_];
    if (c == '{' || c == '}' || c == '<' || c == '=' || c == ':' || c == '@') {
      ++pos_;
    } else {
      while (pos_ < s_.size() && !is_space(s_[pos_]) && s_[pos_] != '#' && s_[pos_] != '{' && s_[pos_] != '}')
        ++pos_;
    }
    t->text = s_.substr(start, pos_ - start);
    return true;
  }
  bool peek(Token* t) {
    const State st = save();
    const bool ok = next(t);
    restore(st);
    return ok;
  }

  // Binary data starts after the first newline following BINARY (a comment may intervene).
  void begin_binary() {
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
    if (pos_ < s_.size()) ++pos_, ++line_;
  }
  bool read_be32(uint32_t* v) {
    if (remaining() < 4) return false;
    const auto* b = reinterpret_cast<const unsigned char*>(s_.data() + pos_);
    *v = uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | uint32_t(b[3]);
    pos_ += 4;
    return true;
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || c == '\0'; }
  void skip_space() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == '\n') {
        ++line_, ++pos_;
      } else if (is_space(c)) {
        ++pos_;
      } else if (c == '#') {
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  std::string_view s_;
  size_t pos_ = 0;
  uint32_t line_ = 1;
};

// [SECTION] Keywords ------------------------------------------------------------------

enum class Kind { Off, Mesh, Vect, Quad, Skel };

struct Keyword {
  Kind kind{};
  bool st = false, normals = false, z_only = false, four = false, three = false, ndim = false;
  bool tex3 = false, wrap_u = false, wrap_v = false;
  int vertex_colors = 0, face_colors = 0, object_colors = 0;
};

// Prefix letters are accepted in any order (Geomview's own files have NUMESH), each at most
// once, C and D at most twice (MeshView's front and back colours).
bool decode_keyword(std::string_view w, Keyword* k) {
  static const std::pair<const char*, Kind> bases[] = {{"OFF", Kind::Off}, {"MESH", Kind::Mesh},
                                                      {"VECT", Kind::Vect}, {"QUAD", Kind::Quad},
                                                      {"POLY", Kind::Quad}, {"SKEL", Kind::Skel}};
  for (const auto& [base, kind] : bases) {
    const size_t p = w.rfind(base);
    if (p == std::string_view::npos) continue;
    std::string_view post = w.substr(p + std::strlen(base)), pre = w.substr(0, p);
    Keyword r;
    r.kind = kind;
    if (post == "C" || post == "CC") {
      if (kind != Kind::Off && kind != Kind::Mesh) return false;
      r.object_colors = int(post.size());
    } else if (!post.empty()) {
      return false;
    }
    std::string allowed;
    switch (kind) {
      case Kind::Off: allowed = "SCDN34n"; break;
      case Kind::Mesh: allowed = "UCNZ34uvn"; break;
      case Kind::Vect: allowed = "4n"; break;
      case Kind::Quad: allowed = "CN4"; break;
      case Kind::Skel: allowed = "4n"; break;
    }
    int seen[128] = {};
    for (size_t i = 0; i < pre.size(); ++i) {
      const char c = pre[i];
      if (uint8_t(c) >= 128 || allowed.find(c) == std::string::npos) return false;
      if (c == 'S') {  // OFF's two-letter ST
        if (i + 1 >= pre.size() || pre[i + 1] != 'T') return false;
        ++i;
      }
      if (++seen[int(c)] > ((c == 'C' || c == 'D') ? 2 : 1)) return false;
    }
    r.st = seen[int('S')];
    r.vertex_colors = seen[int('C')];
    r.face_colors = seen[int('D')];
    r.normals = seen[int('N')];
    r.three = seen[int('3')];
    r.four = seen[int('4')];
    r.ndim = seen[int('n')];
    r.z_only = seen[int('Z')];
    r.tex3 = seen[int('U')];
    r.wrap_u = seen[int('u')];
    r.wrap_v = seen[int('v')];
    if (r.three && r.four) return false;
    if (r.z_only && (r.four || r.three || r.ndim)) return false;
    *k = r;
    return true;
  }
  return false;
}

bool is_skipped_kind(std::string_view w) {
  static const char* names[] = {"INST", "TLIST", "GROUP", "DISCGRP", "BBP", "STBBP", "SPHERE", "STSPHERE",
                                "COMMENT", "NDMESH", "TRANSFORM", "NTRANSFORM"};
  for (const char* n : names)
    if (w == n) return true;
  const size_t b = w.find("BEZ");  // [C]BEZuvn[_ST]
  return b == 0 || (b == 1 && w[0] == 'C');
}

// [SECTION] Parser --------------------------------------------------------------------

struct Shared {
  const ReadOptions* options;
  Parts* out;
  std::vector<std::string> include_stack;  // canonical paths being read
  uint32_t files_read = 0;
  // What the file and its includes have used of the limits in ReadOptions.
  uint64_t bytes = 0, vertices = 0, faces = 0, triangles = 0, points = 0;
};

class Parser {
 public:
  Parser(std::string_view text, std::string file, Shared* shared)
      : lex_(text), file_(std::move(file)), sh_(shared) {}

  void run() {
    Token t;
    bool first = true;
    while (lex_.peek(&t)) {
      if (t.text == "}") {  // Geomview shrugs these off (sph12.mesh ends with one)
        lex_.next(&t);
        warn(t.line, "unmatched '}' ignored");
        continue;
      }
      int64_t dummy;
      if (first && parse_int(t.text, &dummy) && has_off_suffix()) {
        // Geomview: the OFF keyword is optional, the suffix says what the file is.
        parse_off(Keyword{}, t.line, false);
      } else {
        parse_object(0);
      }
      first = false;
    }
  }

 private:
  [[noreturn]] void fail(uint32_t line, const std::string& why) const {
    throw ParseError(file_ + ":" + std::to_string(line) + ": " + why);
  }
  void warn(uint32_t line, const std::string& what) {
    sh_->out->warnings.push_back(file_ + ":" + std::to_string(line) + ": " + what);
  }
  std::string where(uint32_t line) const { return file_ + ":" + std::to_string(line); }

  bool has_off_suffix() const {
    const std::string ext = std::filesystem::path(file_).extension().string();
    return ext == ".off" || ext == ".4off" || ext == ".3off";
  }

  Token need(const std::string& what) {
    Token t;
    if (!lex_.next(&t)) fail(lex_.line(), "unexpected end of file, expected " + what);
    return t;
  }
  double number(const std::string& what) {
    const Token t = need(what);
    double v;
    if (!parse_double(t.text, &v)) fail(t.line, "expected " + what + ", got " + show(t.text));
    return v;
  }
  // A count, checked against the bytes left: each item needs at least bytes_each bytes.
  uint64_t count(const std::string& what, uint64_t bytes_each, uint32_t* line = nullptr) {
    const Token t = need(what);
    int64_t v;
    if (!parse_int(t.text, &v)) fail(t.line, "expected " + what + " (an integer), got " + show(t.text));
    if (v < 0) fail(t.line, what + " is negative (" + std::to_string(v) + ")");
    check_fits(uint64_t(v), bytes_each, t.line, what);
    if (line) *line = t.line;
    return uint64_t(v);
  }
  void check_fits(uint64_t n, uint64_t bytes_each, uint32_t line, const std::string& what) {
    if (bytes_each && n > lex_.remaining() / bytes_each)
      fail(line, what + " " + std::to_string(n) + " cannot fit in the " + std::to_string(lex_.remaining()) +
                     " bytes left in the file");
  }
  // Counts n more elements against a per-file limit (ReadOptions) before they are read.
  void charge(uint64_t* used, uint64_t n, uint64_t limit, uint32_t line, const char* what) {
    if (n > limit - *used)
      fail(line, "more than " + std::to_string(limit) + " " + what +
                     " in the file with its includes (the limit for one OOGL file)");
    *used += n;
  }
  void charge_vertices(uint64_t n, uint32_t line) { charge(&sh_->vertices, n, sh_->options->max_vertices, line, "vertices"); }
  void charge_faces(uint64_t n, uint32_t line) { charge(&sh_->faces, n, sh_->options->max_faces, line, "faces"); }
  void charge_triangles(uint64_t n, uint32_t line) {
    charge(&sh_->triangles, n, sh_->options->max_triangles, line, "triangles");
  }
  void charge_points(uint64_t n, uint32_t line) { charge(&sh_->points, n, sh_->options->max_points, line, "curve points"); }

  bool binary_follows() {
    Token t;
    const auto st = lex_.save();
    if (lex_.next(&t) && t.text == "BINARY") {
      lex_.begin_binary();
      return true;
    }
    lex_.restore(st);
    return false;
  }
  uint32_t bin_u32(uint32_t line, const char* what) {
    uint32_t v;
    if (!lex_.read_be32(&v)) fail(line, std::string("binary data ends before ") + what);
    return v;
  }
  int64_t bin_int(uint32_t line, const char* what) { return int32_t(bin_u32(line, what)); }
  double bin_float(uint32_t line, const char* what) {
    const uint32_t u = bin_u32(line, what);
    float f;
    std::memcpy(&f, &u, 4);
    if (!std::isfinite(f)) fail(line, std::string("non-finite float in binary ") + what);
    return f;
  }
  uint64_t bin_count(uint32_t line, const char* what, uint64_t bytes_each) {
    const int64_t v = bin_int(line, what);
    if (v < 0) fail(line, std::string(what) + " is negative in binary data");
    check_fits(uint64_t(v), bytes_each, line, what);
    return uint64_t(v);
  }

  // Skips to the '}' closing the current block (not consumed), or to end of file.
  void skip_rest(int depth) {
    Token t;
    int level = 0;
    while (lex_.peek(&t)) {
      if (t.text == "}" && level == 0 && depth > 0) return;
      lex_.next(&t);
      if (t.text == "{") ++level;
      if (t.text == "}") --level;
    }
  }
  void skip_balanced(uint32_t line, const char* what) {
    Token t = need(std::string("'{' after ") + what);
    if (t.text != "{") fail(t.line, std::string("expected '{' after ") + what + ", got " + show(t.text));
    int level = 1;
    while (level > 0) {
      if (!lex_.next(&t)) fail(line, std::string("end of file inside ") + what + " block opened here");
      if (t.text == "{") ++level;
      if (t.text == "}") --level;
    }
  }

  void parse_object(int depth) {
    if (depth > 64) fail(lex_.line(), "blocks nested more than 64 deep");
    Token t = need("an OOGL object");
    Keyword k;
    if (t.text == "{") {
      const uint32_t open = t.line;
      for (;;) {
        Token u;
        if (!lex_.peek(&u)) fail(open, "missing '}' for the '{' opened here");
        if (u.text == "}") {
          lex_.next(&u);
          return;
        }
        if (u.text == "=") {  // "= object": the object inline
          lex_.next(&u);
          continue;
        }
        if (u.text == "@") {  // "@ name": a reference to an external handle
          lex_.next(&u);
          need("a handle name");
          warn(u.line, "handle reference skipped");
          continue;
        }
        if (u.text == ":") {  // ": name" references a named handle
          lex_.next(&u);
          need("a handle name");
          warn(u.line, "named handle reference skipped");
          continue;
        }
        if (u.text == "define") {  // "define name object": read the object itself
          lex_.next(&u);
          need("a handle name");
          continue;
        }
        parse_object(depth + 1);
      }
    } else if (t.text == "<") {
      include(need("a file name after '<'"));
    } else if (t.text == "appearance") {
      skip_balanced(t.line, "appearance");
    } else if (t.text == "LIST") {
      Token u;
      while (lex_.peek(&u) && u.text != "}") parse_object(depth + 1);
    } else if (is_skipped_kind(t.text)) {
      warn(t.line, std::string(t.text) + " skipped: this reader does not read " + std::string(t.text) +
                       " objects (instances, groups, patches, spheres)");
      skip_rest(depth);
    } else if (decode_keyword(t.text, &k)) {
      const bool binary = binary_follows();
      suspect_line_ = 0;
      try {
        switch (k.kind) {
          case Kind::Off: parse_off(k, t.line, binary); break;
          case Kind::Mesh: parse_mesh(k, t.line, binary); break;
          case Kind::Vect: parse_vect(k, t.line, binary); break;
          case Kind::Quad: parse_quad(k, t.line, binary); break;
          case Kind::Skel:
            if (binary) fail(t.line, "SKEL BINARY does not exist");
            parse_skel(k, t.line);
            break;
        }
      } catch (const ParseError&) {
        // A vertex line that broke the file's one-vertex-per-line layout is the likely
        // cause of a later failure: name it instead of where the shifted read gave up.
        if (suspect_line_) fail(suspect_line_, suspect_);
        throw;
      }
    } else {
      const bool binary_junk = std::any_of(t.text.begin(), t.text.end(), [](char c) { return uint8_t(c) < 32 || uint8_t(c) >= 127; });
      if (binary_junk) fail(t.line, "not an OOGL text file (binary data; compressed?)");
      fail(t.line, "unknown OOGL keyword " + show(t.text));
    }
  }

  void include(const Token& name) {
    namespace fs = std::filesystem;
    if (!sh_->options->follow_includes) {
      warn(name.line, "include of " + show(name.text) + " skipped (includes disabled)");
      return;
    }
    if (sh_->include_stack.size() > sh_->options->max_include_depth)
      fail(name.line, "includes nested more than " + std::to_string(sh_->options->max_include_depth) + " deep");
    if (++sh_->files_read > 1024) fail(name.line, "more than 1024 included files");
    fs::path p(std::string(name.text));
    if (p.is_relative()) p = fs::path(file_).parent_path() / p;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) fail(name.line, "cannot open included file " + show(name.text));
    const std::string canon = fs::weakly_canonical(p, ec).string();
    if (std::find(sh_->include_stack.begin(), sh_->include_stack.end(), canon) != sh_->include_stack.end())
      fail(name.line, "include cycle: " + show(name.text) + " is already being read");
    std::string text, err;
    if (!files::read_text_file(p.string(), sh_->options->max_file_bytes - sh_->bytes,
                               "an OOGL file with its includes", &text, &err))
      fail(name.line, err);
    sh_->bytes += text.size();
    sh_->include_stack.push_back(canon);
    Parser(text, p.string(), sh_).run();
    sh_->include_stack.pop_back();
  }

 private:
  // [SECTION] Formats ------------------------------------------------------------------

  struct Layout {
    uint32_t comps = 3;      // position numbers read per vertex (1 with Z)
    uint32_t dim = 3;        // output dimension
    uint32_t normals = 0;    // 3 or 0
    uint32_t colors = 0;     // vertex colours (front, back): 0, 1 or 2
    uint32_t tex = 0;        // texture numbers: 0, 2 (ST) or 3 (U)
    bool z_only = false;
    uint32_t numbers() const { return comps + normals + 4 * colors + tex; }
    std::string describe() const {
      std::string s = std::to_string(comps) + (comps == 1 ? " coordinate" : " coordinates");
      if (numbers() == comps) return s;
      s = std::to_string(numbers()) + " numbers per vertex (" + s;
      if (normals) s += ", 3 normal";
      if (colors) s += ", " + std::to_string(4 * colors) + " colour";
      if (tex) s += ", " + std::to_string(tex) + " texture";
      return s + ")";
    }
  };

  // Reads ndim if present and works out the per-vertex layout.
  Layout layout_for(const Keyword& k, uint32_t line, bool binary) {
    Layout l;
    l.normals = k.normals ? 3 : 0;
    l.colors = uint32_t(k.vertex_colors);
    l.tex = k.st ? 2 : k.tex3 ? 3 : 0;
    l.z_only = k.z_only;
    if (k.four) l.comps = 4;
    if (k.ndim) {
      const int64_t n = binary ? bin_int(line, "dimension") : int64_t(count("the dimension Ndim", 0, &line));
      const int64_t comps = n + (k.four ? 1 : 0);  // 4nOFF: Ndim + 1 (read as Euclidean)
      if (n < 1 || comps > 4)
        fail(line, "vertices with " + std::to_string(comps) + " components are not supported (1 to 4)");
      l.comps = uint32_t(comps);
    }
    if (k.z_only) l.comps = 1;
    l.dim = l.comps == 4 ? 4 : 3;
    return l;
  }

  void object_colors(const Keyword& k, uint32_t line, bool binary) {
    for (int i = 0; i < 4 * k.object_colors; ++i) binary ? bin_float(line, "object colour") : number("an object colour");
  }

  // Reads n vertices into s. In ASCII, when the first two vertices each fill exactly one line
  // the file is taken to be one vertex per line: the first line that breaks the pattern is
  // remembered, and named if the object then fails to parse (a missing number shifts every
  // later read, so the failure itself shows up far from the cause).
  void read_vertices(Surface* s, uint64_t n, const Layout& l, bool binary, uint32_t line, uint32_t grid_u = 0) {
    s->dim = l.dim;
    s->positions.reserve(n * l.dim);
    if (l.normals) s->normals.reserve(n * 3);
    if (l.colors) s->colors.reserve(n * 4);
    if (l.tex) s->texcoords.reserve(n * 2);
    bool line_based = false, first_own_line = false;
    uint32_t prev_last_line = 0;
    double v[24];
    for (uint64_t i = 0; i < n; ++i) {
      const uint32_t m = l.numbers();
      if (binary) {
        for (uint32_t c = 0; c < m; ++c) v[c] = bin_float(line, "vertex data");
      } else {
        Token first;
        if (!lex_.peek(&first)) fail(lex_.line(), "unexpected end of file in vertex " + std::to_string(i));
        if (line_based && first.line == prev_last_line)
          suspect(prev_last_line, "expected " + l.describe() + ", got more");
        uint32_t last_line = first.line;
        for (uint32_t c = 0; c < m; ++c) {
          const Token t = need("vertex data");
          if (line_based && t.line != first.line) suspect(first.line, "expected " + l.describe() + ", got " + std::to_string(c));
          if (!parse_double(t.text, &v[c]))
            fail(t.line, "vertex " + std::to_string(i) + ": expected a number, got " + show(t.text));
          last_line = t.line;
        }
        Token nx;
        const bool own_line = last_line == first.line && first.line > prev_last_line &&
                              (!lex_.peek(&nx) || nx.line > last_line);
        if (i == 0) first_own_line = own_line;
        if (i == 1) line_based = first_own_line && own_line;
        prev_last_line = last_line;
      }
      uint32_t c = 0;
      if (l.z_only) {
        s->positions.insert(s->positions.end(), {double(i % grid_u), double(i / grid_u), v[c++]});
      } else {
        for (uint32_t d = 0; d < l.dim; ++d) s->positions.push_back(d < l.comps ? v[c + d] : 0.0);
        c += l.comps;
      }
      if (l.normals) s->normals.insert(s->normals.end(), v + c, v + c + 3), c += 3;
      if (l.colors) {  // front colour kept, back colour read past
        for (int q = 0; q < 4; ++q) s->colors.push_back(float(v[c + q]));
        c += 4 * l.colors;
      }
      if (l.tex) s->texcoords.insert(s->texcoords.end(), v + c, v + c + 2);
    }
  }

  static void fan(Surface* s, const uint32_t* idx, uint32_t n) {
    for (uint32_t j = 1; j + 1 < n; ++j) {
      const uint32_t a = idx[0], b = idx[j], c = idx[j + 1];
      if (a != b && b != c && a != c) s->triangles.insert(s->triangles.end(), {a, b, c});
    }
  }

  // The colour spec after a face or polyline runs to the end of its line (OOGL, OFF).
  void colorspec(uint32_t line, uint32_t max_numbers, const std::string& what) {
    Token t;
    uint32_t n = 0;
    double v;
    while (lex_.peek(&t) && t.line == line && parse_double(t.text, &v)) {
      lex_.next(&t);
      if (++n > max_numbers) fail(line, what + ": more than " + std::to_string(max_numbers) + " colour values");
    }
  }

  void parse_off(const Keyword& k, uint32_t line, bool binary) {
    Surface s;
    s.source = where(line);
    object_colors(k, line, binary);
    const Layout l = layout_for(k, line, binary);
    const uint64_t bytes_per_vertex = binary ? 4ull * l.numbers() : 2ull * l.numbers();
    uint64_t nv, nf;
    if (binary) {
      nv = bin_count(line, "vertex count", 4ull * l.numbers());
      nf = bin_count(line, "face count", 8);
      bin_int(line, "edge count");
    } else {
      nv = count("the vertex count", 0, &line);
      nf = count("the face count", 0);
      count("the edge count", 0);
      // Caps after all three counts: the vertices alone must fit in what is left.
      check_fits(nv, bytes_per_vertex, line, "vertex count");
      check_fits(nf, 4, line, "face count");
    }
    charge_vertices(nv, line);
    charge_faces(nf, line);
    read_vertices(&s, nv, l, binary, line);
    s.polygon_sizes.reserve(nf);
    std::vector<uint32_t> idx;
    for (uint64_t f = 0; f < nf; ++f) {
      uint64_t n;
      uint32_t fl = line;
      const std::string what = "face " + std::to_string(f);
      if (binary) {
        n = bin_count(line, "face size", 4);
      } else {
        n = count(what + " size", 2, &fl);
      }
      if (n == 0) fail(fl, what + " has no vertices");
      idx.clear();
      for (uint64_t j = 0; j < n; ++j) {
        int64_t v;
        uint32_t il = fl;
        if (binary) {
          v = bin_int(line, "face index");
        } else {
          const Token t = need("a vertex index");
          il = t.line;
          if (!parse_int(t.text, &v)) fail(t.line, what + ": expected a vertex index, got " + show(t.text));
        }
        if (v < 0 || uint64_t(v) >= nv)
          fail(il, what + ": vertex index " + std::to_string(v) + " out of range 0.." + std::to_string(int64_t(nv) - 1));
        idx.push_back(uint32_t(v));
        fl = il;
      }
      if (binary) {
        const uint64_t nc = bin_count(line, "face colour count", 4);
        if (nc > 4) fail(line, what + ": " + std::to_string(nc) + " colour components (at most 4)");
        for (uint64_t c = 0; c < nc; ++c) bin_float(line, "face colour");
      } else {
        colorspec(fl, 8, what);
      }
      if (n >= 3) charge_triangles(n - 2, fl);
      s.polygon_sizes.push_back(uint32_t(n));
      s.polygon_indices.insert(s.polygon_indices.end(), idx.begin(), idx.end());
      fan(&s, idx.data(), uint32_t(n));
    }
    sh_->out->surfaces.push_back(std::move(s));
  }

  void parse_mesh(const Keyword& k, uint32_t line, bool binary) {
    Surface s;
    s.source = where(line);
    object_colors(k, line, binary);
    const Layout l = layout_for(k, line, binary);
    uint64_t nu, nv;
    if (binary) {
      nu = bin_count(line, "Nu", 0);
      nv = bin_count(line, "Nv", 0);
    } else {
      nu = count("the grid size Nu", 0, &line);
      nv = count("the grid size Nv", 0);
    }
    if (nu == 0 || nv == 0) fail(line, "empty mesh grid " + std::to_string(nu) + " x " + std::to_string(nv));
    if (nu > (1u << 30) || nv > (1u << 30) || nu * nv > (uint64_t(1) << 31))
      fail(line, "mesh grid " + std::to_string(nu) + " x " + std::to_string(nv) + " is too large");
    check_fits(nu * nv, (binary ? 4ull : 2ull) * l.numbers(), line, "mesh vertex count");
    // Quads (i,j) (i+1,j) (i+1,j+1) (i,j+1), counter-clockwise in (u,v); the wrapped
    // directions add the quads that join the last row or column to the first.
    const uint64_t qu = k.wrap_u && nu > 2 ? nu : nu - 1, qv = k.wrap_v && nv > 2 ? nv : nv - 1;
    charge_vertices(nu * nv, line);
    charge_faces(qu * qv, line);
    charge_triangles(2 * qu * qv, line);
    read_vertices(&s, nu * nv, l, binary, line, uint32_t(nu));
    s.grid_u = uint32_t(nu), s.grid_v = uint32_t(nv);
    s.wrap_u = k.wrap_u, s.wrap_v = k.wrap_v;
    s.polygon_sizes.assign(qu * qv, 4);
    s.polygon_indices.reserve(qu * qv * 4);
    s.triangles.reserve(qu * qv * 6);
    auto at = [&](uint64_t i, uint64_t j) { return uint32_t((j % nv) * nu + (i % nu)); };
    for (uint64_t j = 0; j < qv; ++j) {
      for (uint64_t i = 0; i < qu; ++i) {
        const uint32_t q[4] = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
        s.polygon_indices.insert(s.polygon_indices.end(), q, q + 4);
        s.triangles.insert(s.triangles.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
      }
    }
    sh_->out->surfaces.push_back(std::move(s));
  }

  void parse_vect(const Keyword& k, uint32_t line, bool binary) {
    Layout l;
    {
      Keyword kk = k;
      kk.normals = false, kk.vertex_colors = 0;
      l = layout_for(kk, line, binary);
    }
    const uint64_t each = binary ? 4 : 2;
    uint64_t np, nverts, ncolors;
    if (binary) {
      np = bin_count(line, "polyline count", 8);
      nverts = bin_count(line, "vertex count", 4ull * l.comps);
      ncolors = bin_count(line, "colour count", 16);
    } else {
      np = count("the polyline count", 4, &line);
      nverts = count("the vertex count", each * l.comps);
      ncolors = count("the colour count", each * 4);
    }
    charge_points(nverts, line);
    std::vector<int64_t> nvs(np), ncs(np);
    uint64_t vsum = 0, csum = 0;
    for (uint64_t i = 0; i < np; ++i) {
      uint32_t tl = line;
      if (binary) {
        nvs[i] = bin_int(line, "polyline size");
      } else {
        const Token t = need("a polyline vertex count");
        tl = t.line;
        if (!parse_int(t.text, &nvs[i])) fail(t.line, "expected a polyline vertex count, got " + show(t.text));
      }
      if (nvs[i] == 0 || nvs[i] < -int64_t(nverts) || nvs[i] > int64_t(nverts))
        fail(tl, "polyline " + std::to_string(i) + " has " + std::to_string(nvs[i]) + " vertices (the file has " +
                     std::to_string(nverts) + ")");
      vsum += uint64_t(std::llabs(nvs[i]));
    }
    if (vsum != nverts)
      fail(line, "polyline sizes add up to " + std::to_string(vsum) + ", the header says " + std::to_string(nverts));
    for (uint64_t i = 0; i < np; ++i) {
      uint32_t tl = line;
      if (binary) {
        ncs[i] = bin_int(line, "polyline colour count");
      } else {
        const Token t = need("a polyline colour count");
        tl = t.line;
        if (!parse_int(t.text, &ncs[i])) fail(t.line, "expected a polyline colour count, got " + show(t.text));
      }
      if (ncs[i] < 0 || ncs[i] > int64_t(ncolors))
        fail(tl, "polyline " + std::to_string(i) + " has " + std::to_string(ncs[i]) + " colours");
      csum += uint64_t(ncs[i]);
    }
    if (csum != ncolors)
      fail(line, "polyline colour counts add up to " + std::to_string(csum) + ", the header says " +
                     std::to_string(ncolors));
    Surface all;  // the vertices, read with the shared routine
    read_vertices(&all, nverts, l, binary, line);
    std::vector<float> colors;
    colors.reserve(ncolors * 4);
    for (uint64_t i = 0; i < ncolors * 4; ++i)
      colors.push_back(float(binary ? bin_float(line, "colour") : number("a colour component")));
    size_t vo = 0, co = 0;
    for (uint64_t i = 0; i < np; ++i) {
      Curve c;
      c.source = where(line);
      c.dim = l.dim;
      c.closed = nvs[i] < 0;
      const size_t n = size_t(std::llabs(nvs[i]));
      c.positions.assign(all.positions.begin() + long(vo * l.dim), all.positions.begin() + long((vo + n) * l.dim));
      c.colors.assign(colors.begin() + long(co * 4), colors.begin() + long((co + size_t(ncs[i])) * 4));
      vo += n, co += size_t(ncs[i]);
      sh_->out->curves.push_back(std::move(c));
    }
  }

  void parse_quad(const Keyword& k, uint32_t line, bool binary) {
    Surface s;
    s.source = where(line);
    Keyword kk = k;
    const Layout l = layout_for(kk, line, binary);
    uint64_t nq = 0;
    if (binary) {
      nq = bin_count(line, "quad count", 16ull * l.numbers());
      charge_vertices(4 * nq, line);
      charge_faces(nq, line);
      charge_triangles(2 * nq, line);
      read_vertices(&s, nq * 4, l, binary, line);
    } else {
      // Quads run to end of file or '}': count the vertices by reading them one at a time.
      Token t;
      double v;
      while (lex_.peek(&t) && parse_double(t.text, &v)) {
        charge_vertices(4, t.line);
        charge_faces(1, t.line);
        charge_triangles(2, t.line);
        Surface one;
        read_vertices(&one, 4, l, false, t.line);
        s.dim = one.dim;
        s.positions.insert(s.positions.end(), one.positions.begin(), one.positions.end());
        s.normals.insert(s.normals.end(), one.normals.begin(), one.normals.end());
        s.colors.insert(s.colors.end(), one.colors.begin(), one.colors.end());
        ++nq;
      }
      s.dim = l.dim;
    }
    for (uint64_t q = 0; q < nq; ++q) {
      const uint32_t idx[4] = {uint32_t(4 * q), uint32_t(4 * q + 1), uint32_t(4 * q + 2), uint32_t(4 * q + 3)};
      s.polygon_sizes.push_back(4);
      s.polygon_indices.insert(s.polygon_indices.end(), idx, idx + 4);
      fan(&s, idx, 4);
    }
    if (nq == 0) fail(line, "QUAD with no quadrilaterals");
    sh_->out->surfaces.push_back(std::move(s));
  }

  void parse_skel(const Keyword& k, uint32_t line) {
    const Layout l = layout_for(k, line, false);
    const uint64_t nv = count("the vertex count", 2ull * l.comps, &line);
    const uint64_t np = count("the polyline count", 2);
    charge_points(nv, line);
    Surface all;
    read_vertices(&all, nv, l, false, line);
    for (uint64_t p = 0; p < np; ++p) {
      uint32_t pl = line;
      const std::string what = "polyline " + std::to_string(p);
      const uint64_t n = count(what + " size", 2, &pl);
      if (n == 0) fail(pl, what + " has no vertices");
      charge_points(n, pl);
      Curve c;
      c.source = where(pl);
      c.dim = l.dim;
      std::vector<uint32_t> idx;
      for (uint64_t j = 0; j < n; ++j) {
        const Token t = need("a vertex index");
        int64_t v;
        if (!parse_int(t.text, &v)) fail(t.line, what + ": expected a vertex index, got " + show(t.text));
        if (v < 0 || uint64_t(v) >= nv)
          fail(t.line, what + ": vertex index " + std::to_string(v) + " out of range 0.." + std::to_string(int64_t(nv) - 1));
        idx.push_back(uint32_t(v));
        pl = t.line;
      }
      colorspec(pl, 4, what);
      // A polyline that returns to its first vertex is a closed curve.
      if (idx.size() > 3 && idx.front() == idx.back()) idx.pop_back(), c.closed = true;
      for (uint32_t i : idx)
        c.positions.insert(c.positions.end(), all.positions.begin() + long(i * l.dim),
                           all.positions.begin() + long((i + 1) * l.dim));
      sh_->out->curves.push_back(std::move(c));
    }
  }

  void suspect(uint32_t line, const std::string& why) {
    if (!suspect_line_) suspect_line_ = line, suspect_ = why;
  }

  Lexer lex_;
  uint32_t suspect_line_ = 0;
  std::string suspect_;
  std::string file_;
  Shared* sh_;
};

// [SECTION] Entry ---------------------------------------------------------------------

void name_parts(const std::string& file, Parts* out) {
  std::string stem = std::filesystem::path(file).filename().string();
  const size_t dot = stem.find('.');
  if (dot != std::string::npos && dot > 0) stem = stem.substr(0, dot);
  for (size_t i = 0; i < out->surfaces.size(); ++i)
    out->surfaces[i].name = out->surfaces.size() == 1 ? stem : stem + " " + std::to_string(i + 1);
  for (size_t i = 0; i < out->curves.size(); ++i)
    out->curves[i].name = out->curves.size() == 1 ? stem + " curve" : stem + " curve " + std::to_string(i + 1);
}

}  // namespace

bool read_text(std::string_view text, const std::string& name, Parts* out, std::string* error,
               const ReadOptions& options) {
  *out = Parts{};
  Shared sh{&options, out, {}, 0};
  sh.bytes = std::min<uint64_t>(text.size(), options.max_file_bytes);
  std::error_code ec;
  sh.include_stack.push_back(std::filesystem::weakly_canonical(name, ec).string());
  try {
    Parser(text, name, &sh).run();
    if (out->surfaces.empty() && out->curves.empty()) {
      throw ParseError(out->warnings.empty() ? name + ":1: no geometry in the file"
                                             : out->warnings.front() + "; nothing else to read");
    }
  } catch (const ParseError& e) {
    if (error) *error = e.what();
    return false;
  } catch (const std::bad_alloc&) {
    if (error) *error = name + ":0: out of memory";
    return false;
  } catch (const std::exception& e) {  // filesystem errors on odd names
    if (error) *error = name + ":0: " + e.what();
    return false;
  }
  name_parts(name, out);
  return true;
}

bool read_file(const std::string& path, Parts* out, std::string* error, const ReadOptions& options) {
  std::string text;
  if (!files::read_text_file(path, options.max_file_bytes, "an OOGL file with its includes", &text, error))
    return false;
  return read_text(text, path, out, error, options);
}

}  // namespace sb::oogl
