// Table-driven: every bad/NAME.toml must fail with exactly the diagnostics listed in
// bad/NAME.err, one per line, in order (file name in diagnostics: NAME.toml).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "config_support.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<std::string> corpus() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(CONFIG_CORPUS_DIR))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

class BadScene : public testing::TestWithParam<std::string> {};

TEST_P(BadScene, ReportsExactlyTheExpectedDiagnostics) {
  const fs::path dir = CONFIG_CORPUS_DIR;
  const std::string name = GetParam();
  ASSERT_TRUE(fs::exists(dir / (name + ".err"))) << "missing " << name << ".err";
  const auto expected = lines(read(dir / (name + ".err")));
  const auto got = config_test::errors(read(dir / (name + ".toml")), {}, name + ".toml");
  EXPECT_EQ(got, expected);
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadScene, testing::ValuesIn(corpus()),
                         [](const testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(BadSceneCorpus, HasAtLeastFifteenScenes) { EXPECT_GE(corpus().size(), 15u); }

}  // namespace
