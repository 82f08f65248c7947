// Autosave: the scene written every few seconds to a per-user state folder, atomically,
// beside a lock file the running session holds (flock). The kernel drops the lock when
// the process dies however it dies, so a lock file nobody holds means its session ended
// without shutting down (a crash, kill -9, a power cut): its autosave is offered back.
// Files: <dir>/session-<pid>.lock and <dir>/autosave-<pid>.json (a scene file).
// Thread: main.
#pragma once

#include <optional>
#include <string>

namespace sb::app {

// $XDG_STATE_HOME/shadowbench, else $HOME/.local/state/shadowbench; "" without either.
std::string default_state_dir();

struct CrashedSession {
  std::string autosave;  // the scene it last autosaved
  std::string lock;      // its lock file, held by us from find_crashed until forget_crashed
  int lock_fd = -1;
  long long saved_at = 0;  // the autosave's time (seconds since the epoch)
};

class Autosave {
 public:
  explicit Autosave(std::string dir) : dir_(std::move(dir)) {}
  ~Autosave();
  Autosave(const Autosave&) = delete;
  Autosave& operator=(const Autosave&) = delete;

  const std::string& dir() const { return dir_; }
  // The newest session in dir that died with an autosave, its lock now held by us (so a
  // second workbench starting at the same time does not offer it too). Sessions that
  // died before their first autosave are cleaned away.
  std::optional<CrashedSession> find_crashed();
  // Removes a crashed session's files (after it was restored and saved again, or declined).
  static void forget_crashed(CrashedSession& crashed);

  // Creates the folder and this session's lock; false with *error naming the folder.
  bool begin(std::string* error);
  // Time to save again (period_s after the last save, or the first time).
  bool due(double now_s, double period_s) const { return last_s_ < 0 || now_s - last_s_ >= period_s; }
  // Writes scene_json as this session's autosave, atomically; false with *error.
  bool save(double now_s, const std::string& scene_json, std::string* error);
  const std::string& path() const { return autosave_; }
  // The session ends cleanly: its autosave and lock go.
  void finish();

 private:
  std::string dir_, lock_, autosave_;
  int lock_fd_ = -1;
  double last_s_ = -1;
};

}  // namespace sb::app
