#include "plugin_registry.h"

#include <dlfcn.h>
#include <elf.h>
#include <fcntl.h>
#include <link.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "config.h"

namespace sb::loader {
namespace fs = std::filesystem;

const char* kind_name(uint32_t kind) {
  switch (kind) {
    case SB_KIND_OBJECT: return "object";
    case SB_KIND_MODE: return "mode";
    case SB_KIND_DEVICE: return "device";
    case SB_KIND_SONIFIER: return "sonifier";
    default: return "unknown";
  }
}

namespace {

// [SECTION] checks before dlopen
// dlopen maps a library's segments as its program headers say; a file shorter than they
// claim (a copy still in progress) maps pages past its end, and the first touch of one is
// a SIGBUS in the loader, not an error. So the headers are read with plain reads first and
// the library is refused unless the file holds everything they point at. Each check's
// reason is the one docs/ABI.md lists, in its order.

// The host's own ELF identity: a library must match it to be mapped at all.
#if defined(__x86_64__)
constexpr uint16_t kHostMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr uint16_t kHostMachine = EM_AARCH64;
#elif defined(__i386__)
constexpr uint16_t kHostMachine = EM_386;
#elif defined(__arm__)
constexpr uint16_t kHostMachine = EM_ARM;
#elif defined(__riscv)
constexpr uint16_t kHostMachine = EM_RISCV;
#elif defined(__powerpc64__)
constexpr uint16_t kHostMachine = EM_PPC64;
#elif defined(__s390x__)
constexpr uint16_t kHostMachine = EM_S390;
#else
#error "add this architecture's EM_ value"
#endif
constexpr unsigned char kHostClass = sizeof(void*) == 8 ? ELFCLASS64 : ELFCLASS32;
constexpr unsigned char kHostData = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__ ? ELFDATA2LSB : ELFDATA2MSB;
using Ehdr = ElfW(Ehdr);
using Phdr = ElfW(Phdr);
using Shdr = ElfW(Shdr);

std::string machine_name(uint16_t m) {
  switch (m) {
    case EM_X86_64: return "x86-64";
    case EM_AARCH64: return "AArch64";
    case EM_386: return "i386";
    case EM_ARM: return "ARM";
    case EM_RISCV: return "RISC-V";
    case EM_PPC64: return "PowerPC64";
    case EM_S390: return "s390";
    default: return "machine " + std::to_string(m);
  }
}

// Reads exactly n bytes at offset, false on a short read or an error.
bool read_at(int fd, uint64_t offset, void* out, size_t n) {
  auto* p = static_cast<char*>(out);
  while (n > 0) {
    const ssize_t got = ::pread(fd, p, n, off_t(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got, n -= size_t(got), offset += uint64_t(got);
  }
  return true;
}

// end = offset + count * size, false when that overflows (a hostile header).
bool table_end(uint64_t offset, uint64_t count, uint64_t size, uint64_t* end) {
  uint64_t bytes = 0;
  return !__builtin_mul_overflow(count, size, &bytes) && !__builtin_add_overflow(offset, bytes, end);
}

// "" when the file is a regular file holding a whole ELF library for this host, else the
// refusal reason. Never maps the file; opens it non-blocking so a FIFO cannot hang the scan.
std::string check_library_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::string("cannot read: ") + std::strerror(errno);
  if (!S_ISREG(st.st_mode)) return S_ISDIR(st.st_mode) ? "not a regular file (a folder)" : "not a regular file";
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return std::string("cannot read: ") + std::strerror(errno);
  struct Close {
    int fd;
    ~Close() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return "not a regular file";  // swapped since stat()
  const uint64_t size = uint64_t(st.st_size);

  unsigned char ident[EI_NIDENT] = {};
  const bool have_ident = read_at(fd, 0, ident, sizeof ident);
  if (size < 4 || std::memcmp(ident, ELFMAG, SELFMAG) != 0) return "not an ELF shared library";
  if (!have_ident) return "truncated: " + std::to_string(size) + " bytes, its headers need " + std::to_string(sizeof(Ehdr));
  if (ident[EI_CLASS] != kHostClass)
    return std::string("not a ") + (kHostClass == ELFCLASS64 ? "64" : "32") + "-bit ELF file (ELF class " +
           std::to_string(ident[EI_CLASS]) + ")";
  if (ident[EI_DATA] != kHostData) return "ELF byte order differs from this host's";
  Ehdr eh{};
  if (!read_at(fd, 0, &eh, sizeof eh))
    return "truncated: " + std::to_string(size) + " bytes, its headers need " + std::to_string(sizeof eh);
  if (eh.e_machine != kHostMachine)
    return "built for " + machine_name(eh.e_machine) + ", this host is " + machine_name(kHostMachine);

  // Everything the headers point at must lie inside the file. ELF's extended numbering
  // (e_phnum == PN_XNUM, e_shnum == 0 with a table) keeps the real counts in section 0.
  const std::string broken = "broken ELF headers: ";
  uint64_t need = sizeof eh;
  uint64_t phnum = eh.e_phnum, shnum = eh.e_shnum;
  if (eh.e_shoff != 0) {
    if (eh.e_shentsize != sizeof(Shdr)) return broken + "section header size " + std::to_string(eh.e_shentsize);
    Shdr first{};
    if (read_at(fd, eh.e_shoff, &first, sizeof first)) {  // absent when the file was cut short
      if (shnum == 0) shnum = first.sh_size;
      if (phnum == PN_XNUM) phnum = first.sh_info;
    }
    uint64_t end = 0;
    if (!table_end(eh.e_shoff, std::max<uint64_t>(shnum, 1), sizeof(Shdr), &end))
      return broken + "section header table out of range";
    need = std::max(need, end);
  }
  if (phnum > 0) {
    if (eh.e_phentsize != sizeof(Phdr)) return broken + "program header size " + std::to_string(eh.e_phentsize);
    uint64_t end = 0;
    if (!table_end(eh.e_phoff, phnum, sizeof(Phdr), &end)) return broken + "program header table out of range";
    need = std::max(need, end);
    if (end <= size) {
      // Inside the file: each segment's bytes must be too.
      for (uint64_t i = 0; i < phnum; ++i) {
        Phdr ph{};
        if (!read_at(fd, eh.e_phoff + i * sizeof(Phdr), &ph, sizeof ph)) return "cannot read its program headers";
        uint64_t seg_end = 0;
        if (__builtin_add_overflow(uint64_t(ph.p_offset), uint64_t(ph.p_filesz), &seg_end))
          return broken + "segment " + std::to_string(i) + " out of range";
        need = std::max(need, seg_end);
      }
    }
  }
  if (need > size) return "truncated: " + std::to_string(size) + " bytes, its headers need " + std::to_string(need);
  return "";
}

// [SECTION] checks after dlopen
// The descriptor is the plugin's data: a hostile or broken one may point anywhere. Before
// the host reads a string or calls create, each pointer must lie inside the library's own
// mapped segments: create in an executable one, each string in a readable one with its
// NUL before the segment ends. A pointer past them would be a crash in the host (reading
// a name for the plugin list, calling create), not a refusal.
struct Segment {
  uintptr_t begin = 0, end = 0;
  bool executable = false;
};

// Calls visit(image_base, segment) for each readable PT_LOAD segment of each loaded image
// (the executable and every library) until it returns true.
template <class Visit>
void for_each_loaded_segment(Visit&& visit) {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) -> int {
        auto& v = *static_cast<Visit*>(data);
        for (ElfW(Half) i = 0; i < info->dlpi_phnum; ++i) {
          const ElfW(Phdr)& ph = info->dlpi_phdr[i];
          if (ph.p_type != PT_LOAD || !(ph.p_flags & PF_R)) continue;
          const uintptr_t begin = uintptr_t(info->dlpi_addr) + uintptr_t(ph.p_vaddr);
          if (v(uintptr_t(info->dlpi_addr), Segment{begin, begin + uintptr_t(ph.p_memsz), (ph.p_flags & PF_X) != 0}))
            return 1;
        }
        return 0;
      },
      &visit);
}

// The PT_LOAD segments of the library dlopen gave handle for; empty when they cannot be found.
std::vector<Segment> library_segments(void* handle) {
  std::vector<Segment> segments;
  link_map* lm = nullptr;
  if (dlinfo(handle, RTLD_DI_LINKMAP, &lm) != 0 || !lm) return segments;
  const uintptr_t base = uintptr_t(lm->l_addr);
  for_each_loaded_segment([&](uintptr_t image, const Segment& s) {
    if (image == base) segments.push_back(s);
    return false;
  });
  return segments;
}

const Segment* segment_holding(const std::vector<Segment>& segments, const void* p, size_t bytes) {
  const uintptr_t a = uintptr_t(p);
  for (const Segment& s : segments)
    if (a >= s.begin && a < s.end && bytes <= s.end - a) return &s;
  return nullptr;
}

// "" when the string field is null (allowed where the caller says) or a NUL-terminated
// string inside the library, else the refusal reason.
std::string string_problem(const std::vector<Segment>& segments, const char* field, const char* text) {
  if (!text) return "";
  const Segment* s = segment_holding(segments, text, 1);
  if (!s) return std::string("descriptor's ") + field + " points outside the library";
  if (!std::memchr(text, '\0', s->end - uintptr_t(text)))
    return std::string("descriptor's ") + field + " is not a terminated string";
  return "";
}

// "" when the descriptor and its strings lie inside the library, else the reason.
std::string descriptor_strings_problem(const std::vector<Segment>& segments, const SbPluginDescriptor* d) {
  if (segments.empty()) return "";  // nothing to check against (not expected on Linux)
  if (!segment_holding(segments, d, SB_PLUGIN_DESCRIPTOR_MIN_SIZE)) return "descriptor does not lie inside the library";
  const struct {
    const char* field;
    const char* text;
  } strings[] = {{"id", d->id}, {"name", d->name}, {"version", d->version}, {"description", d->description}};
  for (const auto& s : strings)
    if (std::string why = string_problem(segments, s.field, s.text); !why.empty()) return why;
  return "";
}

// True when fn is code of the library (or nothing can be checked).
bool is_library_code(const std::vector<Segment>& segments, const void* fn) {
  if (segments.empty()) return true;
  const Segment* s = segment_holding(segments, fn, 1);
  return s && s->executable;
}

bool valid_id(const char* id) {
  if (!id || !*id) return false;
  for (const char* c = id; *c; ++c) {
    bool ok = (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '_';
    if (!ok) return false;
  }
  return std::strlen(id) <= 64;
}

}  // namespace

size_t bytes_in_loaded_image(const void* p, bool executable) {
  if (!p) return 0;
  const uintptr_t at = uintptr_t(p);
  uintptr_t end = 0;  // the end of the segment holding p, 0 when none does
  for_each_loaded_segment([&](uintptr_t, const Segment& s) {
    if ((executable && !s.executable) || at < s.begin || at >= s.end) return false;
    end = s.end;
    return true;
  });
  return end ? end - at : 0;
}

bool is_static_string(const char* text) {
  const size_t n = bytes_in_loaded_image(text, false);
  return n != 0 && std::memchr(text, '\0', n) != nullptr;
}

void PluginRegistry::scan(const std::vector<std::string>& dirs) {
  for (const std::string& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      // Not only regular files: a FIFO or a folder named .so is refused with its reason, not skipped.
      if (entry.path().extension() == ".so") files.push_back(entry.path().string());
    }
    if (ec) std::fprintf(stderr, "shadowbench: cannot read plugin folder %s: %s\n", dir.c_str(), ec.message().c_str());
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) load_file(f);
  }
}

