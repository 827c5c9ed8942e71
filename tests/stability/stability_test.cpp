// Hard scenes of share/scenes/stability/ through the `pelton` binary: a cavitating run stops
// with exit 3 and a diagnostic naming step, time, domain, point, position and state, while
// everything written before the failure survives with finite values; a strong shock
// completes with its mass conserved and its momentum changed by the boundary impulse only.
// The DISABLED_ tests are solver problems found by the stability study (docs/stability.md).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kStability = fs::path(PELTON_SOURCE_DIR) / "share" / "scenes" / "stability";

struct RunOutput {
  int exit_code = -1;
  std::string log;  ///< stderr and stdout
  fs::path dir;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// `pelton run SCENE --output DIR --set ...`, its output captured in DIR/../NAME.log.
RunOutput pelton_run(const std::string& name, const fs::path& scene, const std::vector<std::string>& sets) {
  RunOutput r;
  const fs::path base = fs::temp_directory_path() / ("pelton_stability_" + std::to_string(::getpid()));
  fs::create_directories(base);
  r.dir = base / name;
  fs::remove_all(r.dir);
  const fs::path log = base / (name + ".log");
  std::string cmd = "PELTON_PLUGIN_PATH= '" + std::string(PELTON_BINARY) + "' run '" + scene.string() + "' --output '" +
                    r.dir.string() + "'";
  for (const auto& s : sets) cmd += " --set '" + s + "'";
  cmd += " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.log = slurp(log);
  return r;
}

nlohmann::json summary(const RunOutput& r) { return nlohmann::json::parse(slurp(r.dir / "summary.json")); }

/// Rows of a samples CSV (x, rho, u, p, domain, weight); numbers are checked finite.
struct Profile {
  std::size_t rows = 0, non_finite = 0;
  double min_rho = INFINITY;
};

Profile read_profile(const fs::path& p) {
  Profile out;
  std::ifstream in(p);
  std::string line;
  if (!std::getline(in, line)) return out;
  std::vector<std::string> header;
  {
    std::stringstream h(line);
    std::string f;
    while (std::getline(h, f, ',')) header.push_back(f);
  }
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string f;
    for (std::size_t k = 0; std::getline(s, f, ','); ++k) {
      if (k >= header.size() || header[k] == "domain") continue;
      const double v = std::strtod(f.c_str(), nullptr);
      if (!std::isfinite(v)) ++out.non_finite;
      if (header[k] == "rho") out.min_rho = std::min(out.min_rho, v);
    }
    ++out.rows;
  }
  return out;
}

std::string profile_name(std::size_t k) {
  std::string digits = std::to_string(k);
  return "profile_" + std::string(digits.size() < 4 ? 4 - digits.size() : 0, '0') + digits + ".csv";
}

constexpr double kRho0 = 1000.0, kC0 = 1450.0, kGamma = 7.0;
const double kB = kRho0 * kC0 * kC0 / kGamma;  // Tait stiffness of the stability scenes

}  // namespace

// Beyond the vacuum threshold (u_R - u_L = 1200 > 2 (c_L + c_R) / (gamma - 1) = 966.7 m/s)
// the Roe solver keeps going until a density falls below the model's vacuum (1 % of rho0),
// 20 steps in: the run stops there, and the snapshots written before (run.output_every)
// and the last good state remain.
TEST(Cavitation, StopsWithExitThreeAndKeepsTheOutputsWrittenBeforeTheFailure) {
  const double every = 2.0e-6;
  const RunOutput r = pelton_run("cavitation_roe", kStability / "cavitation_fv.toml",
                           {"domains.fv.riemann.type=roe", "run.output_every=2.0e-6"});
  ASSERT_EQ(r.exit_code, 3) << r.log;
  // The diagnostic on stderr names what, domain, step, time, point, position and state.
  EXPECT_NE(r.log.find("numerical failure: vacuum (cavitation): density below 1 % of rho0 in domain 'fv' at step "),
            std::string::npos)
      << r.log;
  for (const char* part : {", t = ", " s: point ", " at x = (", "), rho = ", ", v = ("})
    EXPECT_NE(r.log.find(part), std::string::npos) << part << "\n" << r.log;

  const auto j = summary(r);
  EXPECT_EQ(j["status"], "failed");
  const auto& f = j["failure"];
  EXPECT_EQ(f["domain"], "fv");
  EXPECT_EQ(f["what"], "vacuum (cavitation): density below 1 % of rho0");
  const auto step = f["step"].get<std::size_t>();
  const double t_fail = f["time"].get<double>();
  EXPECT_GT(step, 10u) << "the failure is expected well into the run";
  EXPECT_GT(t_fail, 0.0);
  EXPECT_LT(f["rho"].get<double>(), 0.01 * kRho0);
  // Where the vacuum opens: within a few cells of x0 = 0.5.
  EXPECT_NEAR(f["x"][0].get<double>(), 0.5, 0.02);
  EXPECT_EQ(f["final_csv_is_last_good_state"], true);
  EXPECT_DOUBLE_EQ(f["last_good_time"].get<double>(), j["end_time"].get<double>());
  EXPECT_TRUE(fs::is_regular_file(r.dir / "failed_state.csv"));

  // Every snapshot due before the last good time was written, and is finite.
  const auto due = static_cast<std::size_t>(std::floor(j["end_time"].get<double>() / every * (1 + 1e-9)));
  ASSERT_GE(due, 3u);
  for (std::size_t k = 0; k < due; ++k) {
    const std::string name = profile_name(k);
    ASSERT_TRUE(fs::is_regular_file(r.dir / name)) << name;
    const Profile p = read_profile(r.dir / name);
    EXPECT_EQ(p.rows, 400u) << name;
    EXPECT_EQ(p.non_finite, 0u) << name;
    EXPECT_GT(p.min_rho, 0.0) << name;
  }
  EXPECT_FALSE(fs::exists(r.dir / profile_name(due))) << "no snapshot after the last good state";
  // final.csv: the last good state, finite, with positive densities.
  const Profile fin = read_profile(r.dir / "final.csv");
  EXPECT_EQ(fin.rows, 400u);
  EXPECT_EQ(fin.non_finite, 0u);
  EXPECT_GT(fin.min_rho, 0.0);
}

