// The run loop and the run summary.
#include "pelton/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "pelton/log.hpp"
#include "pelton/output.hpp"
#include "pelton/version.hpp"

namespace pelton {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

nlohmann::json norms_json(const ErrorNorms& n) { return {{"L1", n.L1}, {"L2", n.L2}, {"Linf", n.Linf}}; }

nlohmann::json failure_json(const StepFailure& f, std::size_t step, Real t) {
  const auto& x = f.failure;
  return {{"domain", f.domain}, {"what", x.what}, {"step", step},      {"time", t},
          {"index", x.index},   {"x", x.x},       {"rho", x.rho},      {"v", x.v}};
}

std::string describe_failure(const StepFailure& f, std::size_t step, Real t) {
  const auto& x = f.failure;
  return fmt::format("{} in domain '{}' at step {}, t = {:.6g} s: point {} at x = ({:.6g}, {:.6g}, {:.6g}), "
                     "rho = {:.6g}, v = ({:.6g}, {:.6g}, {:.6g})",
                     x.what, f.domain, step, t, x.index, x.x[0], x.x[1], x.x[2], x.rho, x.v[0], x.v[1], x.v[2]);
}

}  // namespace

void error_norms(const std::vector<std::pair<std::string, Samples>>& samples, const ReferenceSolution& ref,
                 Real t, const Tait& eos, ErrorNorms& rho, ErrorNorms& u, ErrorNorms& p) {
  Real wsum = 0;
  rho = u = p = ErrorNorms{};
  std::array<Real, 3> vref{0, 0, 0};
  for (const auto& [name, s] : samples) {
    const auto dim = static_cast<std::size_t>(s.dim);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Real w = s.weight[i];
      if (!(w > 0)) continue;
      Real rr = 0;
      ref(&s.x[i * dim], t, rr, vref.data());
      const Real er = std::abs(s.rho[i] - rr);
      const Real eu = std::abs(s.v[i * dim] - vref[0]);
      const Real ep = std::abs(s.p[i] - eos.pressure(rr));
      wsum += w;
      rho.L1 += w * er, u.L1 += w * eu, p.L1 += w * ep;
      rho.L2 += w * er * er, u.L2 += w * eu * eu, p.L2 += w * ep * ep;
      rho.Linf = std::max(rho.Linf, er), u.Linf = std::max(u.Linf, eu), p.Linf = std::max(p.Linf, ep);
    }
  }
  if (wsum > 0) {
    for (ErrorNorms* n : {&rho, &u, &p}) {
      n->L1 /= wsum;
      n->L2 = std::sqrt(n->L2 / wsum);
    }
  }
}

Simulation::Simulation(const Scene& scene, Registry& registry)
    : scene_(scene), registry_(registry), ctx_(scene.context()) {
  ctx_.create = [this](Category c, const Params& p) { return registry_.create(c, p, ctx_); };
  for (const auto& name : scene.domain_names()) {
    Context dctx = ctx_;
    dctx.domain_name = name;
    dctx.create = [this, dctx_name = name](Category c, const Params& p) {
      Context sub = ctx_;
      sub.domain_name = dctx_name;
      return registry_.create(c, p, sub);
    };
    domains_.emplace_back(name, registry.create<Domain>(scene.domain(name), dctx));
  }
  if (domains_.size() > 1) {
    const Params cp = scene.coupling();
    interpolator_ = registry.create<Interpolator>(cp.sub("interpolator"), ctx_);
    std::vector<std::pair<std::string, Domain*>> ptrs;
    for (auto& [n, d] : domains_) ptrs.emplace_back(n, d.get());
    coupling_ = std::make_unique<CouplingManager>(cp, std::move(ptrs), interpolator_, ctx_);
  }
}

Simulation::~Simulation() {
  // The coupling manager refers to the domains and the interpolator: it goes first.
  coupling_.reset();
}

std::vector<std::pair<std::string, Samples>> Simulation::samples() const {
  std::vector<std::pair<std::string, Samples>> out;
  for (const auto& [n, d] : domains_) out.emplace_back(n, coupling_ ? coupling_->samples(n) : d->samples());
  return out;
}

Totals Simulation::totals() const {
  if (coupling_) return coupling_->totals();
  Totals t;
  for (const auto& [n, d] : domains_) {
    const Totals x = d->totals();
    t.mass += x.mass;
    for (int k = 0; k < 3; ++k) t.momentum[static_cast<std::size_t>(k)] += x.momentum[static_cast<std::size_t>(k)];
  }
  return t;
}

