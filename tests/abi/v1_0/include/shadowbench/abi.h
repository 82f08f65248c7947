// Shadowbench plugin ABI: versions, status codes, the plugin descriptor.
//
// The contract is docs/ABI.md. Every header in this folder compiles with any C++17
// compiler and includes only the C and C++ standard library. Nothing here may change
// once released: a new capability is a new interface with a new string id.
#pragma once

#include <cstdint>

#define SB_ABI_MAJOR 1
#define SB_ABI_MINOR 0
#define SB_PLUGIN_MAGIC 0x4C504253u  // "SBPL" little endian

// The one C-linkage data symbol every plugin library exports.
#define SB_ENTRY_SYMBOL_NAME "shadowbench_plugin_v1"

#if defined(_WIN32)
#define SB_EXPORT __declspec(dllexport)
#else
#define SB_EXPORT __attribute__((visibility("default")))
#endif

namespace sb {
class IHost;
}

extern "C" {

// Status codes returned by every ABI method that can fail. Zero is success.
enum SbStatus : int32_t {
  SB_OK = 0,
  SB_ERR_INVALID_ARGUMENT = -1,  // a null pointer, an out-of-range index or value
  SB_ERR_UNSUPPORTED = -2,       // the optional capability is absent
  SB_ERR_EXCEPTION = -3,         // a C++ exception escaped and was caught by sb::guard
  SB_ERR_DEVICE = -4,            // the hardware or its vendor library failed
  SB_ERR_IO = -5,                // a file could not be read or written
  SB_ERR_STATE = -6,             // called in the wrong lifetime state
  SB_ERR_SIZE = -7,              // a struct's size field is too small
};

enum SbKind : uint32_t {
  SB_KIND_OBJECT = 1,
  SB_KIND_MODE = 2,
  SB_KIND_DEVICE = 3,
  SB_KIND_SONIFIER = 4,
};

// Log levels for IHost::log.
enum SbLogLevel : int32_t { SB_LOG_DEBUG = 0, SB_LOG_INFO = 1, SB_LOG_WARN = 2, SB_LOG_ERROR = 3 };

// Creates one instance of the plugin. [main] Returns the kind's interface pointer
// (sb::IObject*, sb::IMode*, sb::IDevice*, sb::ISonifier*) or null on failure, after
// logging why through host. The host owns the instance until it calls its destroy().
// host stays valid until the instance is destroyed.
typedef void* (*SbCreateFn)(sb::IHost* host);

// The descriptor is plain data: the host reads and checks every field below before it
// calls any plugin code, so it must be a constant-initialised object (no constructor).
// Fields are only ever appended; struct_size tells the host which ones are present.
struct SbPluginDescriptor {
  uint32_t struct_size;     // sizeof(SbPluginDescriptor) as the plugin was built
  uint32_t magic;           // SB_PLUGIN_MAGIC
  uint16_t abi_major;       // SB_ABI_MAJOR the plugin was built against; must equal the host's
  uint16_t abi_minor;       // SB_ABI_MINOR; the host loads any minor <= its own
  uint32_t kind;            // SbKind
  const char* id;           // stable unique id, [a-z0-9_], e.g. "flat_torus"; never changes
  const char* name;         // human label, UTF-8
  const char* version;      // the plugin's own version, e.g. "1.0.0"
  const char* description;  // one sentence for the plugin list; may be null
  SbCreateFn create;        // non-null
};

}  // extern "C"

// Minimum size the host accepts: everything up to and including `create`.
#define SB_PLUGIN_DESCRIPTOR_MIN_SIZE ((uint32_t)sizeof(SbPluginDescriptor))
