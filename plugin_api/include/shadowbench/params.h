// Parameters a plugin declares; the host draws them, saves them in scenes and profiles,
// and hands them back.
#pragma once

#include "abi.h"

extern "C" {

enum SbParamType : uint32_t {
  SB_PARAM_DOUBLE = 0,  // a real number in [min, max]
  SB_PARAM_INT = 1,     // an integer in [min, max], carried as a double
  SB_PARAM_BOOL = 2,    // 0 or 1
  SB_PARAM_CHOICE = 3,  // an index into `choices`
  SB_PARAM_STRING = 4,  // UTF-8 text (a file path, a knot name); use get_string/set_string
};

enum SbParamFlags : uint32_t {
  SB_PARAM_REBUILD = 1u << 0,   // an object must be rebuilt after a change
  SB_PARAM_READONLY = 1u << 1,  // shown, never set by the host
  SB_PARAM_HIDDEN = 1u << 2,    // saved, not shown
};

struct SbParamInfo {
  uint32_t struct_size;        // the host sets it before the call; the plugin checks it
  const char* id;              // stable id, [a-z0-9_]; key in scene and profile files
  const char* label;           // UI label
  uint32_t type;               // SbParamType
  uint32_t flags;              // SbParamFlags
  double min_value;            // for DOUBLE and INT
  double max_value;
  double default_value;        // for every type but STRING
  const char* unit;            // SI unit or "" ("m", "N", "Hz", "rad")
  const char* group;           // UI group or ""
  const char* choices;         // CHOICE: labels separated by '|', else null
  const char* default_string;  // STRING: the default, else null
};
#define SB_PARAM_INFO_SIZE_1_0 88u

}  // extern "C"

namespace sb {

// Strings handed out in SbParamInfo stay valid for the instance's lifetime.
// For modes and devices, set() may be called on the main thread while the haptic thread
// ticks: the plugin makes the new value visible to its tick atomically (sb::ParamTable
// in plugin.h does this).
class IParameters {
 public:
  // [any] Number of parameters; constant for the instance's lifetime.
  virtual uint32_t count() noexcept = 0;
  // [main] Fills *out for index; SB_ERR_SIZE if out->struct_size is too small.
  virtual int32_t info(uint32_t index, SbParamInfo* out) noexcept = 0;
  // [main] Numeric value (DOUBLE, INT, BOOL, CHOICE).
  virtual int32_t get(uint32_t index, double* out) noexcept = 0;
  // [main] Sets a numeric value; clamps to [min, max] and returns SB_OK, or
  // SB_ERR_INVALID_ARGUMENT for a non-finite value or a wrong type.
  virtual int32_t set(uint32_t index, double value) noexcept = 0;
  // [main] Copies the STRING value, NUL-terminated, into buf (capacity cap bytes);
  // *needed receives the size including the NUL. Truncates when cap is too small.
  virtual int32_t get_string(uint32_t index, char* buf, uint32_t cap, uint32_t* needed) noexcept = 0;
  // [main] Sets a STRING value; value is copied before return.
  virtual int32_t set_string(uint32_t index, const char* value) noexcept = 0;

 protected:
  ~IParameters() = default;
};

}  // namespace sb