void PluginRegistry::load_file(const std::string& path) {
  PluginRecord rec;
  rec.path = path;
  auto refuse = [&](std::string reason) {
    rec.loaded = false;
    rec.reason = std::move(reason);
    records_.push_back(std::move(rec));
  };
  if (std::string why = check_library_file(path); !why.empty()) return refuse(std::move(why));
  // RTLD_LOCAL keeps each plugin's symbols to itself; RTLD_NOW finds missing symbols here.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* err = dlerror();
    return refuse(std::string("dlopen failed: ") + (err ? err : "unknown error"));
  }
  rec.handle = handle;  // never dlclose'd: a plugin's code may still be referenced
  dlerror();
  const auto* d = static_cast<const SbPluginDescriptor*>(dlsym(handle, SB_ENTRY_SYMBOL_NAME));
  if (!d) return refuse("no entry symbol " SB_ENTRY_SYMBOL_NAME " (not a Shadowbench plugin)");
  // Read the fixed prefix (size, magic, versions) before trusting anything else.
  if (d->struct_size < offsetof(SbPluginDescriptor, kind))
    return refuse("descriptor too short (" + std::to_string(d->struct_size) + " bytes)");
  if (d->magic != SB_PLUGIN_MAGIC) return refuse("descriptor has a wrong magic number");
  rec.abi_major = d->abi_major;
  rec.abi_minor = d->abi_minor;
  if (d->abi_major != SB_ABI_MAJOR)
    return refuse("built for ABI " + std::to_string(d->abi_major) + "." + std::to_string(d->abi_minor) +
                  ", this host speaks ABI " + std::to_string(SB_ABI_MAJOR) + ".x");
  if (d->abi_minor > SB_ABI_MINOR)
    return refuse("built for ABI 1." + std::to_string(d->abi_minor) + ", newer than this host's 1." +
                  std::to_string(SB_ABI_MINOR));
  if (d->struct_size < SB_PLUGIN_DESCRIPTOR_MIN_SIZE)
    return refuse("descriptor too short (" + std::to_string(d->struct_size) + " bytes, need " +
                  std::to_string(SB_PLUGIN_DESCRIPTOR_MIN_SIZE) + ")");
  const std::vector<Segment> segments = library_segments(handle);
  if (std::string why = descriptor_strings_problem(segments, d); !why.empty()) return refuse(std::move(why));
  if (!d->id) return refuse("descriptor has a null id");
  if (!valid_id(d->id)) return refuse(std::string("descriptor id '") + d->id + "' is not [a-z0-9_]{1,64}");
  rec.id = d->id;
  rec.name = d->name ? d->name : d->id;
  rec.version = d->version ? d->version : "";
  rec.description = d->description ? d->description : "";
  rec.kind = d->kind;
  if (d->kind < SB_KIND_OBJECT || d->kind > SB_KIND_SONIFIER)
    return refuse("unknown plugin kind " + std::to_string(d->kind));
  if (!d->create) return refuse("descriptor has no create function");
  if (!is_library_code(segments, reinterpret_cast<const void*>(d->create)))
    return refuse("descriptor's create function is not code in the library");
  if (const PluginRecord* other = find(rec.id))
    return refuse("duplicate id '" + rec.id + "', already loaded from " + other->path);
  rec.descriptor = d;
  rec.loaded = true;
  records_.push_back(std::move(rec));
}

