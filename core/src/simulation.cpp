// The run loop and the run summary.
#include "pelton/simulation.hpp"
#include "pelton/probes.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "pelton/log.hpp"
#include "pelton/output.hpp"
#include "pelton/parallel.hpp"
#include "pelton/version.hpp"
#include "pelton/user_input.hpp"
#include "pelton/vtk.hpp"
#include "provenance.hpp"

namespace pelton {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

nlohmann::json norms_json(const ErrorNorms& n) { return {{"L1", n.L1}, {"L2", n.L2}, {"Linf", n.Linf}}; }

// Only what the failure has: a failure of the whole run names no domain, a failure of a
// domain as a whole names no point, and a position alone has no state.
nlohmann::json failure_json(const StepFailure& f, std::size_t step, Real t) {
  const auto& x = f.failure;
  nlohmann::json j = {{"what", x.what}, {"step", step}, {"time", t}};
  if (!f.domain.empty()) j["domain"] = f.domain;
  if (f.has_point) {
    j["index"] = x.index;
    j["x"] = x.x;
  }
  if (f.has_point && f.has_state) {
    j["rho"] = x.rho;
    j["v"] = x.v;
  }
  if (!f.likely_cause.empty()) j["likely_cause"] = f.likely_cause;
  return j;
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
  std::string s = x.what;
  if (!f.domain.empty()) s += fmt::format(" in domain '{}'", f.domain);
  s += fmt::format(" at step {}, t = {:.6g} s", step, t);
  if (f.has_point) s += fmt::format(": point {} at x = ({:.6g}, {:.6g}, {:.6g})", x.index, x.x[0], x.x[1], x.x[2]);
  if (f.has_point && f.has_state)
    s += fmt::format(", rho = {:.6g}, v = ({:.6g}, {:.6g}, {:.6g})", x.rho, x.v[0], x.v[1], x.v[2]);
  if (!f.likely_cause.empty()) s += "; likely cause: " + f.likely_cause;
  return s;
}

/// A failure of the run as a whole (no domain, no point).
StepFailure run_failure(std::string what) {
  StepFailure f{"", Failure{std::move(what)}};
  f.has_point = f.has_state = false;
  return f;
}

}  // namespace

std::string progress_duration_text(double s) {
  if (!std::isfinite(s) || s > 1e6) return "> 1e6 s";
  if (s < 0) s = 0;
  if (s < 100) return fmt::format("{:.1f} s", s);
  if (s < 2 * 3600.0) return fmt::format("{:.1f} min", s / 60);
  if (s < 2 * 86400.0) return fmt::format("{:.1f} h", s / 3600);
  return fmt::format("{:.1f} days", s / 86400);
}

namespace {

std::string bytes_text(double b) {
  if (b < 1e3) return fmt::format("{:.0f} B", b);
  if (b < 1e6) return fmt::format("{:.0f} kB", b / 1e3);
  if (b < 1e9) return fmt::format("{:.0f} MB", b / 1e6);
  return fmt::format("{:.1f} GB", b / 1e9);
}

}  // namespace

Real next_scheduled_time(Real next, Real every, Real now) {
  Real n = next + every;
  if (!(n > now)) {
    const Real skip = std::floor((now - next) / every) + 1;  // intervals to jump, >= 1
    n = next + skip * every;
    if (!(n > now)) n = next + (skip + 1) * every;
  }
  if (!(n > now) || !std::isfinite(n)) n = std::nextafter(now, std::numeric_limits<Real>::infinity());
  return n;
}

namespace {

namespace fs = std::filesystem;

/// Removes Pelton's own files of an earlier run from `dir` (is_pelton_output(); nothing
/// else is touched) and returns their names. A restart (`from`, read from `from_file`) keeps
/// the checkpoints up to its own step and the snapshots numbered below its next snapshot,
/// with their rows of the snapshot index.
std::vector<std::string> remove_earlier_outputs(const fs::path& dir, const Checkpoint* from, const fs::path& from_file) {
  std::vector<fs::path> doomed;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code e2;
    if (!is_pelton_output(name) || !it->is_regular_file(e2)) continue;
    if (from) {
      if (fs::equivalent(it->path(), from_file, e2)) continue;
      if (const auto st = checkpoint_step(name); st && *st <= from->clock.steps) continue;
      if (const auto pn = profile_number(name); pn && *pn < from->clock.snapshot) continue;
      if (const auto vn = vtk::snapshot_number(name); vn && *vn < from->clock.snapshot) continue;
      if (name == profile_index_name || name == vtk::collection_name || name == probe_file_name)
        continue;  // trimmed below
    }
    doomed.push_back(it->path());
  }
  std::vector<std::string> removed;
  for (const auto& f : doomed) {
    std::error_code e2;
    if (fs::remove(f, e2)) removed.push_back(f.filename().string());
  }
  if (from) {
    // The probe rows after the checkpoint's time: the continued run writes them again.
    if (const std::size_t dropped = trim_probe_file(dir / probe_file_name, from->clock.t))
      removed.push_back(fmt::format("{} ({} row{})", probe_file_name, dropped, dropped == 1 ? "" : "s"));
  }
  const auto index = dir / profile_index_name;
  if (from && fs::exists(index, ec)) {
    // Keep the header and the rows of the snapshots that were kept.
    std::ifstream in(index);
    std::string line, kept;
    std::size_t dropped = 0;
    for (bool header = true; std::getline(in, line); header = false) {
      std::size_t n = 0;
      const auto [end, err] = std::from_chars(line.data(), line.data() + line.size(), n);
      const bool keep = header || (err == std::errc{} && end != line.data() + line.size() && *end == ',' &&
                                   n < from->clock.snapshot);
      if (keep) kept += line + "\n";
      else ++dropped;
    }
    in.close();
    if (dropped > 0) {
      write_file_atomic(index, kept);
      removed.push_back(fmt::format("{} ({} row{})", profile_index_name, dropped, dropped == 1 ? "" : "s"));
    }
  }
  if (from) {
    if (const std::size_t n = vtk::trim_collection(dir / vtk::collection_name, from->clock.snapshot); n > 0)
      removed.push_back(fmt::format("{} ({} entr{})", vtk::collection_name, n, n == 1 ? "y" : "ies"));
  }
  std::sort(removed.begin(), removed.end());
  return removed;
}

