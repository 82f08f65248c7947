#include "plugin_reload.h"

#include <algorithm>

namespace sb::app {

namespace {

SbParamInfo info_of(sb::IParameters* p, uint32_t i) {
  SbParamInfo info{};
  info.struct_size = sizeof info;
  if (loader::read_param_info(p, i, &info) != SB_OK) info.id = nullptr;
  return info;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> carried_params(sb::IParameters* old, sb::IParameters* fresh,
                                                                std::vector<std::string>* dropped) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!old) return out;
  std::vector<std::string> settable;
  for (uint32_t i = 0, n = loader::param_count(fresh); i < n; ++i) {
    const SbParamInfo info = info_of(fresh, i);
    if (info.id && !(info.flags & SB_PARAM_READONLY)) settable.push_back(info.id);
  }
  std::vector<loader::ParamValue> values = loader::read_params(old);
  for (const loader::ParamValue& v : values) {
    bool readonly = false;
    for (uint32_t i = 0, n = loader::param_count(old); i < n; ++i) {
      const SbParamInfo info = info_of(old, i);
      if (info.id && v.id == info.id) readonly = info.flags & SB_PARAM_READONLY;
    }
    if (readonly) continue;
    if (std::find(settable.begin(), settable.end(), v.id) == settable.end()) {
      if (dropped) dropped->push_back(v.id);
      continue;
    }
    out.emplace_back(v.id, loader::format_param(v, old));
  }
  return out;
}

void PluginReloader::watch_loaded() {
  for (const loader::PluginRecord& r : registry_.records())
    if (r.loaded) watcher_.watch(r.source());
}

size_t PluginReloader::step() {
  // A few stat calls per poll; a few polls per second are enough for a person's edit.
  const auto now = loader::PluginWatcher::Clock::now();
  if (std::chrono::duration<double>(now - last_poll_).count() < poll_interval_s_) return 0;
  last_poll_ = now;
  size_t n = 0;
  for (const std::string& path : watcher_.poll()) n += reload(path) ? 1 : 0;
  return n;
}

bool PluginReloader::reload(const std::string& source) {
  std::string error;
  const loader::PluginRecord* fresh = registry_.reload(source, &error);
  if (!fresh) {
    message_(SB_LOG_ERROR, error);
    return false;
  }
  const std::string id = fresh->id;
  const uint32_t kind = fresh->kind;
  message_(SB_LOG_INFO, "reloaded " + source + " (" + id + " " + fresh->version + ")");
  // One throwaway instance of the new version says which parameters it still declares.
  auto carry = [&](sb::IParameters* old, sb::IParameters* probe) {
    std::vector<std::string> dropped;
    auto kept = carried_params(old, probe, &dropped);
    for (const std::string& d : dropped)
      message_(SB_LOG_WARN, id + ": the reloaded version has no parameter '" + d + "'; its value is dropped");
    return kept;
  };
  if (kind == SB_KIND_OBJECT) {
    for (size_t i = 0; i < scene_.items().size(); ++i) {
      SceneItem& item = scene_.items()[i];
      if (!item.object || item.object->id() != id) continue;
      auto next = host_.create_object(id, &error);
      if (!next) {
        message_(SB_LOG_ERROR, id + ": reloaded, but no new instance: " + error);
        continue;
      }
      for (const auto& [k, v] : carry(item.object->raw()->parameters(), next->raw()->parameters())) {
        std::string why;
        if (!loader::set_param_text(next->raw()->parameters(), k, v, &why)) message_(SB_LOG_WARN, id + ": " + why);
      }
      std::swap(item.object, next);  // next now holds the old instance
      if (!scene_.rebuild(i, &error)) {
        std::swap(item.object, next);  // the old one and its geometry stay
        message_(SB_LOG_ERROR, id + ": the reloaded version does not build: " + error + " (the old one stays)");
      }
    }
    return true;
  }
  if (kind == SB_KIND_MODE && session_.mode() && session_.mode()->id() == id) {
    auto probe = host_.create_mode(id, &error);
    PluginChoice c{id, carry(session_.mode()->raw()->parameters(), probe ? probe->raw()->parameters() : nullptr)};
    probe.reset();
    session_.select_mode(c);  // the hand-over path: zero force, the old mode parked
  }
  if (kind == SB_KIND_DEVICE && session_.device() && session_.device()->id() == id) {
    auto probe = host_.create_device(id, &error);
    PluginChoice c{id, carry(session_.device()->raw()->parameters(), probe ? probe->raw()->parameters() : nullptr)};
    probe.reset();
    session_.select_device(c);
  }
  if (kind == SB_KIND_SONIFIER) {
    std::vector<PluginChoice> again;
    for (const auto& s : session_.sonifiers()) {
      if (s->id() != id) continue;
      auto probe = host_.create_sonifier(id, &error);
      again.push_back(PluginChoice{id, carry(s->raw()->parameters(), probe ? probe->raw()->parameters() : nullptr)});
    }
    if (!again.empty()) {
      for (size_t k = 0; k < again.size(); ++k) session_.remove_sonifier(id);
      for (const PluginChoice& c : again) session_.add_sonifier(c);
    }
  }
  return true;
}

}  // namespace sb::app
