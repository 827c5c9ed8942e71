// The MPI communicator (pelton/mpi.hpp, docs/adr/0012-distributed-runs.md). Every
// reduction gives the same bits on every rank and for any rank count: min and max are
// taken over the gathered values in rank order, sums add exact accumulators (ExactSum).
#include "pelton/mpi.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef PELTON_WITH_MPI
#include <mpi.h>
#endif

namespace pelton::mpi {

#ifdef PELTON_WITH_MPI
bool available() { return true; }
#else
bool available() { return false; }
#endif

bool launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

#ifdef PELTON_WITH_MPI

namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

int as_int(std::size_t n) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::length_error("MPI: a message of more than 2^31 values");
  return static_cast<int>(n);
}

class MpiCommunicator final : public Communicator {
 public:
  using Communicator::max;
  using Communicator::min;
  using Communicator::sum;
  MpiCommunicator() {
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
  }
  [[nodiscard]] std::string name() const override { return "mpi"; }
  [[nodiscard]] int rank() const override { return rank_; }
  [[nodiscard]] int size() const override { return size_; }

  // Gathered, then combined in rank order with std::min/std::max semantics that let a NaN
  // through (MPI_MIN on doubles leaves NaN to the implementation).
  void min(std::span<Real> values) const override { combine(values, true); }
  void max(std::span<Real> values) const override { combine(values, false); }

  void sum(std::span<ExactSum> partials) const override {
    if (partials.empty()) return;
    const std::size_t w = ExactSum::wire_size;
    std::vector<std::int64_t> mine(partials.size() * w), all(mine.size() * static_cast<std::size_t>(size_));
    for (std::size_t k = 0; k < partials.size(); ++k) partials[k].to_wire(mine.data() + k * w);
    check(MPI_Allgather(mine.data(), as_int(mine.size()), MPI_INT64_T, all.data(), as_int(mine.size()), MPI_INT64_T,
                        MPI_COMM_WORLD),
          "MPI_Allgather");
    for (std::size_t k = 0; k < partials.size(); ++k) {
      ExactSum s;
      for (int r = 0; r < size_; ++r)
        s += ExactSum::from_wire(all.data() + (static_cast<std::size_t>(r) * partials.size() + k) * w);
      partials[k] = s;
    }
  }

