#include "autosave.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

#include "workshop_files.h"  // save_atomically

namespace sb::app {
namespace fs = std::filesystem;

std::string default_state_dir() {
  if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x == '/') return std::string(x) + "/shadowbench";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.local/state/shadowbench";
  return "";
}

Autosave::~Autosave() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // the files stay: only finish() says the exit was clean
}

std::optional<CrashedSession> Autosave::find_crashed() {
  std::error_code ec;
  std::optional<CrashedSession> best;
  std::vector<CrashedSession> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("session-", 0) != 0 || e.path().extension() != ".lock") continue;
    const int fd = ::open(e.path().c_str(), O_RDWR | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {  // held: that session is alive
      ::close(fd);
      continue;
    }
    const std::string pid = name.substr(8, name.size() - 8 - 5);
    CrashedSession c{(e.path().parent_path() / ("autosave-" + pid + ".json")).string(), e.path().string(), fd, 0};
    const auto t = fs::last_write_time(c.autosave, ec);
    if (ec || !fs::is_regular_file(c.autosave, ec)) {
      stale.push_back(c);
      continue;
    }
    c.saved_at = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::file_clock::to_sys(t).time_since_epoch()).count();
    if (!best || c.saved_at > best->saved_at) {
      if (best) stale.push_back(*best), stale.back().autosave.clear();  // keep older autosaves, release their lock
      best = c;
    } else {
      c.autosave.clear();
      stale.push_back(c);
    }
  }
  for (CrashedSession& s : stale) {
    if (s.autosave.empty()) {  // an older crashed session: left for a later start
      ::close(s.lock_fd);
      continue;
    }
    forget_crashed(s);  // died before its first autosave: nothing to offer
  }
  return best;
}

namespace {

// An autosave, the 4OFF files of its edited surfaces (STEM.ID.4off), and the temporary
// file of any of them that a kill interrupted mid-save (.STEM.json.tmpXXXXXX,
// .STEM.ID.4off.tmpXXXXXX): its session is gone, so nobody else will clean them.
void remove_with_parts(const std::string& autosave) {
  std::error_code ec;
  const fs::path a(autosave);
  const std::string parts = a.stem().string() + ".";
  const std::string temps = "." + parts;
  for (const fs::directory_entry& e : fs::directory_iterator(a.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    const bool temp = name.rfind(temps, 0) == 0 && name.find(".tmp", temps.size()) != std::string::npos;
    if (temp || (name.rfind(parts, 0) == 0 && e.path().extension() == ".4off")) fs::remove(e.path(), ec);
  }
  fs::remove(autosave, ec);
}

}  // namespace

void Autosave::forget_crashed(CrashedSession& c) {
  std::error_code ec;
  if (!c.autosave.empty()) remove_with_parts(c.autosave);
  fs::remove(c.lock, ec);
  if (c.lock_fd >= 0) ::close(c.lock_fd);
  c.lock_fd = -1;
}

bool Autosave::begin(std::string* error) {
  if (dir_.empty()) {
    *error = "autosave: no state folder (set XDG_STATE_HOME or HOME, or give --state-dir)";
    return false;
  }
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) {
    *error = dir_ + ": cannot create the autosave folder: " + ec.message();
    return false;
  }
  const std::string pid = std::to_string(::getpid());
  lock_ = dir_ + "/session-" + pid + ".lock";
  autosave_ = dir_ + "/autosave-" + pid + ".json";
  lock_fd_ = ::open(lock_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (lock_fd_ < 0 || ::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    *error = lock_ + ": cannot take the session lock: " + std::strerror(errno);
    if (lock_fd_ >= 0) ::close(lock_fd_);
    lock_fd_ = -1;
    return false;
  }
  return true;
}

bool Autosave::save(double now_s, const std::string& scene_json, std::string* error) {
  last_s_ = now_s;
  if (lock_fd_ < 0) return false;
  return save_atomically(autosave_, scene_json, error);
}

void Autosave::finish() {
  if (lock_fd_ < 0) return;
  std::error_code ec;
  remove_with_parts(autosave_);
  fs::remove(lock_, ec);
  ::close(lock_fd_);
  lock_fd_ = -1;
}

}  // namespace sb::app