const PluginRecord* PluginRegistry::reload(const std::string& source, std::string* error) {
  size_t old = records_.size();
  for (size_t i = 0; i < records_.size(); ++i)
    if (records_[i].loaded && records_[i].source() == source) old = i;
  if (old == records_.size()) {
    *error = source + ": no loaded plugin came from this file";
    return nullptr;
  }
  // A new name per reload: <tmp>/shadowbench-reload-<pid>/<stem>.<n>.so.
  static int serial = 0;
  std::error_code ec;
  const fs::path dir = fs::temp_directory_path(ec) / ("shadowbench-reload-" + std::to_string(::getpid()));
  fs::create_directories(dir, ec);
  const fs::path copy = dir / (fs::path(source).stem().string() + "." + std::to_string(++serial) + ".so");
  fs::copy_file(source, copy, fs::copy_options::overwrite_existing, ec);
  if (ec) {
    *error = source + ": cannot copy it for reloading: " + ec.message();
    return nullptr;
  }
  const std::string id = records_[old].id;
  records_[old].loaded = false;  // out of the way of the duplicate-id check
  load_file(copy.string());
  PluginRecord& fresh = records_.back();
  fresh.origin = source;
  if (fresh.loaded && fresh.id != id) {
    fresh.loaded = false;
    fresh.reason = "reloaded with id '" + fresh.id + "', not '" + id + "'";
  }
  if (!fresh.loaded) {
    records_[old].loaded = true;
    *error = source + ": reload refused: " + fresh.reason + " (the loaded version stays)";
    return nullptr;
  }
  records_[old].reason = "replaced by a reload of " + source;
  records_[old].descriptor = nullptr;
  return &fresh;
}

