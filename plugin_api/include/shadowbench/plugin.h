// Header-only helpers for writing a plugin. Nothing here crosses the ABI: it compiles
// into the plugin, with the plugin's own compiler and standard library.
//
//   SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "my_knot", "My knot", "1.0.0", "A knot.", sb::create_instance<MyKnot>)
//   sb::guard(host, "build", [&] { ...; return SB_OK; })   // exceptions -> SB_ERR_EXCEPTION
//   sb::ParamTable params({sb::param_double("radius", "Radius", 0.1, 10, 1, "su")});
#pragma once

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "abi.h"
#include "device.h"
#include "host.h"
#include "mode.h"
#include "object.h"
#include "params.h"
#include "sonifier.h"

// Defines the descriptor the host reads before running any plugin code.
#define SB_DECLARE_PLUGIN(kind, id, name, version, description, create_fn)              \
  extern "C" SB_EXPORT const SbPluginDescriptor shadowbench_plugin_v1;                 \
  extern "C" SB_EXPORT const SbPluginDescriptor shadowbench_plugin_v1 = {              \
      (uint32_t)sizeof(SbPluginDescriptor), SB_PLUGIN_MAGIC, SB_ABI_MAJOR, SB_ABI_MINOR, \
      (uint32_t)(kind), (id), (name), (version), (description), (create_fn)}

namespace sb {

// Runs body (returning int32_t status); an escaping exception is logged through host
// and becomes SB_ERR_EXCEPTION, which makes the host disable the instance.
template <class Body>
int32_t guard(IHost* host, const char* what, Body&& body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    if (host) {
      char line[256];
      std::snprintf(line, sizeof line, "%s threw: %s", what, e.what());
      host->log(SB_LOG_ERROR, line);
    }
  } catch (...) {
    if (host) {
      char line[256];
      std::snprintf(line, sizeof line, "%s threw a non-standard exception", what);
      host->log(SB_LOG_ERROR, line);
    }
  }
  return SB_ERR_EXCEPTION;
}

// A descriptor's create function for a plugin class Impl(IHost*) implementing one of the
// four kinds: the new instance as its kind's interface, or null when construction throws
// (the host then reports that create failed).
//   SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "my_knot", ..., sb::create_instance<MyKnot>);
template <class Impl>
void* create_instance(IHost* host) noexcept {
  try {
    Impl* p = new Impl(host);
    if constexpr (std::is_base_of_v<IObject, Impl>) return static_cast<IObject*>(p);
    else if constexpr (std::is_base_of_v<IMode, Impl>) return static_cast<IMode*>(p);
    else if constexpr (std::is_base_of_v<IDevice, Impl>) return static_cast<IDevice*>(p);
    else return static_cast<ISonifier*>(p);
  } catch (...) {
    return nullptr;
  }
}

// A parameter declaration; strings must outlive the table (use literals).
struct ParamDecl {
  const char* id;
  const char* label;
  SbParamType type;
  double min_value, max_value, default_value;
  const char* unit = "";
  const char* group = "";
  uint32_t flags = 0;
  const char* choices = nullptr;
  const char* default_string = nullptr;
};

inline ParamDecl param_double(const char* id, const char* label, double lo, double hi, double def,
                              const char* unit = "", uint32_t flags = 0) {
  return {id, label, SB_PARAM_DOUBLE, lo, hi, def, unit, "", flags};
}
inline ParamDecl param_int(const char* id, const char* label, int lo, int hi, int def, uint32_t flags = 0) {
  return {id, label, SB_PARAM_INT, double(lo), double(hi), double(def), "", "", flags};
}
inline ParamDecl param_bool(const char* id, const char* label, bool def, uint32_t flags = 0) {
  return {id, label, SB_PARAM_BOOL, 0, 1, def ? 1.0 : 0.0, "", "", flags};
}
inline ParamDecl param_choice(const char* id, const char* label, const char* choices, int def,
                              uint32_t flags = 0) {
  int n = 1;
  for (const char* c = choices; *c; ++c) n += (*c == '|');
  return {id, label, SB_PARAM_CHOICE, 0, double(n - 1), double(def), "", "", flags, choices};
}
inline ParamDecl param_string(const char* id, const char* label, const char* def, uint32_t flags = 0) {
  return {id, label, SB_PARAM_STRING, 0, 0, 0, "", "", flags, nullptr, def};
}

