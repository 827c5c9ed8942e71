// The hostile scene corpus (tests/hostile/cases.txt): every case goes through the real
// `pelton check` and `pelton run` binaries and must end in exit code 2, without a signal
// and without running anything, with every stderr line a positioned diagnostic
// (`FILE:LINE:COL: error: ...`, or `FILE: error: ...` for a file that cannot be read) and
// the case's expected message among them.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Case {
  std::string name;      ///< file under scenes/, or @NAME for a case made at run time
  std::string expected;  ///< what follows the file name in one diagnostic line
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<Case> cases() {
  std::vector<Case> out;
  std::istringstream in(read(fs::path(HOSTILE_DIR) / "cases.txt"));
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto bar = line.find(" | ");
    if (bar == std::string::npos) continue;
    out.push_back({line.substr(0, bar), line.substr(bar + 3)});
  }
  return out;
}

fs::path work_dir() {
  static const fs::path d = [] {
    const auto p = fs::temp_directory_path() / ("pelton_hostile_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

/// Scene files that cannot live in the repository: made here on first use.
fs::path generated(const std::string& name) {
  const fs::path p = work_dir() / name.substr(1);
  if (fs::exists(fs::symlink_status(p))) return p;
  const std::string scene = "[run]\nend_time = 1.0e-5\n\n[initial]\ntype = \"uniform\"\n\n";
  if (name == "@directory.toml") {
    fs::create_directories(p);
  } else if (name == "@missing.toml") {
    // nothing: the file does not exist
  } else if (name == "@unreadable.toml") {
    std::ofstream(p) << scene;
    fs::permissions(p, fs::perms::none);
    // root reads any file whatever its mode: there, a dangling symlink stands in.
    if (std::ifstream(p).good()) {
      fs::remove(p);
      fs::create_symlink(work_dir() / "no_such_target.toml", p);
    }
  } else if (name == "@oversize.toml") {
    std::ofstream out(p, std::ios::binary);
    out << scene << "# ";
    const std::string filler(1 << 20, 'x');
    for (int i = 0; i < 17; ++i) out << filler;
    out << "\n";
  } else if (name == "@long_key.toml") {
    std::ofstream(p) << "[run]\nend_time = 1.0e-5\n" << std::string(200000, 'k') << " = 1\n";
  } else if (name == "@long_string.toml") {
    std::ofstream(p) << scene << "[domains.sph]\nsolver = \"" << std::string(200000, 's') << "\"\n";
  } else if (name == "@huge_array.toml") {
    std::ofstream out(p);
    out << "[run]\nend_time = 1.0e-5\n\n[fluid]\ngravity = [";
    for (int i = 0; i < 200000; ++i) out << (i ? ", " : "") << "0.0";
    out << "]\n";
  } else if (name == "@many_errors.toml") {
    std::ofstream out(p);
    out << scene;
    for (int i = 0; i < 5000; ++i) out << "[domains.d" << i << "]\nsolver = \"sph-ale\"\nparticles = -" << i << "\n";
  } else {
    ADD_FAILURE() << "unknown generated case " << name;
  }
  return p;
}

fs::path scene_path(const std::string& name) {
  if (name == "@not_a_directory.toml") {
    // A path through a regular file: ENOTDIR.
    std::ofstream(work_dir() / "plain_file") << "x";
    return work_dir() / "plain_file" / "scene.toml";
  }
  if (name[0] == '@') return generated(name);
  return fs::path(HOSTILE_DIR) / "scenes" / name;
}

struct Result {
  bool signaled = false;
  int signal = 0;
  int code = -1;
  bool timed_out = false;
  std::string err;
};

/// Runs the pelton binary with stdin closed and stderr captured; stdout is discarded.
Result pelton(const std::vector<std::string>& args) {
  const fs::path err_file = work_dir() / ("stderr_" + std::to_string(::getpid()) + ".txt");
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int null = ::open("/dev/null", O_RDWR);
    if (fd < 0 || null < 0) ::_exit(127);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::dup2(fd, 2);
    ::setenv("PELTON_PLUGIN_PATH", "", 1);
    std::vector<char*> argv;
    std::string bin = PELTON_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  Result r;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (true) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) return r;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      r.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  r.signaled = WIFSIGNALED(status);
  if (r.signaled) r.signal = WTERMSIG(status);
  if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
  r.err = read(err_file);
  return r;
}

/// `FILE:LINE:COL: error: ...`, `FILE: error: ...` or the closing count. Not std::regex:
/// its recursive matcher overflows the stack on the 200 000-character lines of some cases.
bool positioned(const std::string& line, const std::string& file) {
  const auto digits = [&](std::size_t& i) {
    const std::size_t start = i;
    while (i < line.size() && std::isdigit(static_cast<unsigned char>(line[i]))) ++i;
    return i > start;
  };
  std::size_t i = 0;
  if (digits(i)) {
    const std::string_view rest = std::string_view(line).substr(i);
    return rest == " error in scene; nothing was run" || rest == " errors in scene; nothing was run";
  }
  if (line.compare(0, file.size(), file) != 0) return false;
  i = file.size();
  if (line.compare(i, 1, ":") == 0 && i + 1 < line.size() && std::isdigit(static_cast<unsigned char>(line[i + 1]))) {
    ++i;
    if (!digits(i) || line.compare(i, 1, ":") != 0) return false;
    ++i;
    if (!digits(i)) return false;
  }
  return line.compare(i, 9, ": error: ") == 0;
}

std::string head(const std::string& s, std::size_t n = 3000) { return s.size() > n ? s.substr(0, n) + "\n[...]" : s; }

class HostileScene : public testing::TestWithParam<Case> {
 protected:
  void expect_refused(const std::string& command) {
    const Case& c = GetParam();
    const std::string file = scene_path(c.name).string();
    const fs::path out = work_dir() / ("out_" + c.name.substr(c.name[0] == '@' ? 1 : 0));
    std::vector<std::string> args{command, file};
    if (command == "run") args.insert(args.end(), {"--no-progress", "--output", out.string()});
    const Result r = pelton(args);
    const std::string what = "pelton " + command + " " + c.name;
    ASSERT_FALSE(r.timed_out) << what << " did not finish within 60 s";
    ASSERT_FALSE(r.signaled) << what << " was killed by signal " << r.signal << " (" << ::strsignal(r.signal)
                             << ")\n" << head(r.err);
    EXPECT_EQ(r.code, 2) << what << "\n" << head(r.err);
    EXPECT_NE(r.err.find(file + c.expected), std::string::npos)
        << what << ": expected a line containing\n  " << file << c.expected << "\ngot\n" << head(r.err);
    // Every line is positioned (or the closing count); nothing else leaks out.
    std::istringstream in(r.err);
    std::size_t lines = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.empty()) continue;
      ++lines;
      EXPECT_TRUE(positioned(line, file)) << what << ": line not positioned:\n  " << head(line, 300);
    }
    EXPECT_GE(lines, 2u) << what << "\n" << head(r.err);
    if (command == "run") {
      EXPECT_FALSE(fs::exists(out)) << what << " wrote " << out;
    }
  }
};

