// The run loop and the run summary.
#include "pelton/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "pelton/log.hpp"
#include "pelton/output.hpp"
#include "pelton/parallel.hpp"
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

std::string signal_name(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return fmt::format("signal {}", sig);
  }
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

Checkpoint Simulation::checkpoint(const CheckpointClock& clock) const {
  Checkpoint c;
  c.pelton_version = PELTON_VERSION_STRING;
  c.scene_file = scene_.file();
  c.scene = scene_values(scene_);
  c.plugins = registry_.loaded_plugin_versions();
  c.clock = clock;
  for (const auto& [n, d] : domains_) {
    const auto u = d->state();
    c.domains.push_back({n, d->method(), std::vector<Real>(u.begin(), u.end()), d->checkpoint_extra()});
  }
  if (coupling_) c.coupling = coupling_->checkpoint();
  return c;
}

void Simulation::restore(const Checkpoint& c) {
  auto bad = [&](const std::string& what) { return CheckpointError("checkpoint: error: " + what); };
  if (c.domains.size() != domains_.size())
    throw bad(fmt::format("it holds {} domains, the scene has {}", c.domains.size(), domains_.size()));
  for (std::size_t k = 0; k < domains_.size(); ++k) {
    const auto& [n, d] = domains_[k];
    const auto& cd = c.domains[k];
    auto u = d->state();
    if (cd.name != n || cd.method != d->method() || cd.state.size() != u.size())
      throw bad(fmt::format("domain {} is '{}' ({}, {} values) in the checkpoint but '{}' ({}, {} values) in the scene",
                            k + 1, cd.name, cd.method, cd.state.size(), n, d->method(), u.size()));
    std::copy(cd.state.begin(), cd.state.end(), u.begin());
    try {
      d->restore(c.clock.t, cd.extra);
    } catch (const std::invalid_argument& e) {
      throw bad(fmt::format("domain '{}': {}", n, e.what()));
    }
  }
  if (coupling_) {
    try {
      coupling_->restore(c.coupling);
    } catch (const std::invalid_argument& e) {
      throw bad(e.what());
    }
  } else if (!c.coupling.empty()) {
    throw bad("it holds coupling data but the scene has no coupling");
  }
}