void PluginRegistry::disable_library(std::string_view path, std::string reason) {
  for (PluginRecord& r : records_) {
    if (r.loaded && r.path == path) {  // at most one: a second load of a path is a duplicate id
      r.loaded = false;
      r.reason = std::move(reason);
    }
  }
}

const PluginRecord* PluginRegistry::find(std::string_view id) const {
  for (const PluginRecord& r : records_)
    if (r.loaded && r.id == id) return &r;
  return nullptr;
}

std::vector<std::string> PluginRegistry::ids_of_kind(uint32_t kind) const {
  std::vector<std::string> ids;
  for (const PluginRecord& r : records_)
    if (r.loaded && r.kind == kind) ids.push_back(r.id);
  return ids;
}

std::vector<std::string> split_path_list(std::string_view list) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(':', start);
    if (end == std::string_view::npos) end = list.size();
    if (end > start) out.emplace_back(list.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

std::string installed_dir(const char* relative) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path dir = exe.parent_path().parent_path() / relative;
  return fs::is_directory(dir, ec) ? dir.string() : "";
}

std::vector<std::string> default_plugin_path() {
  // An installed host uses the plugins installed beside it, not the build tree's.
  const std::string installed = installed_dir("lib/shadowbench/plugins");
  std::vector<std::string> dirs{installed.empty() ? std::string(SB_BUILD_PLUGIN_DIR) : installed};
  if (const char* home = std::getenv("HOME")) dirs.push_back(std::string(home) + "/.local/share/shadowbench/plugins");
  return dirs;
}

}  // namespace sb::loader