// The exact solver (which does not run through vacuum) recognises the same data at once:
// vacuum in the first Riemann problem at the centre face, step 0; final.csv is the initial
// state. (The default linearized solver runs through vacuum with the HLL flux since it
// must not stop grid-scale jumps in strong fans: it stops like HLL, below.)
TEST(Cavitation, ExactSolverReportsVacuumAtTheCentreFaceAtStepZero) {
  const RunOutput r = pelton_run("cavitation_exact", kStability / "cavitation_fv.toml", {"domains.fv.riemann.type=exact"});
  ASSERT_EQ(r.exit_code, 3) << r.log;
  EXPECT_NE(r.log.find("vacuum in Riemann problem"), std::string::npos) << r.log;
  const auto j = summary(r);
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["steps"], 0);
  EXPECT_EQ(j["failure"]["step"], 0);
  EXPECT_NEAR(j["failure"]["x"][0].get<double>(), 0.5, 1e-2);
  EXPECT_EQ(j["reference"], "none (vacuum)");
  const Profile fin = read_profile(r.dir / "final.csv");
  EXPECT_EQ(fin.non_finite, 0u);
  EXPECT_DOUBLE_EQ(fin.min_rho, 1000.0);  // rolled back to the initial state
}

// Density ratio 2 (p_L = B (2^7 - 1) = 38 GPa): completes, finite, mass conserved to
// rounding (no flux through the transmissive ends while the fluid there is at rest), and
// the momentum changes by exactly the boundary impulse p_L t (drift = p_L t / (M c0)).
TEST(StrongShock, DensityRatioTwoCompletesConservingMassWithTheBoundaryImpulseAsOnlyMomentumChange) {
  const RunOutput r = pelton_run("strong_shock_2", kStability / "strong_shock_2_fv.toml", {});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  const auto j = summary(r);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["reference"], "exact-riemann");
  EXPECT_LT(std::abs(j["conservation"]["mass_drift"].get<double>()), 1e-12);
  const double t = j["end_time"].get<double>();
  const double p_left = kB * (std::pow(2.0, kGamma) - 1.0);
  const double mass = j["conservation"]["mass_initial"].get<double>();
  EXPECT_NEAR(mass, 0.5 * 2000.0 + 0.5 * 1000.0, 1e-9 * mass);
  const double expected = p_left * t / (mass * kC0);
  EXPECT_NEAR(j["conservation"]["momentum_drift"].get<double>(), expected, 1e-3 * expected);
  // Shock-capturing accuracy on 400 cells: L1(rho) below 1 % of the density jump.
  EXPECT_LT(j["errors"]["rho"]["L1"].get<double>(), 0.01 * 1000.0);
  const Profile fin = read_profile(r.dir / "final.csv");
  EXPECT_EQ(fin.non_finite, 0u);
  EXPECT_GE(fin.min_rho, 1000.0 * (1 - 1e-9));  // nothing below the undisturbed right state
}

// ---- Solver problems found by the stability study (not fixed here; see docs/stability.md) --