/// Adds a row to the snapshot index `dir`/profiles.csv (snapshot,file,t,step), creating it
/// with its header. The profile is in place before its row, and each row is one write(2)
/// in append mode, so a reader never sees a half row or a row naming a missing file.
void append_profile_index(const fs::path& dir, std::size_t snapshot, const std::string& file, Real t, std::size_t step) {
  const auto path = dir / profile_index_name;
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot write {} ({})", path.string(), std::strerror(errno)));
  struct stat st {};
  std::string row = ::fstat(fd, &st) == 0 && st.st_size == 0 ? "snapshot,file,t,step\n" : "";
  row += fmt::format("{},{},{:.17g},{}\n", snapshot, file, t, step);
  const ::ssize_t w = ::write(fd, row.data(), row.size());
  ::close(fd);
  if (w != static_cast<::ssize_t>(row.size())) throw std::runtime_error(fmt::format("cannot write {}", path.string()));
}

/// The largest CFL number measured stable for a method and integrator on the seed shock
/// tube (docs/stability.md, the smallest over the Riemann solvers); 0: not measured.
Real measured_stable_cfl(const std::string& method, TimeScheme scheme) {
  const bool sph = method == "sph", fv = method == "fv";
  switch (scheme) {
    case TimeScheme::euler:
      return sph ? 0.1742 : fv ? 0.575 : 0;
    case TimeScheme::ssp_rk2:
      return sph ? 1.466 : fv ? 0.9906 : 0;
    case TimeScheme::ssp_rk3:
      return sph ? 1.807 : fv ? 1.273 : 0;
  }
  return 0;
}

}  // namespace

void ErrorNormSums::add(const Samples& s, const ReferenceSolution& ref, Real t, const Tait& eos) {
  std::array<Real, 3> vref{0, 0, 0};
  const auto dim = static_cast<std::size_t>(s.dim);
  const auto accumulate = [](ErrorNorms& n, Real weight, Real e) {
    n.L1 += weight * e;
    n.L2 += weight * e * e;
    n.Linf = std::max(n.Linf, e);
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Real wi = s.weight[i];
    if (!(wi > 0)) continue;
    Real rr = 0;
    ref(&s.x[i * dim], t, rr, vref.data());
    const Real er = std::abs(s.rho[i] - rr);
    const Real eu = std::abs(s.v[i * dim] - vref[0]);
    const Real ep = std::abs(s.p[i] - eos.pressure(rr));
    wsum += wi;
    rho.L1 += wi * er, u.L1 += wi * eu, p.L1 += wi * ep;
    rho.L2 += wi * er * er, u.L2 += wi * eu * eu, p.L2 += wi * ep * ep;
    rho.Linf = std::max(rho.Linf, er), u.Linf = std::max(u.Linf, eu), p.Linf = std::max(p.Linf, ep);
    if (dim > 1) {
      // Every velocity component (docs/scenes.md, summary.json errors.v, errors.w, errors.velocity).
      Real e2 = eu * eu;
      for (std::size_t d = 1; d < dim; ++d) {
        const Real e = std::abs(s.v[i * dim + d] - vref[d]);
        accumulate(d == 1 ? v : w, wi, e);
        e2 += e * e;
      }
      accumulate(velocity, wi, std::sqrt(e2));
    }
  }
}

void ErrorNormSums::finish(ErrorNorms& rho_out, ErrorNorms& u_out, ErrorNorms& p_out) const {
  rho_out = rho, u_out = u, p_out = p;
  if (wsum > 0) {
    for (ErrorNorms* n : {&rho_out, &u_out, &p_out}) {
      n->L1 /= wsum;
      n->L2 = std::sqrt(n->L2 / wsum);
    }
  }
}

void ErrorNormSums::finish_velocity(ErrorNorms& v_out, ErrorNorms& w_out, ErrorNorms& velocity_out) const {
  v_out = v, w_out = w, velocity_out = velocity;
  if (wsum > 0) {
    for (ErrorNorms* n : {&v_out, &w_out, &velocity_out}) {
      n->L1 /= wsum;
      n->L2 = std::sqrt(n->L2 / wsum);
    }
  }
}

void error_norms(const std::vector<std::pair<std::string, Samples>>& samples, const ReferenceSolution& ref,
                 Real t, const Tait& eos, ErrorNorms& rho, ErrorNorms& u, ErrorNorms& p) {
  ErrorNormSums sums;
  for (const auto& [name, s] : samples) sums.add(s, ref, t, eos);
  sums.finish(rho, u, p);
}

Simulation::Simulation(const Scene& scene, Registry& registry)
    : scene_(scene), registry_(registry), ctx_(scene.context()) {
  ctx_.create = [this](Category c, const Params& p) { return registry_.create(c, p, ctx_); };
  // Before the domains copy the context: their long loops ask it (docs/checkpoints.md).
  ctx_.stop_requested = [this] {
    if (!abandonable_.load(std::memory_order_relaxed)) return false;
    const std::atomic<int>* flag = interrupt_.load(std::memory_order_relaxed);
    return flag && flag->load(std::memory_order_relaxed) != 0;
  };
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
  check_distributed();
  // A front probe measures particles: a scene without them has no front to follow.
  bool particles = false;
  for (auto& [n, d] : domains_) particles = particles || d->particle_coupling() != nullptr;
  const Params out = scene.output();
  if (!particles && out.has("probes"))
    for (const Params& p : out.tables("probes"))
      if (p.string("type") == "front")
        p.fail("type", fmt::format("{}: a front probe follows particles, and no domain of this scene has any "
                                   "(a front probe of FV cells would be the block's face); use a point probe",
                                   p.path()));
}

Simulation::~Simulation() {
  // The coupling manager refers to the domains and the interpolator: it goes first.
  coupling_.reset();
}

std::vector<std::pair<std::string, Samples>> Simulation::samples() const {
  std::vector<std::pair<std::string, Samples>> out;
  for (std::size_t k = 0; k < domains_.size(); ++k) out.emplace_back(domains_[k].first, samples(k));
  return out;
}

Samples Simulation::samples(std::size_t k) const {
  const auto& [n, d] = domains_.at(k);
  return coupling_ ? coupling_->samples(n) : d->samples();
}