RunResult Simulation::run(const RunOptions& opt, const RunControl& ctl) {
  const Params run = scene_.run();
  const Real end_time = run.real("end_time");
  const Real cfl = run.real("cfl");
  const auto max_steps = static_cast<std::size_t>(run.integer("max_steps"));
  const Real output_every = run.real("output_every");
  const Real checkpoint_every = run.real("checkpoint_every");
  const double checkpoint_wall = run.real("checkpoint_wall_interval");
  const auto checkpoint_keep = static_cast<std::size_t>(run.integer("checkpoint_keep"));
  Integrator integrator(*time_scheme_from_string(run.string("integrator")));
  if (coupling_) coupling_->limit_fv_steps(max_steps);

  std::vector<Domain*> ptrs;
  std::vector<std::string> names;
  for (auto& [n, d] : domains_) {
    ptrs.push_back(d.get());
    names.push_back(n);
  }
  if (opt.write_files) std::filesystem::create_directories(opt.output_dir);

  RunResult r;
  for (auto* d : ptrs) r.points += d->points();
  constexpr Real never = std::numeric_limits<Real>::infinity();
  CheckpointClock clock;
  clock.initial = totals();
  clock.next_output = output_every > 0 ? output_every : never;
  clock.next_checkpoint = checkpoint_every > 0 ? checkpoint_every : never;
  if (ctl.restart) {
    restore(*ctl.restart);
    const CheckpointClock& k = ctl.restart->clock;
    clock = k;
    clock.segments = k.segments + 1;
    // Intervals changed at the restart take effect from the restart time.
    if (!(output_every > 0)) clock.next_output = never;
    else if (!std::isfinite(k.next_output)) clock.next_output = k.t + output_every;
    if (!(checkpoint_every > 0)) clock.next_checkpoint = never;
    else if (!std::isfinite(k.next_checkpoint)) clock.next_checkpoint = k.t + checkpoint_every;
    log().info("restarted from {} at t = {:.6g} s, step {}", ctl.restart_file.string(), k.t, k.steps);
  }
  const Totals t0 = clock.initial;
  r.steps = clock.steps;
  const auto start = Clock::now();
  auto last_progress = start;
  auto last_checkpoint_wall = start;
  // The loop advances the clock itself, so that a checkpoint takes it as it is.
  Real& t = clock.t;
  const Real t_start = t;
  std::size_t& snapshot = clock.snapshot;
  Real& next_output = clock.next_output;
  Real& next_checkpoint = clock.next_checkpoint;
  const Real t_tol = 1e-12 * end_time;
  const double wall_before = clock.wall_time_s;

  auto write_checkpoint_now = [&] {
    if (!opt.write_files) return;
    CheckpointClock k = clock;
    k.steps = r.steps;
    k.wall_time_s = wall_before + seconds_since(start);
    const auto file = opt.output_dir / checkpoint_file_name(r.steps);
    write_checkpoint(file, checkpoint(k));
    r.checkpoints.push_back(file);
    auto all = list_checkpoints(opt.output_dir);
    for (std::size_t i = 0; i + checkpoint_keep < all.size(); ++i) {
      std::error_code ec;
      std::filesystem::remove(all[i], ec);
    }
    log().debug("checkpoint {} at t = {:.6g} s", file.string(), t);
  };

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
      assign_parallel(last_good[k], ptrs[k]->state());
    }
    t_good = t;
  };
  save_good();

  auto interrupted = [&] { return ctl.interrupt && ctl.interrupt->load() != 0; };
  while (!r.failure && t < end_time - t_tol) {
    if (interrupted()) {
      r.signal = ctl.interrupt->load();
      break;
    }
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
      while (next_output <= t + t_tol) next_output += output_every;
    }
    const bool checkpoint_due = t >= next_checkpoint - t_tol;
    if (checkpoint_due) while (next_checkpoint <= t + t_tol) next_checkpoint += checkpoint_every;
    if (checkpoint_due || (checkpoint_wall > 0 && seconds_since(last_checkpoint_wall) >= checkpoint_wall)) {
      write_checkpoint_now();
      last_checkpoint_wall = Clock::now();
    }
    if (opt.progress && seconds_since(last_progress) > 2.0) {
      last_progress = Clock::now();
      const double el = seconds_since(start);
      const double eta = t > t_start ? el * (end_time - t) / (t - t_start) : 0.0;
      log().info("t = {:.4g} s ({:.1f} %), step {}, dt = {:.3g} s, elapsed {:.1f} s, ETA {:.1f} s", t,
                 100.0 * t / end_time, r.steps, dt, el, eta);
    }
  }
  if (r.signal && !r.failure) {
    // At a step boundary: the current state is a good one, and the run can continue from it.
    try {
      write_checkpoint_now();
    } catch (const std::exception& e) {
      log().error("could not write the checkpoint of the interrupted run: {}", e.what());
    }
    log().warn("interrupted by {} at t = {:.6g} s, step {}{}", signal_name(r.signal), t, r.steps,
               r.checkpoints.empty() ? "" : "; continue with --restart " + r.checkpoints.back().string());
  }
  r.wall_time_s = seconds_since(start);
  r.end_time = t;
  r.failure_time = t;
  r.exit_code = r.failure ? 3 : r.signal ? 128 + r.signal : 0;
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
    j["status"] = r.failure ? "failed" : r.signal ? "interrupted" : "ok";
    j["wall_time_s"] = r.wall_time_s;
    j["wall_time_total_s"] = wall_before + r.wall_time_s;
    j["segments"] = clock.segments;
    if (ctl.restart) j["restarted_from"] = {{"file", ctl.restart_file.string()}, {"time", t_start}};
    std::vector<std::string> ckpts;
    for (const auto& c : r.checkpoints) ckpts.push_back(c.filename().string());
    j["checkpoints"] = ckpts;
    if (r.signal)
      j["interrupted"] = {{"signal", r.signal},
                          {"name", signal_name(r.signal)},
                          {"time", t},
                          {"step", r.steps},
                          {"checkpoint", r.checkpoints.empty() ? "" : r.checkpoints.back().filename().string()}};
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
