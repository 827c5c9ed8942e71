// libFuzzer target over the scene parser, the override parser and the validator (with the
// real plugins, so that every solver's schema and check run). See .ci/fuzz.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_harness.hpp"
#include "pelton/log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Built once and kept: plugins are loaded on first use and stay mapped.
  static pelton::Registry* registry = [] {
    pelton::set_log_level("off");
    return new pelton::Registry({PELTON_FUZZ_PLUGIN_DIR});
  }();
  pelton_fuzz::run_one(std::string_view(reinterpret_cast<const char*>(data), size), *registry);
  return 0;
}