// IParameters over a fixed list. Numeric values are atomics, so a mode's tick may read
// them (value(i)) while the main thread sets them. Strings are main-thread only.
class ParamTable final : public IParameters {
 public:
  explicit ParamTable(std::vector<ParamDecl> decls)
      : decls_(std::move(decls)), values_(new std::atomic<double>[decls_.size()]), strings_(decls_.size()) {
    for (size_t i = 0; i < decls_.size(); ++i) {
      values_[i].store(decls_[i].default_value);
      if (decls_[i].default_string) strings_[i] = decls_[i].default_string;
    }
  }
  // [any] The numeric value of parameter i.
  double value(uint32_t i) const { return values_[i].load(std::memory_order_relaxed); }
  // [main] The string value of parameter i.
  const std::string& text(uint32_t i) const { return strings_[i]; }
  // [main] Index of the parameter with this id, or -1.
  int index_of(const char* id) const {
    for (size_t i = 0; i < decls_.size(); ++i)
      if (std::strcmp(decls_[i].id, id) == 0) return int(i);
    return -1;
  }

  uint32_t count() noexcept override { return uint32_t(decls_.size()); }
  int32_t info(uint32_t i, SbParamInfo* out) noexcept override {
    if (!out || i >= decls_.size()) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbParamInfo)) return SB_ERR_SIZE;
    const ParamDecl& d = decls_[i];
    *out = SbParamInfo{uint32_t(sizeof(SbParamInfo)), d.id, d.label, uint32_t(d.type), d.flags,
                       d.min_value, d.max_value, d.default_value, d.unit, d.group, d.choices,
                       d.default_string};
    return SB_OK;
  }
  int32_t get(uint32_t i, double* out) noexcept override {
    if (!out || i >= decls_.size() || decls_[i].type == SB_PARAM_STRING) return SB_ERR_INVALID_ARGUMENT;
    *out = value(i);
    return SB_OK;
  }
  int32_t set(uint32_t i, double v) noexcept override {
    if (i >= decls_.size() || !std::isfinite(v) || decls_[i].type == SB_PARAM_STRING) return SB_ERR_INVALID_ARGUMENT;
    const ParamDecl& d = decls_[i];
    if (v < d.min_value) v = d.min_value;
    if (v > d.max_value) v = d.max_value;
    if (d.type != SB_PARAM_DOUBLE) v = std::round(v);
    values_[i].store(v);
    return SB_OK;
  }
  int32_t get_string(uint32_t i, char* buf, uint32_t cap, uint32_t* needed) noexcept override {
    if (i >= decls_.size() || decls_[i].type != SB_PARAM_STRING) return SB_ERR_INVALID_ARGUMENT;
    const std::string& s = strings_[i];
    if (needed) *needed = uint32_t(s.size() + 1);
    if (buf && cap > 0) {
      size_t n = s.size() < cap - 1 ? s.size() : cap - 1;
      std::memcpy(buf, s.data(), n);
      buf[n] = '\0';
    }
    return SB_OK;
  }
  int32_t set_string(uint32_t i, const char* v) noexcept override {
    if (i >= decls_.size() || !v || decls_[i].type != SB_PARAM_STRING) return SB_ERR_INVALID_ARGUMENT;
    try {
      // A fresh string swapped in (not operator=): GCC 12 at -O3 warns -Wrestrict, a false
      // positive, where a host inlines the assignment through a known ParamTable.
      std::string fresh(v);
      strings_[i].swap(fresh);
    } catch (...) {
      return SB_ERR_EXCEPTION;
    }
    return SB_OK;
  }

 private:
  std::vector<ParamDecl> decls_;
  std::unique_ptr<std::atomic<double>[]> values_;
  std::vector<std::string> strings_;
};

}  // namespace sb