TEST_P(HostileScene, CheckExitsTwoWithAPositionedError) { expect_refused("check"); }
TEST_P(HostileScene, RunExitsTwoWithAPositionedErrorAndRunsNothing) { expect_refused("run"); }

std::string case_name(const testing::TestParamInfo<Case>& p) {
  std::string n = p.param.name;
  if (n[0] == '@') n = "generated_" + n.substr(1);
  if (n.ends_with(".toml")) n.resize(n.size() - 5);
  std::replace_if(n.begin(), n.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) == 0; }, '_');
  return n;
}

/// The generated files (one folder per test process) go when the process ends.
class CleanUp : public testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(work_dir(), ec);
  }
};
const testing::Environment* const clean_up = testing::AddGlobalTestEnvironment(new CleanUp);

INSTANTIATE_TEST_SUITE_P(Corpus, HostileScene, testing::ValuesIn(cases()), case_name);

/// Hostile `--set` arguments on a valid seed scene: exit 2 with a `--set` diagnostic.
TEST(HostileOverride, EveryBadOverrideExitsTwoWithItsDiagnostic) {
  const std::string scene = std::string(PELTON_SOURCE_DIR) + "/share/scenes/shock_tube_coupled.toml";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"run.cfl=\xff\xfe", "--set run.cfl: error: cannot set run.cfl: the value is not valid TOML text: "},
      {"run.cfl", "--set: error: override 'run.cfl' has no '='; expected KEY=VALUE"},
      {"=1", "--set: error: override '=1' has an empty key; expected KEY=VALUE"},
      {"run..cfl=1", "--set: error: override key 'run..cfl' has an empty part"},
      {"d\xc3\xa9.x=1", "--set: error: override key 'd\xc3\xa9.x': 'd\xc3\xa9' may only contain letters"},
      {"run.end_time.x=1", "--set run.end_time.x: error: cannot set run.end_time.x: run.end_time is float"},
      {"domains.sph.particles=1000000000000", "--set domains.sph.particles: error: domains.sph.particles = 1000000000000 needs about "},
      {"domains.fv.cells=nan", "--set domains.fv.cells: error: domains.fv.cells = nan: expected an integer"},
      {"domains.fv.region=[0.6, 0.4]", "--set domains.fv.region: error: domains.fv.region = [0.6, 0.4] must have lower < upper"},
      {"fluid.rho0=1e308", "--set fluid.rho0: error: fluid: the Tait stiffness B"},
      {"domains=[]", "--set domains: error: domains: expected a table of named domains, got array []"},
  };
  for (const auto& [arg, expected] : cases) {
    for (const char* command : {"check", "run"}) {
      std::vector<std::string> args{command, scene, "--set", arg};
      const fs::path out = work_dir() / "override_out";
      if (std::string_view(command) == "run") args.insert(args.end(), {"--no-progress", "--output", out.string()});
      const Result r = pelton(args);
      const std::string what = std::string("pelton ") + command + " --set " + arg;
      ASSERT_FALSE(r.signaled) << what << " was killed by signal " << r.signal;
      EXPECT_EQ(r.code, 2) << what << "\n" << head(r.err);
      EXPECT_NE(r.err.find(expected), std::string::npos) << what << ": expected\n  " << expected << "\ngot\n" << head(r.err);
      EXPECT_FALSE(fs::exists(out)) << what;
    }
  }
}

TEST(HostileCorpus, HasAtLeastFortyCasesAndEveryFileIsListed) {
  const auto all = cases();
  EXPECT_GE(all.size(), 40u);
  for (const auto& e : fs::directory_iterator(fs::path(HOSTILE_DIR) / "scenes")) {
    const std::string n = e.path().filename().string();
    EXPECT_TRUE(std::any_of(all.begin(), all.end(), [&](const Case& c) { return c.name == n; }))
        << n << " is not listed in cases.txt";
  }
}

}  // namespace
