#include "plugin_watch.h"

#include <sys/stat.h>

#include <algorithm>

namespace sb::loader {

PluginWatcher::Signature PluginWatcher::signature(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};  // gone: a rebuild in progress
  return {int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec, int64_t(st.st_size), uint64_t(st.st_ino)};
}

void PluginWatcher::watch(const std::string& path) {
  auto it = std::find_if(files_.begin(), files_.end(), [&](const File& f) { return f.path == path; });
  if (it == files_.end()) it = files_.insert(files_.end(), File{path, {}, {}, {}, false});
  it->known = signature(path);
  it->has_pending = false;
}

std::vector<std::string> PluginWatcher::poll(Clock::time_point now) {
  std::vector<std::string> changed;
  for (File& f : files_) {
    const Signature s = signature(f.path);
    if (s == f.known || s.size < 0) {  // unchanged, or absent for now
      if (s == f.known) f.has_pending = false;
      continue;
    }
    if (!f.has_pending || !(s == f.pending)) {
      f.pending = s;
      f.pending_since = now;
      f.has_pending = true;
    }
    if (std::chrono::duration<double>(now - f.pending_since).count() >= settle_s_) {
      f.known = s;
      f.has_pending = false;
      changed.push_back(f.path);
    }
  }
  return changed;
}

}  // namespace sb::loader
