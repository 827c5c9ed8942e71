// Every input the scene fuzzer ever crashed on (tests/fuzz/regressions/) replayed through
// the same harness, in the normal build: each must be accepted or rejected with a
// SceneError, nothing else.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz_harness.hpp"
#include "pelton/log.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<std::string> inputs() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(FUZZ_REGRESSION_DIR))
    if (e.is_regular_file() && e.path().filename() != "README.md") names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

pelton::Registry& registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class FuzzRegression : public testing::TestWithParam<std::string> {};

TEST_P(FuzzRegression, IsAcceptedOrRejectedWithASceneError) {
  pelton::set_log_level("off");
  const std::string text = read(fs::path(FUZZ_REGRESSION_DIR) / GetParam());
  try {
    (void)pelton_fuzz::run_one(text, registry());
  } catch (const std::exception& e) {
    FAIL() << "escaped: " << e.what();
  }
}

std::string test_name(const testing::TestParamInfo<std::string>& p) {
  std::string n = p.param;
  std::replace_if(n.begin(), n.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) == 0; }, '_');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Findings, FuzzRegression, testing::ValuesIn(inputs()), test_name);

}  // namespace
