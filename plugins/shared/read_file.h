// Reading a whole input file safely: the one implementation the host and the plugins
// (which cannot link the host) share. Header only and plain C++17 over POSIX, so a
// plugin that includes it stays self-contained.
//
// A path named by a user may be anything: a directory, a FIFO that never gets a writer,
// /dev/zero, a file larger than memory. The file is opened without blocking, checked
// to be a regular file no larger than the caller's limit, and read to at most that
// limit, so every one of those costs a message instead of a hang or all the memory.
// Messages are "PATH: reason" (docs/FORMATS.md lists the limits and the wording).
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>

namespace sb::files {

namespace detail {

inline const char* file_kind(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a plain file";
}

// Built by appending: GCC 12's -O3 warns (-Wrestrict, a false positive) on string::insert.
inline std::string byte_count(uint64_t n) {
  const std::string digits = std::to_string(n);
  std::string s;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s += ',';
    s += digits[i];
  }
  return s;
}

}  // namespace detail

// Reads the whole of path into *text. `what` names the format for the size message
// ("a scene"). False with *error = "PATH: reason" when the file cannot be opened (the
// system's reason), is a directory ("is a directory"), is anything else but a regular
// file ("is not a regular file (a FIFO)"), or holds more than max_bytes ("is 2,000,000
// bytes, over the limit of 1,048,576 bytes for a profile"). Never blocks on a FIFO or a
// device and never reads more than max_bytes + 1 bytes.
inline bool read_text_file(const std::string& path, uint64_t max_bytes, const char* what, std::string* text,
                           std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  auto too_big = [&](const std::string& size) {
    return fail("is " + size + " bytes, over the limit of " + detail::byte_count(max_bytes) + " bytes for " + what);
  };
  // O_NONBLOCK: opening a FIFO with no writer (or a tty, a device) must not wait.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return fail(std::string("cannot open: ") + std::strerror(errno));
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return fail(std::string("cannot stat: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return fail("is a directory");
  if (!S_ISREG(st.st_mode)) return fail(std::string("is not a regular file (") + detail::file_kind(st.st_mode) + ")");
  if (uint64_t(st.st_size) > max_bytes) return too_big(detail::byte_count(uint64_t(st.st_size)));
  // A regular file never blocks; clear the flag anyway so reads behave as usual.
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  std::string out;
  out.resize(size_t(st.st_size) + 1);  // one byte more shows a file that grew meanwhile
  size_t done = 0;
  for (;;) {
    if (done == out.size()) {
      if (done > max_bytes) return too_big("more than " + detail::byte_count(max_bytes));
      out.resize(std::min<uint64_t>(max_bytes + 1, uint64_t(out.size()) * 2 + 4096));
    }
    const ssize_t n = ::read(fd, &out[done], out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail(std::string("read error: ") + std::strerror(errno));
    if (n == 0) break;
    done += size_t(n);
  }
  if (done > max_bytes) return too_big("more than " + detail::byte_count(max_bytes));
  out.resize(done);
  *text = std::move(out);
  return true;
}

// The line-based readers' splitter (device traces, path files): the next line of text
// from *pos into *line, without its '\n', counting *line_no from 1. false at the end, or
// with *why set for a line longer than max_line or one holding a NUL byte (strtod would
// stop there: such a file is not text).
inline bool next_text_line(std::string_view text, size_t* pos, int* line_no, size_t max_line, std::string* line,
                           std::string* why) {
  why->clear();
  if (*pos >= text.size()) return false;
  ++*line_no;
  size_t end = text.find('\n', *pos);
  if (end == std::string_view::npos) end = text.size();
  line->assign(text.substr(*pos, end - *pos));
  *pos = end + 1;
  if (line->size() > max_line) *why = "line longer than " + std::to_string(max_line) + " characters";
  else if (line->find('\0') != std::string::npos) *why = "not a text file (a NUL byte)";
  return why->empty();
}

}  // namespace sb::files
