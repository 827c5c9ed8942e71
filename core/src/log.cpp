#include "pelton/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace pelton {

spdlog::logger& log() {
  // Logs go to stderr so that stdout stays machine-readable (plugins lists, check output).
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::stderr_color_mt("pelton");
    l->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    l->set_level(spdlog::level::info);
    return l;
  }();
  return *logger;
}

bool set_log_level(std::string_view level) {
  const auto l = spdlog::level::from_str(std::string(level));
  if (l == spdlog::level::off && level != "off") return false;
  log().set_level(l);
  return true;
}

}  // namespace pelton
