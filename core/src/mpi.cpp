// The MPI communicator (pelton/mpi.hpp, docs/adr/0012-distributed-runs.md). Every
// reduction gives the same bits on every rank and for any rank count: min and max are
// exact in any order, sums add exact accumulators (ExactSum).
#include "pelton/mpi.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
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

namespace {
int launcher_number(std::initializer_list<const char*> names, int otherwise) {
  for (const char* v : names)
    if (const char* n = std::getenv(v)) {
      const int k = std::atoi(n);
      return k >= otherwise ? k : otherwise;
    }
  return otherwise;
}
}  // namespace

int launched_ranks() { return launcher_number({"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}, 1); }
int launched_rank() { return launcher_number({"OMPI_COMM_WORLD_RANK", "PMI_RANK"}, 0); }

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

  // One MPI_Allreduce with Pelton's own operations: min/max that let a NaN through
  // (MPI_MIN on doubles leaves NaN to the implementation), and exact sums of ExactSum
  // accumulators (integer limbs: associative and commutative, so any reduction tree gives
  // the same bits). O(log ranks) per call.
  void min(std::span<Real> values) const override { allreduce(values, min_op()); }
  void max(std::span<Real> values) const override { allreduce(values, max_op()); }

  void sum(std::span<ExactSum> partials) const override {
    if (partials.empty()) return;
    const std::size_t w = ExactSum::wire_size;
    std::vector<std::int64_t> mine(partials.size() * w), all(mine.size());
    for (std::size_t k = 0; k < partials.size(); ++k) partials[k].to_wire(mine.data() + k * w);
    check(MPI_Allreduce(mine.data(), all.data(), as_int(partials.size()), exact_sum_type(), exact_sum_op(), MPI_COMM_WORLD),
          "MPI_Allreduce");
    for (std::size_t k = 0; k < partials.size(); ++k) partials[k] = ExactSum::from_wire(all.data() + k * w);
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
    // Receives posted, sends packed (sources are owned points: no link changes them) and
    // posted, links to this rank copied, then the received values unpacked.
    std::vector<MPI_Request> req;
    req.reserve(2 * plan.peers.size());
    constexpr int kTag = 17;
    for (const auto& peer : plan.peers) {
      auto& in = peer.recv_values;
      in.resize(peer.recv.size() * components);
      if (!in.empty()) {
        req.emplace_back();
        check(MPI_Irecv(in.data(), as_int(in.size()), MPI_DOUBLE, peer.rank, kTag, MPI_COMM_WORLD, &req.back()),
              "MPI_Irecv");
      }
      auto& out = peer.send_values;
      out.resize(peer.send.size() * components);
      for (std::size_t i = 0; i < peer.send.size(); ++i) {
        if (peer.send[i] >= points) throw bad(peer.send[i]);
        for (std::size_t c = 0; c < components; ++c) out[i * components + c] = field[peer.send[i] * components + c];
      }
      if (!out.empty()) {
        req.emplace_back();
        check(MPI_Isend(out.data(), as_int(out.size()), MPI_DOUBLE, peer.rank, kTag, MPI_COMM_WORLD, &req.back()),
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
    for (const auto& peer : plan.peers)
      for (std::size_t i = 0; i < peer.recv.size(); ++i) {
        const std::uint32_t h = peer.recv[i];
        if (h >= points) throw bad(h);
        for (std::size_t c = 0; c < components; ++c)
          field[std::size_t{h} * components + c] = peer.recv_values[i * components + c];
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
  void allreduce(std::span<Real> values, MPI_Op op) const {
    if (values.empty()) return;
    std::vector<Real> out(values.size());
    check(MPI_Allreduce(values.data(), out.data(), as_int(values.size()), MPI_DOUBLE, op, MPI_COMM_WORLD),
          "MPI_Allreduce");
    std::copy(out.begin(), out.end(), values.begin());
  }

  template <bool Minimum>
  static void min_max(void* in, void* inout, int* len, MPI_Datatype*) {
    const auto* a = static_cast<const double*>(in);
    auto* b = static_cast<double*>(inout);
    for (int i = 0; i < *len; ++i) {
      if (std::isnan(a[i]) || std::isnan(b[i])) b[i] = std::numeric_limits<double>::quiet_NaN();
      else b[i] = Minimum ? std::min(a[i], b[i]) : std::max(a[i], b[i]);
    }
  }
  static void exact_add(void* in, void* inout, int* len, MPI_Datatype*) {
    const std::size_t w = ExactSum::wire_size;
    const auto* a = static_cast<const std::int64_t*>(in);
    auto* b = static_cast<std::int64_t*>(inout);
    for (int i = 0; i < *len; ++i) {
      ExactSum s = ExactSum::from_wire(b + static_cast<std::size_t>(i) * w);
      s += ExactSum::from_wire(a + static_cast<std::size_t>(i) * w);
      s.to_wire(b + static_cast<std::size_t>(i) * w);
    }
  }
  // Created once, after MPI_Init (the communicator is made by the Session), freed by
  // MPI_Finalize.
  static MPI_Op make_op(MPI_User_function* f) {
    MPI_Op op{};
    check(MPI_Op_create(f, 1, &op), "MPI_Op_create");
    return op;
  }
  static MPI_Op min_op() {
    static const MPI_Op op = make_op(&min_max<true>);
    return op;
  }
  static MPI_Op max_op() {
    static const MPI_Op op = make_op(&min_max<false>);
    return op;
  }
  static MPI_Op exact_sum_op() {
    static const MPI_Op op = make_op(&exact_add);
    return op;
  }
  static MPI_Datatype exact_sum_type() {
    static const MPI_Datatype type = [] {
      MPI_Datatype t{};
      check(MPI_Type_contiguous(static_cast<int>(ExactSum::wire_size), MPI_INT64_T, &t), "MPI_Type_contiguous");
      check(MPI_Type_commit(&t), "MPI_Type_commit");
      return t;
    }();
    return type;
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
