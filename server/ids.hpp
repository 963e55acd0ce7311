// Names that arrive from clients: run ids and artifact names. Checked before any use, so
// that no request can reach outside <data-dir>/runs/<run-id>/.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace grancyl::server {

// [a-z0-9-]{1,64}. Empty if valid, else why not.
std::optional<std::string> check_run_id(std::string_view id);

// A relative path inside a run directory: '/'-separated components of [A-Za-z0-9._-]+, none
// "." or "..", no leading '/', at most 512 characters. Empty if valid, else why not.
std::optional<std::string> check_artifact_name(std::string_view name);

// A fresh run id derived from the scene name ("table1-top" -> "table1-top-3f9a0c1e").
std::string make_run_id(std::string_view scene_name);

// Lower-case hex of bytes.
std::string to_hex(std::string_view bytes);

}  // namespace grancyl::server