Samples Simulation::sample_range(std::size_t k, std::size_t begin, std::size_t end) const {
  const auto& [n, d] = domains_.at(k);
  return coupling_ ? coupling_->sample_range(n, begin, end) : d->sample_range(begin, end);
}

namespace {

/// Rank 0's gathered values, `per` per point in rank order, put at their points' global
/// ids (`ids`, gathered alike): the one-rank order. The ids of a domain are 0 .. N - 1.
std::vector<Real> by_global_id(const std::vector<std::uint64_t>& ids, const std::vector<Real>& values, std::size_t per) {
  if (values.empty()) return {};
  if (values.size() != ids.size() * per) throw std::logic_error("by_global_id: values do not match the ids");
  std::vector<Real> out(values.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] >= ids.size()) throw std::logic_error("by_global_id: a global id beyond the domain's points");
    for (std::size_t c = 0; c < per; ++c) out[ids[i] * per + c] = values[i * per + c];
  }
  return out;
}

}  // namespace

std::vector<std::uint64_t> Simulation::gathered_ids(std::size_t k) const {
  const Communicator& comm = *ctx_.comm;
  const Domain& d = *domains_[k].second;
  std::vector<std::uint64_t> ids = d.point_global_ids();
  if (ids.empty()) {  // a domain whose points are not renumbered: rank after rank
    ids.resize(d.points());
    const std::uint64_t first = comm.first_global_id(ids.size());
    for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = first + i;
  }
  std::vector<std::uint64_t> all;
  std::vector<std::size_t> counts;
  comm.gather(std::span<const std::uint64_t>(ids), all, counts);
  return all;
}

Samples Simulation::gathered_samples(std::size_t k) const {
  const Communicator& comm = *ctx_.comm;
  const Samples mine = sample_range(k, 0, domains_[k].second->points());
  const auto D = static_cast<std::size_t>(ctx_.dim);
  const std::vector<std::uint64_t> ids = gathered_ids(k);
  Samples out;
  out.dim = ctx_.dim;
  std::vector<Real> all;
  std::vector<std::size_t> counts;
  const auto field = [&](const std::vector<Real>& v, std::vector<Real>& into, std::size_t per) {
    comm.gather(std::span<const Real>(v), all, counts);
    if (comm.rank() == 0) into = by_global_id(ids, all, per);
  };
  field(mine.x, out.x, D);
  field(mine.weight, out.weight, 1);
  field(mine.rho, out.rho, 1);
  field(mine.p, out.p, 1);
  field(mine.v, out.v, D);
  field(mine.volume, out.volume, 1);
  return out;
}

std::vector<Real> Simulation::gathered_state(std::size_t k) const {
  const Communicator& comm = *ctx_.comm;
  Domain& d = *domains_[k].second;
  const std::size_t blocks = d.state_blocks();
  if (blocks == 0 || !d.checkpoint_extra().empty())
    throw std::logic_error("a distributed checkpoint of a domain without a block layout of its state");
  const std::vector<std::uint64_t> ids = gathered_ids(k);
  const auto u = d.state();
  const std::size_t n = d.points();
  std::vector<Real> out, all;
  std::vector<std::size_t> counts;
  for (std::size_t b = 0; b < blocks; ++b) {  // block b of every rank, in global-id order
    comm.gather(std::span<const Real>(u.data() + b * n, n), all, counts);
    if (comm.rank() != 0) continue;
    const auto placed = by_global_id(ids, all, 1);
    out.insert(out.end(), placed.begin(), placed.end());
  }
  return out;
}

void Simulation::for_each_sample_piece(const std::function<void(std::size_t, const Samples&)>& f) const {
  if (ctx_.comm->size() > 1) {
    // Every domain gathered before any piece is written, so that a writer stopped on rank 0
    // (a stop's time budget, a full disk) leaves no rank waiting in a gather.
    std::vector<Samples> all;
    for (std::size_t k = 0; k < domains_.size(); ++k) all.push_back(gathered_samples(k));
    if (ctx_.comm->rank() != 0) return;
    for (std::size_t k = 0; k < all.size(); ++k) {
      const std::size_t n = all[k].size();
      for (std::size_t b = 0; b < n; b += kSamplePiece) f(k, slice(all[k], b, std::min(n, b + kSamplePiece)));
    }
    return;
  }
  for (std::size_t k = 0; k < domains_.size(); ++k) {
    const std::size_t n = domains_[k].second->points();
    for (std::size_t b = 0; b < n; b += kSamplePiece) f(k, sample_range(k, b, std::min(n, b + kSamplePiece)));
  }
}

void Simulation::write_samples_csv(const std::filesystem::path& file, const std::function<bool()>& stop,
                                   ErrorNormSums* norms, Real t) const {
  if (ctx_.comm->rank() != 0) {  // a distributed run: rank 0 writes, the others send
    for_each_sample_piece([](std::size_t, const Samples&) {});
    return;
  }
  SamplesCsvWriter csv(file, stop);
  // Piece by piece, in point order: the same bytes and the same norm sums (added in the
  // same order) as the whole domain at once, in the memory of a piece.
  for_each_sample_piece([&](std::size_t k, const Samples& s) {
    if (norms) norms->add(s, scene_.reference(), t, ctx_.eos);
    csv.add(domains_[k].first, s);
  });
  csv.commit();
}

Totals Simulation::totals() const {
  if (coupling_) return coupling_->totals();  // reduced over ranks there
  // Exact sums of the domains' exact sums, over ranks: the same bits for any rank count
  // (one domain on one rank: its totals() unchanged).
  std::array<ExactSum, 4> acc;
  for (const auto& [n, d] : domains_) {
    const auto x = d->exact_totals();
    for (std::size_t k = 0; k < 4; ++k) acc[k] += x[k];
  }
  ctx_.comm->sum(std::span<ExactSum>(acc));
  return {acc[0].value(), {acc[1].value(), acc[2].value(), acc[3].value()}};
}

void Simulation::check_distributed() const {
  const int ranks = ctx_.comm->size();
  if (ranks <= 1) return;
  const std::string why = fmt::format("a distributed run ({} ranks) does not do this yet "
                                      "(docs/adr/0012-distributed-runs.md); run the scene on one rank", ranks);
  for (const auto& [n, d] : domains_)
    if (d->method() != "fv")
      scene_.domain(n).fail("type", fmt::format("{}: SPH-ALE particles on several ranks: {}", scene_.domain(n).path(), why));
  if (domains_.size() > 1)
    scene_.domain(domains_[1].first).fail("type", fmt::format("{}: a second domain (coupled or not): {}",
                                                              scene_.domain(domains_[1].first).path(), why));
  const Params out = scene_.output();
  if (out.boolean("vtk")) out.fail("vtk", fmt::format("output.vtk = true (parallel VTK pieces): {}", why));
}

