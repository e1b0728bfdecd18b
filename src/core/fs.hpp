// File-system helpers: whole-file reads with clear errors, and atomic writes (temp file + rename).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace motionlab {

// Reads a whole regular file; InputError naming the path if it is missing, a directory or unreadable.
std::string read_file(const std::filesystem::path& path);

// Writes `bytes` to `path` atomically: a reader sees the old file or the new one, never a partial one.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace motionlab
