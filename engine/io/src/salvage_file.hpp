// The steps every salvage takes (grancyl/io/salvage.hpp): read what can be read of a damaged
// file, copy it into "<file>.salvage.tmp", then set the damaged file aside with the copy in its
// place (set_damaged_aside).
#pragma once

#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>

#include "durable_write.hpp"
#include "grancyl/io/errors.hpp"
#include "grancyl/io/salvage.hpp"

namespace grancyl::io::detail {

// open() reads the damaged file as an Old (FileFormatError: nothing readable); copy(old, tmp,
// report) writes the copy and sets report.found, kept and, when it stops early, stopped. A
// copy that fails (no room) leaves only the move aside.
template <class Old, class Open, class Copy>
SalvageReport salvage_file(const std::filesystem::path& path, Open open, Copy copy) {
  SalvageReport report;
  report.original = path.filename().string();
  std::optional<Old> old;
  try {
    old.emplace(open());
  } catch (const FileUnavailable&) {
    throw;  // held open elsewhere, or its permissions: not damaged, not ours to move
  } catch (const FileFormatError& e) {
    report.stopped = e.what();
  }
  const std::filesystem::path tmp = salvage_name(path);
  std::error_code ec;
  std::filesystem::remove(tmp, ec);  // left by a salvage a crash cut short
  if (old) {
    try {
      copy(*old, tmp, report);
    } catch (const std::exception& e) {
      std::filesystem::remove(tmp, ec);
      report.kept = 0;
      report.stopped = std::string("the copy failed: ") + e.what();
    }
  }
  old.reset();  // closes the damaged file before it is moved
  report.aside = set_damaged_aside(path, report.kept > 0 ? &tmp : nullptr);
  return report;
}

}  // namespace grancyl::io::detail