Checkpoint Simulation::checkpoint(const CheckpointClock& clock) const {
  Checkpoint c;
  checkpoint_into(c, clock);
  return c;
}

void Simulation::checkpoint_into(Checkpoint& c, const CheckpointClock& clock) const {
  if (c.scene.empty()) {  // what does not change during a run, once
    c.pelton_version = PELTON_VERSION_STRING;
    c.scene_file = scene_.file();
    c.scene = scene_values(scene_);
    c.plugins = registry_.loaded_plugin_versions();
  }
  c.clock = clock;
  c.domains.resize(domains_.size());
  for (std::size_t k = 0; k < domains_.size(); ++k) {
    const auto& [n, d] = domains_[k];
    auto& cd = c.domains[k];
    cd.name = n;
    cd.method = d->method();
    if (ctx_.comm->size() > 1) {
      cd.state = gathered_state(k);  // the one-rank layout, on rank 0
    } else {
      assign_parallel(cd.state, d->state());  // into the memory it already has
    }
    cd.extra = d->checkpoint_extra();
  }
  if (coupling_) c.coupling = coupling_->checkpoint();
}

void Simulation::restore(const Checkpoint& c) {
  auto bad = [&](const std::string& what) { return CheckpointError("checkpoint: error: " + what); };
  if (c.domains.size() != domains_.size())
    throw bad(fmt::format("it holds {} domains, the scene has {}", c.domains.size(), domains_.size()));
  for (std::size_t k = 0; k < domains_.size(); ++k) {
    const auto& [n, d] = domains_[k];
    const auto& cd = c.domains[k];
    auto u = d->state();
    if (ctx_.comm->size() > 1 && cd.name == n && cd.method == d->method()) {
      // A distributed run takes its piece of the one-rank layout (any rank count wrote it).
      const std::size_t blocks = d->state_blocks();
      const auto ids = d->point_global_ids();
      const auto total = static_cast<std::size_t>(ctx_.comm->sum(static_cast<Real>(ids.size())));
      if (blocks == 0 || cd.state.size() != blocks * total)
        throw bad(fmt::format("domain '{}' holds {} values in the checkpoint, the scene's {} points x {} need {}", n,
                              cd.state.size(), total, blocks, blocks * total));
      for (std::size_t b = 0; b < blocks; ++b)
        for (std::size_t i = 0; i < ids.size(); ++i) u[b * ids.size() + i] = cd.state[b * total + ids[i]];
      d->restore(c.clock.t, cd.extra);
      continue;
    }
    // A domain whose point count changed during the run (open boundaries) takes the
    // checkpoint's count first.
    if (cd.name == n && cd.method == d->method() && cd.state.size() != u.size()) {
      try {
        if (d->resize_for_restore(cd.state.size(), cd.extra)) u = d->state();
      } catch (const std::invalid_argument& e) {
        throw bad(fmt::format("domain '{}': {}", n, e.what()));
      }
    }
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
  // What a stop by a signal writes besides summary.json: "all" (checkpoint, final.csv),
  // "checkpoint", or "summary" (nothing else).
  const std::string stop_writes = run.has("stop_writes") ? run.string("stop_writes") : "all";
  // Wall time per step above which the start of each step is kept as a whole checkpoint in
  // memory, so that a stop may abandon the step in progress (docs/checkpoints.md).
  // A distributed run never abandons a step: the ranks would see the stop at different
  // stages (a stop ends it at the next step boundary, which all ranks agree on).
  const double abandon_after = ctx_.comm->size() > 1 ? std::numeric_limits<double>::infinity()
                               : run.has("abandon_after")  ? run.real("abandon_after")
                                                           : 0.25;
  Integrator integrator(*time_scheme_from_string(run.string("integrator")));
  if (coupling_) coupling_->limit_fv_steps(max_steps);

  std::vector<Domain*> ptrs;
  std::vector<std::string> names;
  for (auto& [n, d] : domains_) {
    ptrs.push_back(d.get());
    names.push_back(n);
  }
  if (ctl.restart) {
    // Before anything is written: a restart with nothing to run is an input error (exit 2).
    if (auto e = restart_end_time_problem(*ctl.restart, scene_))
      throw CheckpointError(fmt::format("{}: error: cannot restart from this checkpoint: {}", ctl.restart_file.string(), *e));
  }
  // A distributed run (docs/adr/0012): every rank takes part in every gather, rank 0 alone
  // touches the output folder.
  const bool distributed = ctx_.comm->size() > 1;
  const bool root = ctx_.comm->rank() == 0;
  if (opt.write_files && root) {
    std::filesystem::create_directories(opt.output_dir);
    // The folder holds this run's files only (a restart keeps what it continues from).
    const auto removed = remove_earlier_outputs(opt.output_dir, ctl.restart.get(), ctl.restart_file);
    if (!removed.empty()) {
      std::string list;
      for (std::size_t i = 0; i < removed.size() && i < 12; ++i) list += (i ? ", " : "") + removed[i];
      if (removed.size() > 12) list += fmt::format(" and {} more", removed.size() - 12);
      log().info("removed {} file{} of an earlier run from {}: {}", removed.size(), removed.size() == 1 ? "" : "s",
                 opt.output_dir.string(), list);
    }
  }

  RunResult r;
  // Points of each domain over all ranks (exact: counts are far below 2^53).
  std::vector<std::size_t> domain_points;
  for (auto* d : ptrs) {
    const auto n = static_cast<std::size_t>(ctx_.comm->sum(static_cast<Real>(d->points())));
    domain_points.push_back(n);
    r.points += n;
  }
  constexpr Real never = std::numeric_limits<Real>::infinity();
  CheckpointClock clock;
  clock.initial = totals();
  clock.next_output = output_every > 0 ? output_every : never;
  clock.next_checkpoint = checkpoint_every > 0 ? checkpoint_every : never;
  // [[output.probes]]: a probes.csv row at t = 0, then at the first step past each multiple
  // of output.probe_every (every step when it is 0).
  const std::vector<ProbeSpec> probes = probes_of(scene_.output());
  const Real probe_every = scene_.output().real("probe_every");
  clock.next_probe = probes.empty() ? never : 0.0;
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
    if (probes.empty()) clock.next_probe = never;
    else if (!std::isfinite(k.next_probe)) clock.next_probe = k.t + probe_every;  // a checkpoint without probes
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
  std::size_t last_checkpoint_step = std::numeric_limits<std::size_t>::max();
  auto interrupted = [&] { return ctl.interrupt && ctl.interrupt->load() != 0; };
  // A failure on any rank, with the lowest failing rank's diagnostic, on every rank.
  auto agree_failure = [&](std::optional<StepFailure>& f) {
    if (!distributed) return;
    const int size = ctx_.comm->size();
    const int mine = f && !f->remote ? ctx_.comm->rank() : size;
    const int who = static_cast<int>(ctx_.comm->min(static_cast<Real>(mine)));
    if (who == size) {
      f.reset();
      return;
    }
    std::string text = who == ctx_.comm->rank() ? f->domain + '\n' + f->failure.what + '\n' + f->likely_cause : std::string();
    std::vector<Real> nums;
    if (who == ctx_.comm->rank()) {
      const Failure& x = f->failure;
      nums = {static_cast<Real>(x.index), x.x[0], x.x[1], x.x[2], x.rho, x.v[0], x.v[1], x.v[2],
              f->has_point ? 1.0 : 0.0, f->has_state ? 1.0 : 0.0};
    }
    ctx_.comm->broadcast(text, who);
    ctx_.comm->broadcast(nums, who);
    StepFailure g;
    const auto a = text.find('\n'), b = text.find('\n', a + 1);
    g.domain = text.substr(0, a);
    g.failure.what = text.substr(a + 1, b - a - 1);
    g.likely_cause = text.substr(b + 1);
    g.failure.index = static_cast<std::size_t>(nums[0]);
    g.failure.x = {nums[1], nums[2], nums[3]};
    g.failure.rho = nums[4];
    g.failure.v = {nums[5], nums[6], nums[7]};
    g.has_point = nums[8] != 0;
    g.has_state = nums[9] != 0;
    f = g;
  };
  // [output] vtk: a VTK file per domain beside each profile and final.csv, and snapshots.pvd.
  std::optional<vtk::Series> vtk_series;
  if (opt.write_files && scene_.output().boolean("vtk")) {
    vtk_series.emplace(opt.output_dir, names);
    if (ctl.restart) vtk_series->resume(snapshot);
  }
  // Writes the VTK files of snapshot `number` (nullopt: the final state), one piece of a
  // domain's samples at a time, under temporary names until vtk_series->commit().
  auto write_vtk_files = [&](std::optional<std::size_t> number, const std::function<bool()>& stop) {
    vtk_series->begin(number, t, stop);
    for (std::size_t k = 0; k < domains_.size(); ++k) {
      vtk::SampleSource src;
      src.dim = ctx_.dim;
      src.size = domains_[k].second->points();
      src.faces = domains_[k].second->block_faces();
      src.piece_points = kSamplePiece;
      src.piece = [this, k](std::size_t b, std::size_t e) { return sample_range(k, b, e); };
      vtk_series->add(k, src);  // piece by piece: never the domain's samples whole
    }
  };

  if (opt.write_files) {
    // What a stop would cost, so that a user can bound it (run.stop_writes).
    std::size_t reals = 0;
    for (auto* d : ptrs) reals += d->state().size() + d->checkpoint_extra().size();
    const double ck = static_cast<double>(checkpoint_bytes_estimate(reals));
    const double csv = static_cast<double>(r.points) * static_cast<double>(samples_csv_row_bytes(ctx_.dim));
    const std::string what =
        stop_writes == "all"         ? fmt::format("a checkpoint (~{}), final.csv (~{}) and summary.json", bytes_text(ck), bytes_text(csv))
        : stop_writes == "checkpoint" ? fmt::format("a checkpoint (~{}) and summary.json", bytes_text(ck))
                                      : std::string("summary.json only");
    if (distributed)
      log().info("a stop by SIGINT/SIGTERM ends the current step on every rank and writes {} (run.stop_writes = "
                 "\"{}\")", what, stop_writes);
    else
      log().info("a stop by SIGINT/SIGTERM ends the current step (abandons it at its next stage if steps take over "
                 "{} s) and writes {} (run.stop_writes = \"{}\")", abandon_after, what,
                 stop_writes);
  }

  // Appends the probes' row at time t (the header first when the file is new).
  Real& next_probe = clock.next_probe;
  auto write_probes = [&] {
    next_probe = probe_every > 0 ? next_scheduled_time(next_probe, probe_every, t + t_tol) : t + t_tol;
    if (!opt.write_files) return;
    const auto file = opt.output_dir / probe_file_name;
    std::error_code ec;
    std::string text = root && !std::filesystem::exists(file, ec) ? probe_header(probes) : std::string();
    std::vector<Real> values = evaluate_probes(probes, ctx_, ptrs);
    if (distributed) {
      // A point probe is in one rank's piece (NaN on the others): rank 0 takes, per probe,
      // the first value in rank order that is one.
      std::vector<Real> all;
      std::vector<std::size_t> counts;
      ctx_.comm->gather(std::span<const Real>(values), all, counts);
      if (!root) return;
      for (std::size_t k = 0; k < values.size(); ++k)
        for (std::size_t q = 0; q < counts.size(); ++q)
          if (!std::isnan(all[q * values.size() + k])) {
            values[k] = all[q * values.size() + k];
            break;
          }
    }
    text += probe_row(t, values);
    try {
      append_to_file(file, text);
    } catch (const std::runtime_error& e) {
      throw OutputError(fmt::format("{} (at t = {:.6g} s, step {})", e.what(), t, r.steps));  // disk full
    }
  };

  auto write_checkpoint_now = [&] {
    if (!opt.write_files) return;
    CheckpointClock k = clock;
    k.steps = r.steps;
    k.wall_time_s = wall_before + seconds_since(start);
    const auto file = opt.output_dir / checkpoint_file_name(r.steps);
    // A distributed run: every rank sends its state, rank 0 writes the one-rank layout.
    const Checkpoint ck = checkpoint(k);
    if (root) {
      try {
        write_checkpoint(file, ck);
      } catch (const WriteInterrupted&) {
        throw;
      } catch (const std::runtime_error& e) {
        throw OutputError(fmt::format("{} (the checkpoint at t = {:.6g} s)", e.what(), t));  // disk full
      }
    }
    last_checkpoint_step = r.steps;
    r.checkpoints.push_back(file);
    if (!root) return;
    auto all = list_checkpoints(opt.output_dir);
    for (std::size_t i = 0; i + checkpoint_keep < all.size(); ++i) {
      std::error_code ec;
      std::filesystem::remove(all[i], ec);
    }
    log().debug("checkpoint {} at t = {:.6g} s", file.string(), t);
  };

  // Writes the next profile_NNNN.csv and its index row. False: a stop request came while
  // writing it; nothing was written and the snapshot is still due (a restart writes it).
  auto write_profile = [&]() -> bool {
    if (opt.write_files) {
      const std::string file = fmt::format("profile_{:04d}.csv", snapshot);
      try {
        if (vtk_series) write_vtk_files(snapshot, interrupted);
        write_samples_csv(opt.output_dir / file, interrupted);
      } catch (const WriteInterrupted&) {
        if (vtk_series) vtk_series->abandon();
        return false;
      } catch (const std::runtime_error& e) {
        throw OutputError(fmt::format("{} (snapshot {} at t = {:.6g} s)", e.what(), snapshot, t));  // disk full
      }
      if (vtk_series) vtk_series->commit();  // no stop between the profile and its VTK files
      try {
        if (root) append_profile_index(opt.output_dir, snapshot, file, t, r.steps);
      } catch (const std::runtime_error& e) {
        throw OutputError(e.what());
      }
    }
    ++snapshot;
    return true;
  };
  for (const auto& [n, d] : domains_)
    if (auto f = d->check()) r.failure = StepFailure{n, *f};
  agree_failure(r.failure);

  // Wall time of the longest step: a signal arriving during a step is seen only after it
  // (or after a stage of it, below), so the stop's budget is counted from that much
  // before the loop ends.
  double longest_step_s = 0;
  // The start of the current step, kept so that a failing step is rolled back to it
  // (final.csv holds the last good state and nothing already computed is lost): the state
  // vectors. Once a step has taken longer than run.abandon_after, the whole checkpoint
  // in memory instead (states, neighbour-list references, coupling geometry: restoring it
  // is a restart), so that a stop can abandon the step in progress at its next stage and
  // still write a checkpoint that restarts bit for bit. The copy costs the same order as
  // the state copy otherwise made, and is small against such steps.
  std::vector<std::vector<Real>> last_good(ptrs.size());
  std::optional<Checkpoint> good_checkpoint;
  Real t_good = 0;
  auto save_good = [&] {
    if (longest_step_s > abandon_after || abandon_after == 0) {
      last_good = {};
      CheckpointClock k = clock;
      k.steps = r.steps;
      if (!good_checkpoint) good_checkpoint.emplace();
      checkpoint_into(*good_checkpoint, k);
    } else {
      for (std::size_t k = 0; k < ptrs.size(); ++k) assign_parallel(last_good[k], ptrs[k]->state());
    }
    t_good = t;
  };
  // Rolls the domains back to the start of the step; false if there is nothing to roll to.
  auto roll_back = [&]() -> bool {
    if (good_checkpoint) {
      restore(*good_checkpoint);
      return true;
    }
    bool done = false;
    for (std::size_t k = 0; k < ptrs.size(); ++k) {
      auto u = ptrs[k]->state();
      if (u.size() == last_good[k].size()) {
        std::copy(last_good[k].begin(), last_good[k].end(), u.begin());
        ptrs[k]->state_changed(t_good);
        done = true;
      }
    }
    return done;
  };
  // Only a step that started from a kept checkpoint is abandoned: abandonable_ is set around
  // such steps only (never while restoring or writing), and the domains' loops and the
  // integrator read it through Context::stop_requested.
  interrupt_ = ctl.interrupt;
  integrator.set_stop(ctx_.stop_requested);
  if (distributed) integrator.set_communicator(ctx_.comm);
  save_good();

  if (t >= next_probe - t_tol) write_probes();  // t = 0 (a restart wrote its time's row before)
  // A snapshot due at the checkpoint's time (a stop came while it was being written).
  if (ctl.restart && t >= next_output - t_tol) {
    if (write_profile()) next_output = next_scheduled_time(next_output, output_every, t + t_tol);
    else r.signal = ctl.interrupt->load();
  }
  Real dt_max = 0, dt_last = 0;  // stable steps of this segment, for the failure diagnostic
  while (!r.failure && !r.signal && t < end_time - t_tol) {
    const auto step_began = Clock::now();
    Real dt = std::numeric_limits<Real>::infinity();
    if (distributed) {
      // One reduction for the step and the stop: the smallest stable step and the largest
      // signal number (as its negative) of every rank.
      for (auto* d : ptrs) dt = std::min(dt, d->stable_dt(cfl));
      const int mine = ctl.interrupt ? ctl.interrupt->load() : 0;
      std::array<Real, 2> v{dt, -static_cast<Real>(mine)};
      ctx_.comm->min(std::span<Real>(v));
      dt = v[0];
      if (const int sig = static_cast<int>(-v[1])) {
        r.signal = sig;
        break;
      }
    } else if (interrupted()) {
      r.signal = ctl.interrupt->load();
      break;
    }
    if (r.steps >= max_steps) {
      r.failure = run_failure(fmt::format("run.max_steps = {} reached before end_time", max_steps));
      break;
    }
    if (coupling_) {
      dt = coupling_->stable_dt(cfl);  // reduced over ranks there
    } else if (!distributed) {  // a distributed run reduced it above, with the signal
      for (auto* d : ptrs) dt = std::min(dt, d->stable_dt(cfl));
      dt = ctx_.comm->min(dt);  // over ranks: exact, the same step for any rank count
    }
    if (!(dt > 0) || !std::isfinite(dt)) {
      r.failure = run_failure(fmt::format("time step collapsed (dt = {})", dt));
      break;
    }
    dt_max = std::max(dt_max, dt);
    dt_last = dt;
    dt = std::min(dt, end_time - t);
    abandonable_ = good_checkpoint.has_value();
    std::optional<StepFailure> f =
        coupling_ ? coupling_->advance(integrator, t, dt, cfl) : integrator.step(ptrs, names, t, dt);
    abandonable_ = false;
    // The integrator's ranks agreed after every stage whether one failed: either every rank
    // has a failure (its own or `remote`) or none has, so only a failed step is reduced.
    if (f) agree_failure(f);
    if (f && f->abandoned) {
      // A stop during a long step: back to its start, which the stop then writes.
      roll_back();
      r.abandoned_step = true;
      r.signal = ctl.interrupt->load();
      break;
    }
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
    agree_failure(r.failure);
    if (r.failure) break;
    longest_step_s = std::max(longest_step_s, seconds_since(step_began));
    save_good();
    // At most one snapshot and one checkpoint per step, whatever the intervals; the next
    // times are computed, not found by repeated addition (which stalls below the spacing
    // of doubles at t).
    if (t >= next_probe - t_tol) write_probes();
    const bool checkpoint_due = t >= next_checkpoint - t_tol;
    if (checkpoint_due) next_checkpoint = next_scheduled_time(next_checkpoint, checkpoint_every, t + t_tol);
    if (t >= next_output - t_tol) {
      if (!write_profile()) {
        r.signal = ctl.interrupt->load();
        break;
      }
      next_output = next_scheduled_time(next_output, output_every, t + t_tol);
    }
    bool wall_due = checkpoint_wall > 0 && seconds_since(last_checkpoint_wall) >= checkpoint_wall;
    if (distributed && checkpoint_wall > 0) wall_due = ctx_.comm->any(wall_due);  // clocks differ between ranks
    if (checkpoint_due || wall_due) {
      write_checkpoint_now();
      last_checkpoint_wall = Clock::now();
    }
    if (opt.progress && seconds_since(last_progress) > 2.0) {
      last_progress = Clock::now();
      const double el = seconds_since(start);
      const double eta = t > t_start ? el * ((end_time - t) / (t - t_start)) : 0.0;
      log().info("t = {:.4g} s ({:.1f} %), step {}, dt = {:.3g} s, elapsed {}, ETA {}", t, 100.0 * t / end_time,
                 r.steps, dt, progress_duration_text(el), progress_duration_text(eta));
    }
  }
  interrupt_ = nullptr;  // the run's control block is not ours after the loop
  const bool stopping = r.signal && !r.failure;
  const auto stop_began = Clock::now();
  // A stop ends within 5 s of the signal (docs/checkpoints.md): final.csv gets what is left
  // of 4.5 s after the step the signal may have waited for (at least 0.5 s).
  // An abandoned step made the signal wait for one stage at most.
  const double waited_s = r.abandoned_step ? longest_step_s / integrator.stages() : longest_step_s;
  const double stop_budget_s = std::max(0.5, 4.5 - waited_s);
  if (r.signal && !r.failure) {
    // At a step boundary: the current state is a good one, and the run can continue from it.
    try {
      const auto c0 = Clock::now();
      if (stop_writes != "summary" && last_checkpoint_step != r.steps) write_checkpoint_now();
      log().debug("stop checkpoint written in {:.3f} s", seconds_since(c0));
    } catch (const std::exception& e) {
      log().error("could not write the checkpoint of the interrupted run: {}", e.what());
    }
    if (r.abandoned_step) log().info("the step in progress was abandoned: the run ends at its start");
    if (root)
      log().warn("interrupted by {} at t = {:.6g} s, step {}{}", signal_name(r.signal), t, r.steps,
               r.checkpoints.empty() ? "" : "; continue with --restart " + r.checkpoints.back().string());
  }
  r.wall_time_s = seconds_since(start);
  r.end_time = t;
  r.failure_time = t;
  r.exit_code = r.failure ? 3 : r.signal ? 128 + r.signal : 0;
  if (r.failure) {
    // Name the likely cause next to the solver's message: a time step above the stable CFL
    // number of the integrator, or a state that grew without bound (its signal speed, hence
    // its stable step, changed by a large factor), unless the failure is a step budget.
    auto& f = *r.failure;
    const bool budget = f.failure.what.starts_with("run.max_steps");
    Real limit = 0;
    std::string method;
    for (auto* d : ptrs) {
      const Real l = measured_stable_cfl(d->method(), integrator.scheme());
      if (l > 0 && (limit == 0 || l < limit)) limit = l, method = d->method();
    }
    std::vector<std::string> causes;
    if (!budget && limit > 0 && cfl > limit)
      causes.push_back(fmt::format("the time step is above the stable limit: run.cfl = {:.4g} exceeds {:.4g}, the largest "
                                   "CFL number measured stable for {} on {} (docs/stability.md); lower run.cfl",
                                   cfl, limit, run.string("integrator"), method == "sph" ? "SPH-ALE" : "FV"));
    if (!budget && dt_last > 0 && dt_max > 8 * dt_last)
      causes.push_back(fmt::format("the state grew without bound before the failure: the stable time step fell from "
                                   "{:.3g} s to {:.3g} s (the fastest signal speed grew {:.3g} times)",
                                   dt_max, dt_last, dt_max / dt_last));
    for (const auto& c : causes) f.likely_cause += (f.likely_cause.empty() ? "" : "; ") + c;
  }
  if (r.failure && root) log().error("numerical failure: {}", describe_failure(*r.failure, r.steps, t));

  bool rolled_back = false;
  if (r.failure) {
    // Keep the failed state for diagnosis, then roll back to the last good one.
    if (opt.write_files) {
      try {
        write_samples_csv(opt.output_dir / "failed_state.csv");
      } catch (const std::exception& e) {
        log().warn("could not write failed_state.csv: {}", e.what());
      }
    }
    try {
      rolled_back = roll_back();
    } catch (const std::exception& e) {
      log().error("could not roll back to the last good state: {}", e.what());
    }
    if (rolled_back) t = t_good;
    r.end_time = t;
  }
  // No longer needed: their memory goes back before the output is written.
  last_good = {};
  good_checkpoint.reset();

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
  // final.csv is streamed domain by domain (one domain's samples in memory at a time, never
  // one string of the whole file), and the error norms are taken from the same samples.
  // A stop with run.stop_writes = "checkpoint" or "summary" does not write final.csv; a
  // stop's final.csv is abandoned (no partial file) if it is not complete stop_budget_s
  // after the stop began. A write error goes to summary.json's write_errors.
  const bool write_final = opt.write_files && !(stopping && stop_writes != "all");
  std::optional<std::string> final_csv_error;
  std::optional<ErrorNormSums> sums;
  if (scene_.reference()) sums.emplace();
  if (write_final) {
    const auto w0 = Clock::now();
    try {
      write_samples_csv(opt.output_dir / "final.csv", [&] { return stopping && seconds_since(stop_began) > stop_budget_s; },
                        sums ? &*sums : nullptr, t);
      r.final_csv_written = true;
      log().debug("final.csv written in {:.3f} s", seconds_since(w0));
    } catch (const WriteInterrupted&) {
      log().warn("final.csv abandoned: not complete {:.1f} s after the stop (the checkpoint holds the state; "
                 "run.stop_writes = \"checkpoint\" skips it)", stop_budget_s);
    } catch (const std::exception& e) {
      final_csv_error = fmt::format("{}: {}", (opt.output_dir / "final.csv").string(), e.what());
    }
  }
  // Every rank goes on as rank 0's writing went (the norms below gather again if it failed).
  if (distributed && write_final) r.final_csv_written = !ctx_.comm->any(!r.final_csv_written);
  // The final state's VTK files, beside final.csv and within the same stop budget.
  std::optional<std::string> vtk_error;
  if (vtk_series && write_final && (r.final_csv_written || !stopping)) {
    try {
      write_vtk_files(std::nullopt, [&] { return stopping && seconds_since(stop_began) > stop_budget_s; });
      vtk_series->commit();
    } catch (const WriteInterrupted&) {
      vtk_series->abandon();
      log().warn("the final VTK files were abandoned: not complete {:.1f} s after the stop", stop_budget_s);
    } catch (const std::exception& e) {
      vtk_series->abandon();
      vtk_error = fmt::format("VTK files of the final state: {}", e.what());
    }
  }
  if (sums && !r.final_csv_written && stopping && write_final) {
    sums.reset();  // a stop out of time: no second pass over the samples for the norms
  } else if (sums && !r.final_csv_written) {
    sums.emplace();
    for_each_sample_piece([&](std::size_t, const Samples& s) { sums->add(s, scene_.reference(), t, ctx_.eos); });
  }
  if (sums) {
    ErrorNorms er, eu, ep;
    sums->finish(er, eu, ep);
    r.err_rho = er, r.err_u = eu, r.err_p = ep;
    if (scene_.dim() > 1) {
      ErrorNorms ev, ew, evel;
      sums->finish_velocity(ev, ew, evel);
      r.err_v = ev, r.err_velocity = evel;
      if (scene_.dim() > 2) r.err_w = ew;
    }
  }
  if (coupling_) r.coupling = coupling_->stats();

  if (opt.write_files && root) {
    // A write that fails (disk full) does not stop the next one, and the error names the
    // file: final.csv lost still leaves summary.json, and what was written before stays.
    std::vector<std::string> write_errors;
    const auto write_output = [&](const char* name, std::string_view content) {
      try {
        write_file_atomic(opt.output_dir / name, content);
      } catch (const std::exception& e) {
        write_errors.push_back(fmt::format("{}: {}", (opt.output_dir / name).string(), e.what()));
      }
    };
    if (final_csv_error) write_errors.push_back(*final_csv_error);  // final.csv: written above
    if (vtk_error) write_errors.push_back(*vtk_error);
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
    j["stop_writes"] = stop_writes;
    j["final_csv_written"] = r.final_csv_written;
    if (snapshot > 0) j["profiles_index"] = profile_index_name;
    if (vtk_series && !vtk_series->entries().empty()) j["vtk_collection"] = vtk::collection_name;
    if (r.signal)
      j["interrupted"] = {{"signal", r.signal},
                          {"name", signal_name(r.signal)},
                          {"time", t},
                          {"step", r.steps},
                          {"checkpoint", r.checkpoints.empty() ? "" : r.checkpoints.back().filename().string()},
                          {"abandoned_step", r.abandoned_step}};
    j["steps"] = r.steps;
    j["end_time"] = t;
    j["requested_end_time"] = end_time;
    j["points"] = r.points;
    j["ranks"] = ctx_.comm->size();
    j["integrator"] = run.string("integrator");
    j["cfl"] = cfl;
    j["plugins_loaded"] = registry_.loaded_plugins();
    std::vector<std::string> libs;
    for (const auto& l : registry_.loaded_libraries()) libs.push_back(l.string());
    j["libraries_loaded"] = libs;
    nlohmann::json doms = nlohmann::json::array();
    for (std::size_t k = 0; k < domains_.size(); ++k) {
      const auto& [n, d] = domains_[k];
      doms.push_back({{"name", n}, {"solver", scene_.domain(n).type()}, {"method", d->method()}, {"points", domain_points[k]}});
    }
    j["domains"] = doms;
    j["reference"] = scene_.reference_name();
    j["errors"] = nlohmann::json::object();
    if (r.err_rho) j["errors"] = {{"rho", norms_json(*r.err_rho)}, {"u", norms_json(*r.err_u)}, {"p", norms_json(*r.err_p)}};
    // 2D/3D: every velocity component ("u" stays the x component) and |v - v_ref|.
    if (r.err_v) j["errors"]["v"] = norms_json(*r.err_v);
    if (r.err_w) j["errors"]["w"] = norms_json(*r.err_w);
    if (r.err_velocity) j["errors"]["velocity"] = norms_json(*r.err_velocity);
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
    // What produced this result (`pelton run summary.json` runs it again), and the units.
    j["provenance"] = detail::provenance_json(scene_, registry_.loaded_plugin_versions());
    j["units"] = detail::summary_units(scene_.dim());
    if (!write_errors.empty()) j["write_errors"] = write_errors;
    write_output("summary.json", j.dump(2) + "\n");
    if (!write_errors.empty()) {
      std::string msg = "could not write the results: " + write_errors.front();
      for (std::size_t i = 1; i < write_errors.size(); ++i) msg += "; " + write_errors[i];
      throw OutputError(msg);
    }
  }
  return r;
}

}  // namespace pelton