  [[nodiscard]] bool any(bool value) const override {
    int in = value ? 1 : 0, out = 0;
    check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD), "MPI_Allreduce");
    return out != 0;
  }

  void gather(std::span<const Real> local, std::vector<Real>& all, std::vector<std::size_t>& counts) const override {
    gather_of(local, all, counts, MPI_DOUBLE);
  }
  void gather(std::span<const std::uint64_t> local, std::vector<std::uint64_t>& all,
              std::vector<std::size_t>& counts) const override {
    gather_of(local, all, counts, MPI_UINT64_T);
  }

  void broadcast(std::string& text, int root) const override {
    unsigned long long n = text.size();
    check(MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
    text.resize(static_cast<std::size_t>(n));
    if (n > 0) check(MPI_Bcast(text.data(), as_int(text.size()), MPI_CHAR, root, MPI_COMM_WORLD), "MPI_Bcast");
  }
  void broadcast(std::vector<Real>& values, int root) const override {
    unsigned long long n = values.size();
    check(MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
    values.resize(static_cast<std::size_t>(n));
    if (n > 0) check(MPI_Bcast(values.data(), as_int(values.size()), MPI_DOUBLE, root, MPI_COMM_WORLD), "MPI_Bcast");
  }

  void prepare(HaloPlan& plan) const override {
    // Requests: for each rank, the source points this rank's links want from it, in link
    // order; the owner learns them by one all-to-all of counts and one of indices.
    const auto P = static_cast<std::size_t>(size_);
    std::vector<std::vector<std::uint32_t>> want(P), halo(P);
    for (const HaloLink& l : plan.links) {
      if (l.rank < 0 || l.rank >= size_)
        throw std::out_of_range("MPI communicator: halo link to rank " + std::to_string(l.rank) + " of " +
                                std::to_string(size_));
      want[static_cast<std::size_t>(l.rank)].push_back(l.source);
      halo[static_cast<std::size_t>(l.rank)].push_back(l.halo);
    }
    std::vector<int> send_counts(P), recv_counts(P), sdisp(P + 1, 0), rdisp(P + 1, 0);
    for (std::size_t r = 0; r < P; ++r) send_counts[r] = as_int(want[r].size());
    check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Alltoall");
    for (std::size_t r = 0; r < P; ++r) {
      sdisp[r + 1] = sdisp[r] + send_counts[r];
      rdisp[r + 1] = rdisp[r] + recv_counts[r];
    }
    std::vector<std::uint32_t> sbuf(static_cast<std::size_t>(sdisp[P])), rbuf(static_cast<std::size_t>(rdisp[P]));
    for (std::size_t r = 0; r < P; ++r)
      std::copy(want[r].begin(), want[r].end(), sbuf.begin() + sdisp[r]);
    check(MPI_Alltoallv(sbuf.data(), send_counts.data(), sdisp.data(), MPI_UINT32_T, rbuf.data(), recv_counts.data(),
                        rdisp.data(), MPI_UINT32_T, MPI_COMM_WORLD),
          "MPI_Alltoallv");
    plan.peers.clear();
    for (std::size_t r = 0; r < P; ++r) {
      if (static_cast<int>(r) == rank_ || (want[r].empty() && recv_counts[r] == 0)) continue;
      HaloPlan::Peer p;
      p.rank = static_cast<int>(r);
      p.send.assign(rbuf.begin() + rdisp[r], rbuf.begin() + rdisp[r + 1]);
      p.recv = halo[r];
      plan.peers.push_back(std::move(p));
    }
    plan.prepared = true;
  }

  void exchange(const HaloPlan& plan, std::span<Real> field, std::size_t components) const override {
    if (!plan.prepared) throw std::logic_error("MPI communicator: exchange of a halo plan that was not prepared");
    const std::size_t points = components == 0 ? 0 : field.size() / components;
    const auto bad = [&](std::uint32_t i) {
      return std::out_of_range("MPI communicator: halo point " + std::to_string(i) + " outside a field of " +
                               std::to_string(points) + " points");
    };
    // Sends packed first (sources are owned points: no link changes them), then receives.
    std::vector<std::vector<Real>> out(plan.peers.size()), in(plan.peers.size());
    std::vector<MPI_Request> req;
    req.reserve(2 * plan.peers.size());
    constexpr int kTag = 17;
    for (std::size_t p = 0; p < plan.peers.size(); ++p) {
      const auto& peer = plan.peers[p];
      in[p].resize(peer.recv.size() * components);
      if (!in[p].empty()) {
        req.emplace_back();
        check(MPI_Irecv(in[p].data(), as_int(in[p].size()), MPI_DOUBLE, peer.rank, kTag, MPI_COMM_WORLD, &req.back()),
              "MPI_Irecv");
      }
      out[p].resize(peer.send.size() * components);
      for (std::size_t i = 0; i < peer.send.size(); ++i) {
        if (peer.send[i] >= points) throw bad(peer.send[i]);
        for (std::size_t c = 0; c < components; ++c) out[p][i * components + c] = field[peer.send[i] * components + c];
      }
      if (!out[p].empty()) {
        req.emplace_back();
        check(MPI_Isend(out[p].data(), as_int(out[p].size()), MPI_DOUBLE, peer.rank, kTag, MPI_COMM_WORLD, &req.back()),
              "MPI_Isend");
      }
    }
    // Links to this rank itself, in order (as the serial communicator).
    for (const HaloLink& l : plan.links) {
      if (l.rank != rank_) continue;
      if (l.halo >= points) throw bad(l.halo);
      if (l.source >= points) throw bad(l.source);
      for (std::size_t c = 0; c < components; ++c)
        field[std::size_t{l.halo} * components + c] = field[std::size_t{l.source} * components + c];
    }
    if (!req.empty())
      check(MPI_Waitall(as_int(req.size()), req.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
    for (std::size_t p = 0; p < plan.peers.size(); ++p)
      for (std::size_t i = 0; i < plan.peers[p].recv.size(); ++i) {
        const std::uint32_t h = plan.peers[p].recv[i];
        if (h >= points) throw bad(h);
        for (std::size_t c = 0; c < components; ++c) field[std::size_t{h} * components + c] = in[p][i * components + c];
      }
  }

  [[nodiscard]] int owner(const Real*, int) const override {
    // Particles do not migrate yet: distributed runs are FV blocks, whose cells stay where
    // the partition put them (docs/adr/0012-distributed-runs.md).
    throw std::logic_error("MPI communicator: owner() of a point (particle migration) is not implemented");
  }
  [[nodiscard]] std::uint64_t first_global_id(std::uint64_t local_count) const override {
    unsigned long long in = local_count, out = 0;
    check(MPI_Exscan(&in, &out, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD), "MPI_Exscan");
    return rank_ == 0 ? 0 : out;
  }

 private:
  void combine(std::span<Real> values, bool minimum) const {
    if (values.empty()) return;
    std::vector<Real> all(values.size() * static_cast<std::size_t>(size_));
    check(MPI_Allgather(values.data(), as_int(values.size()), MPI_DOUBLE, all.data(), as_int(values.size()), MPI_DOUBLE,
                        MPI_COMM_WORLD),
          "MPI_Allgather");
    for (std::size_t k = 0; k < values.size(); ++k) {
      Real v = all[k];
      for (int r = 1; r < size_; ++r) {
        const Real x = all[static_cast<std::size_t>(r) * values.size() + k];
        if (std::isnan(v) || std::isnan(x)) v = std::numeric_limits<Real>::quiet_NaN();
        else v = minimum ? std::min(v, x) : std::max(v, x);
      }
      values[k] = v;
    }
  }

  template <class T>
  void gather_of(std::span<const T> local, std::vector<T>& all, std::vector<std::size_t>& counts, MPI_Datatype type) const {
    int n = as_int(local.size());
    std::vector<int> cnt(static_cast<std::size_t>(size_), 0), disp(static_cast<std::size_t>(size_) + 1, 0);
    check(MPI_Gather(&n, 1, MPI_INT, cnt.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
    if (rank_ == 0) {
      for (std::size_t r = 0; r < cnt.size(); ++r) disp[r + 1] = disp[r] + cnt[r];
      all.resize(static_cast<std::size_t>(disp.back()));
      counts.assign(cnt.begin(), cnt.end());
    } else {
      all.clear();
      counts.clear();
    }
    check(MPI_Gatherv(local.data(), n, type, all.data(), cnt.data(), disp.data(), type, 0, MPI_COMM_WORLD),
          "MPI_Gatherv");
  }

  int rank_ = 0, size_ = 1;
};

}  // namespace

Session::Session(int& argc, char**& argv) {
  if (!launched()) return;
  int provided = 0;
  check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  active_ = true;
  comm_ = std::make_shared<MpiCommunicator>();
  set_world_communicator(comm_);
}

Session::~Session() {
  if (!active_) return;
  set_world_communicator(nullptr);
  comm_.reset();
  MPI_Finalize();
}

void Session::abort(int code) const {
  if (active_) MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

#else  // no MPI in this build

Session::Session(int&, char**&) {}
Session::~Session() = default;
void Session::abort(int code) const { std::_Exit(code); }

#endif

}  // namespace pelton::mpi
