// Writes that survive a crash or a full disk: fsync of files and directories, atomic replace,
// a free-space check before each append. Nothing here is HDF5's; the HDF5 writers use it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace grancyl::io::detail {

// Fails with WriteError("disk full") unless the file system holding `file` has `bytes` plus a
// margin free: incremental writers call it before each append so that HDF5 itself never hits
// ENOSPC.
void require_free_space(const std::filesystem::path& file, std::uintmax_t bytes);
// Writes bytes to a new file, fsyncs it; removes it and throws WriteError on any failure.
void write_bytes(const std::filesystem::path& file, const std::vector<char>& bytes);

// fsync a file or a directory; throws WriteError.
void sync_path(const std::filesystem::path& p, bool directory);
// Atomically replaces `target` by `tmp` (same directory) and makes the rename durable.
void durable_rename(const std::filesystem::path& tmp, const std::filesystem::path& target);

// Moves a damaged `file` to damaged_name(file) and, given a `replacement` (same directory), puts
// that at `file`. The damaged file is linked under its new name before the replacement is
// renamed over it, so at every moment of a crash `file` names the damaged file or its
// replacement, never nothing. Returns the damaged file's new name; throws WriteError, with
// `file` still the damaged file.
// "<file>.salvage.tmp": where a salvage writes its copy (grancyld lists no *.tmp as a run's
// artifact).
std::filesystem::path salvage_name(const std::filesystem::path& file);
std::filesystem::path set_damaged_aside(const std::filesystem::path& file,
                                        const std::filesystem::path* replacement = nullptr);

}  // namespace grancyl::io::detail
