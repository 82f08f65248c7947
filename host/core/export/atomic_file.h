// Atomic file replacement: the reader of `path` sees the old file or the whole new one.
#pragma once

#include <string>

namespace sb::core {

// Writes bytes to a temporary file `.NAME.tmpXXXXXX` beside path, fsyncs it, gives it
// mode 0644, renames it over path and fsyncs the folder. On failure returns false, sets
// *error to a sentence naming path, and leaves any existing file untouched.
//
// A save that is killed leaves its temporary file behind; each save first removes the
// temporary files of the same name that are older than this process and that no live
// process holds (a writer holds an flock on its temporary file until the rename).
bool write_file_atomic(const std::string& path, const std::string& bytes, std::string* error);

}  // namespace sb::core
