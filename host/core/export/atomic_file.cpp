#include "export/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace sb::core {

namespace {

bool set_error(std::string* error, const std::string& what) {
  if (error) *error = what + ": " + std::strerror(errno);
  return false;
}

// When this process started, as the wall clock saw it: taken while the program starts,
// before it can have written any file.
const timespec PROCESS_START = [] {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return t;
}();

// File times come from the kernel's coarse clock, a few milliseconds behind
// CLOCK_REALTIME: a file this process wrote at once may look older than its start. Only a
// file from a full second before the start counts; a later leftover goes at the next run.
bool before_process_start(const timespec& t) { return t.tv_sec < PROCESS_START.tv_sec - 1; }

// `.NAME.tmpXXXXXX` (mkstemp's six characters) or `.NAME.tmp.PID` (older versions).
bool is_temp_of(const std::string& entry, const std::string& prefix) {
  if (entry.size() <= prefix.size() || entry.compare(0, prefix.size(), prefix) != 0) return false;
  const std::string tail = entry.substr(prefix.size());
  auto all = [&](size_t from, auto pred) {
    for (size_t i = from; i < tail.size(); ++i)
      if (!pred(static_cast<unsigned char>(tail[i]))) return false;
    return true;
  };
  if (tail.size() == 6 && all(0, [](unsigned char c) { return std::isalnum(c) != 0; })) return true;
  return tail.size() > 1 && tail[0] == '.' && all(1, [](unsigned char c) { return std::isdigit(c) != 0; });
}

// Removes what killed saves of the same target left: temporary files of its name older
// than this process, whose flock nobody holds (a live writer holds it until its rename).
void remove_stale_temps(const std::string& dir, const std::string& prefix) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (!is_temp_of(name, prefix)) continue;
    const std::string full = dir + "/" + name;
    const int fd = ::open(full.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && before_process_start(st.st_mtim) &&
        ::flock(fd, LOCK_EX | LOCK_NB) == 0)
      ::unlink(full.c_str());
    ::close(fd);
  }
  ::closedir(d);
}

}  // namespace

bool write_file_atomic(const std::string& path, const std::string& bytes, std::string* error) {
  namespace fs = std::filesystem;
  if (path.empty()) {
    if (error) *error = "no output file name given";
    return false;
  }
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  // Appended piece by piece: GCC 12's -O3 warns (-Wrestrict, a false positive) on "." + string.
  std::string prefix = ".";
  prefix += target.filename().string();
  prefix += ".tmp";
  remove_stale_temps(dir.string(), prefix);
  std::string tmp = (dir / (prefix + "XXXXXX")).string();
  const int fd = ::mkostemp(tmp.data(), O_CLOEXEC);
  if (fd < 0) return set_error(error, path + ": cannot create a temporary file in " + dir.string());
  // Held until the rename, so a concurrent save's clean-up never takes this file.
  ::flock(fd, LOCK_EX);
  auto fail = [&](const std::string& what) {
    set_error(error, what);
    ::close(fd);
    ::unlink(tmp.c_str());
    return false;
  };
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail("cannot write " + tmp);
    done += size_t(n);
  }
  if (::fchmod(fd, 0644) != 0) return fail("cannot set the mode of " + tmp);
  if (::fsync(fd) != 0) return fail("cannot flush " + tmp);
  if (::rename(tmp.c_str(), path.c_str()) != 0) return fail("cannot rename " + tmp + " to " + path);
  ::close(fd);
  // The rename itself survives a crash only once the folder is synced.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

}  // namespace sb::core