RunResult Simulation::run(const RunOptions& opt) {
  const Params run = scene_.run();
  const Real end_time = run.real("end_time");
  const Real cfl = run.real("cfl");
  const auto max_steps = static_cast<std::size_t>(run.integer("max_steps"));
  const Real output_every = run.real("output_every");
  Integrator integrator(*time_scheme_from_string(run.string("integrator")));

  std::vector<Domain*> ptrs;
  std::vector<std::string> names;
  for (auto& [n, d] : domains_) {
    ptrs.push_back(d.get());
    names.push_back(n);
  }
  if (opt.write_files) std::filesystem::create_directories(opt.output_dir);

  RunResult r;
  for (auto* d : ptrs) r.points += d->points();
  const Totals t0 = totals();
  const auto start = Clock::now();
  auto last_progress = start;
  Real t = 0;
  std::size_t snapshot = 0;
  Real next_output = output_every > 0 ? output_every : std::numeric_limits<Real>::infinity();
  const Real t_tol = 1e-12 * end_time;

  auto write_profile = [&](const std::string& file) {
    if (opt.write_files) write_file_atomic(opt.output_dir / file, samples_csv(samples(), ctx_.eos));
  };
  for (const auto& [n, d] : domains_)
    if (auto f = d->check()) r.failure = StepFailure{n, *f};

  // State vectors at the start of the current step: a failing step is rolled back to
  // them, so that final.csv holds the last good state and nothing already computed is lost.
  std::vector<std::vector<Real>> last_good(ptrs.size());
  Real t_good = 0;
  auto save_good = [&] {
    for (std::size_t k = 0; k < ptrs.size(); ++k) {
      const auto u = ptrs[k]->state();
      last_good[k].assign(u.begin(), u.end());
    }
    t_good = t;
  };
  save_good();

  while (!r.failure && t < end_time - t_tol) {
    if (r.steps >= max_steps) {
      r.failure = StepFailure{"", Failure{fmt::format("run.max_steps = {} reached before end_time", max_steps)}};
      break;
    }
    Real dt = std::numeric_limits<Real>::infinity();
    if (coupling_) {
      dt = coupling_->stable_dt(cfl);
    } else {
      for (auto* d : ptrs) dt = std::min(dt, d->stable_dt(cfl));
    }
    if (!(dt > 0) || !std::isfinite(dt)) {
      r.failure = StepFailure{"", Failure{fmt::format("time step collapsed (dt = {})", dt)}};
      break;
    }
    dt = std::min(dt, end_time - t);
    std::optional<StepFailure> f =
        coupling_ ? coupling_->advance(integrator, t, dt, cfl) : integrator.step(ptrs, names, t, dt);
    if (f) {
      r.failure = f;
      break;
    }
    t += dt;
    ++r.steps;
    for (std::size_t k = 0; k < ptrs.size() && !r.failure; ++k) {
      ptrs[k]->end_step(t);
      if (auto bad = ptrs[k]->check()) r.failure = StepFailure{names[k], *bad};
    }
    if (r.failure) break;
    save_good();
    if (t >= next_output - t_tol) {
      write_profile(fmt::format("profile_{:04d}.csv", snapshot++));
      next_output += output_every;
    }
    if (opt.progress && seconds_since(last_progress) > 2.0) {
      last_progress = Clock::now();
      const double el = seconds_since(start);
      const double eta = t > 0 ? el * (end_time - t) / t : 0.0;
      log().info("t = {:.4g} s ({:.1f} %), step {}, dt = {:.3g} s, elapsed {:.1f} s, ETA {:.1f} s", t,
                 100.0 * t / end_time, r.steps, dt, el, eta);
    }
  }
  r.wall_time_s = seconds_since(start);
  r.end_time = t;
  r.failure_time = t;
  r.exit_code = r.failure ? 3 : 0;
  if (r.failure) log().error("numerical failure: {}", describe_failure(*r.failure, r.steps, t));

  bool rolled_back = false;
  if (r.failure) {
    // Keep the failed state for diagnosis, then roll back to the last good one.
    if (opt.write_files) {
      try {
        write_file_atomic(opt.output_dir / "failed_state.csv", samples_csv(samples(), ctx_.eos));
      } catch (const std::exception& e) {
        log().warn("could not write failed_state.csv: {}", e.what());
      }
    }
    for (std::size_t k = 0; k < ptrs.size(); ++k) {
      auto u = ptrs[k]->state();
      if (u.size() == last_good[k].size()) {
        std::copy(last_good[k].begin(), last_good[k].end(), u.begin());
        ptrs[k]->state_changed(t_good);
        rolled_back = true;
      }
    }
    if (rolled_back) t = t_good;
    r.end_time = t;
  }

  const Totals t1 = totals();
  r.mass_drift = t0.mass != 0 ? (t1.mass - t0.mass) / t0.mass : t1.mass;
  {
    // Momentum is often zero initially: measure its change against the momentum scale
    // mass * c0 of the whole fluid.
    Real dp = 0, p0 = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      dp += (t1.momentum[k] - t0.momentum[k]) * (t1.momentum[k] - t0.momentum[k]);
      p0 += t0.momentum[k] * t0.momentum[k];
    }
    r.momentum_drift = std::sqrt(dp) / std::max(std::sqrt(p0), std::abs(t0.mass) * ctx_.eos.c0);
  }
  const auto samp = samples();
  if (scene_.reference()) {
    ErrorNorms er, eu, ep;
    error_norms(samp, scene_.reference(), t, ctx_.eos, er, eu, ep);
    r.err_rho = er, r.err_u = eu, r.err_p = ep;
  }
  if (coupling_) r.coupling = coupling_->stats();

  if (opt.write_files) {
    write_file_atomic(opt.output_dir / "final.csv", samples_csv(samp, ctx_.eos));
    nlohmann::json j;
    j["pelton_version"] = PELTON_VERSION_STRING;
    j["scene"] = scene_.file();
    j["status"] = r.failure ? "failed" : "ok";
    j["wall_time_s"] = r.wall_time_s;
    j["steps"] = r.steps;
    j["end_time"] = t;
    j["requested_end_time"] = end_time;
    j["points"] = r.points;
    j["integrator"] = run.string("integrator");
    j["cfl"] = cfl;
    j["plugins_loaded"] = registry_.loaded_plugins();
    std::vector<std::string> libs;
    for (const auto& l : registry_.loaded_libraries()) libs.push_back(l.string());
    j["libraries_loaded"] = libs;
    nlohmann::json doms = nlohmann::json::array();
    for (const auto& [n, d] : domains_)
      doms.push_back({{"name", n}, {"solver", scene_.domain(n).type()}, {"method", d->method()}, {"points", d->points()}});
    j["domains"] = doms;
    j["reference"] = scene_.reference_name();
    j["errors"] = nlohmann::json::object();
    if (r.err_rho) j["errors"] = {{"rho", norms_json(*r.err_rho)}, {"u", norms_json(*r.err_u)}, {"p", norms_json(*r.err_p)}};
    j["conservation"] = {{"mass_drift", r.mass_drift},
                         {"momentum_drift", r.momentum_drift},
                         {"mass_initial", t0.mass},
                         {"mass_final", t1.mass},
                         {"momentum_initial", t0.momentum},
                         {"momentum_final", t1.momentum}};
    const double steps_d = static_cast<double>(r.steps);
    j["throughput"] = {{"point_steps_per_s", r.wall_time_s > 0 ? steps_d * static_cast<double>(r.points) / r.wall_time_s : 0.0},
                       {"stages_per_step", integrator.stages()}};
    if (r.coupling) {
      const auto& c = *r.coupling;
      j["coupling"] = {{"time_stepping", coupling_->time_stepping() == CouplingTimeStepping::global ? "global" : "subcycle"},
                       {"cut_particles", c.cut},
                       {"covered_particles", c.covered},
                       {"retags", c.retags},
                       {"fv_substeps", c.substeps},
                       {"seconds", c.seconds},
                       {"fraction_of_run", r.wall_time_s > 0 ? c.seconds / r.wall_time_s : 0.0}};
    }
    if (r.failure) {
      j["failure"] = failure_json(*r.failure, r.steps, r.failure_time);
      j["failure"]["message"] = describe_failure(*r.failure, r.steps, r.failure_time);
      j["failure"]["last_good_time"] = t;
      j["failure"]["final_csv_is_last_good_state"] = rolled_back;
      j["failure"]["failed_state_csv"] = "failed_state.csv";
    }
    write_file_atomic(opt.output_dir / "summary.json", j.dump(2) + "\n");
  }
  return r;
}

}  // namespace pelton