// docs/theory.md §4.8: vacuum "must be detected and reported". HLL and Rusanov keep rho > 0
// (positivity-preserving) and used to run through the cavitating data to the end time with
// densities of a few kg/m^3 (p within 1e-17 B of -B); the solvers' state check now stops
// them at the model's vacuum, rho < 1 % of rho0.
TEST(SolverProblems, HllRusanovAndLinearizedStopWithADiagnosticOnCavitatingData) {
  for (const char* rs : {"hll", "rusanov", "linearized"}) {
    const RunOutput r = pelton_run(std::string("cavitation_") + rs, kStability / "cavitation_fv.toml",
                             {std::string("domains.fv.riemann.type=") + rs});
    EXPECT_EQ(r.exit_code, 3) << rs << ": cavitation not reported\n" << r.log;
    EXPECT_NE(r.log.find("vacuum (cavitation): density below 1 % of rho0 in domain 'fv'"), std::string::npos)
        << rs << "\n" << r.log;
  }
}

// SPH-ALE, Lagrangian, transmissive faces: a uniform flow at 500 m/s (Mach 0.34) must stay
// uniform (Eulerian particles keep it to 1e-13). With the transport ramp at open faces
// (open_boundaries = "ramp", docs/theory.md §2.4) the particles pile up at the outflow face
// and thin out at the inflow face: with the linearized solver it stopped at step 35 with
// "vacuum in Riemann problem" at x = 0.987, with HLL it completed with rho down to 267.
// With open-boundary buffers (§2.10, ADR 0011) particles cross the faces and the flow stays
// uniform: rho within 1e-6 of 1000 in every particle.
TEST(SolverProblems, SphUniformFlowThroughTransmissiveFacesStaysUniform) {
  for (const char* rs : {"linearized", "hll"}) {
    const RunOutput r = pelton_run(std::string("sph_uniform_flow_") + rs, kStability / "colliding_shocks_sph.toml",
                                   {"domains.sph.transport=lagrangian", "domains.sph.open_boundaries=buffer",
                                    std::string("domains.sph.riemann.type=") + rs,
                                    "initial={ type = \"uniform\", rho = 1000.0, u = 500.0 }"});
    EXPECT_EQ(r.exit_code, 0) << rs << "\n" << r.log;
    const Profile fin = read_profile(r.dir / "final.csv");
    EXPECT_NEAR(static_cast<double>(fin.rows), 400.0, 1.0) << rs;  // as many came in as went out
    EXPECT_NEAR(fin.min_rho, 1000.0, 1e-3) << rs;
  }
}

// The linearized (acoustic) solver used to report vacuum whenever its star pressure fell
// below -B, i.e. for u_R - u_L > 2 c0 / gamma = 414 m/s at rho0: at 43 % of the true vacuum
// threshold (966.7 m/s). Two rarefactions at 90 % of the threshold (exact rho* = 464, no
// vacuum) stopped at step 0. It now switches to the two-rarefaction solution there
// (docs/theory.md §4.2) and completes, with an error of the order of HLL's.
// Roe's linearisation is not positively conservative: at 90 % of the vacuum threshold
// SPH-ALE with Roe used to end in a non-finite state at step 40 (densities down to 10
// kg/m^3 before). Blended into HLL where its intermediate density falls below half the
// side density (docs/theory.md §4.6), both solvers complete with densities well above 0.
TEST(SolverProblems, RoeKeepsDensitiesPositiveInRarefactionsAtNinetyPercentOfVacuum) {
  for (const auto& [scene, domain] : {std::pair{"rarefaction_90_fv.toml", "fv"}, std::pair{"rarefaction_90_sph.toml", "sph"}}) {
    const RunOutput r = pelton_run(std::string("rarefaction_90_roe_") + domain, kStability / scene,
                                   {std::string("domains.") + domain + ".riemann.type=roe"});
    ASSERT_EQ(r.exit_code, 0) << scene << "\n" << r.log;
    EXPECT_GT(read_profile(r.dir / "final.csv").min_rho, 100.0) << scene;  // exact rho* = 464
  }
}

TEST(SolverProblems, LinearizedSolverRunsRarefactionsAtNinetyPercentOfVacuum) {
  const RunOutput r = pelton_run("rarefaction_90_linearized", kStability / "rarefaction_90_fv.toml", {});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  const RunOutput h = pelton_run("rarefaction_90_hll", kStability / "rarefaction_90_fv.toml", {"domains.fv.riemann.type=hll"});
  ASSERT_EQ(h.exit_code, 0) << h.log;
  const double l1 = summary(r)["errors"]["rho"]["L1"].get<double>(), l1_hll = summary(h)["errors"]["rho"]["L1"].get<double>();
  EXPECT_LT(l1, 2.0 * l1_hll) << "linearized " << l1 << ", hll " << l1_hll;
  EXPECT_GT(read_profile(r.dir / "final.csv").min_rho, 300.0);  // exact rho* = 464, minus smearing
}
