#pragma once
// The framework's logger ("pelton"), shared by the host and every plugin: spdlog is a
// shared library here and the logger lives in libpelton_core.
#include <spdlog/spdlog.h>

namespace pelton {

spdlog::logger& log();
/// "trace", "debug", "info", "warn", "error", "off"; returns false for an unknown level.
bool set_log_level(std::string_view level);

}  // namespace pelton
