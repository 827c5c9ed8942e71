// The MPI communicator against the serial meaning of each operation, run under
// `mpirun -np K` (tests/mpi/CMakeLists.txt): reductions whose result must not depend on
// how values are spread over ranks, gathers in rank order, halo links between ranks.
// Every rank checks; any failure makes that rank exit 1 (and mpirun with it).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "pelton/communicator.hpp"
#include "pelton/mpi.hpp"

namespace {

int failures = 0;

void expect(bool ok, const std::string& what, int rank) {
  if (ok) return;
  std::fprintf(stderr, "rank %d: FAIL: %s\n", rank, what.c_str());
  ++failures;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

int main(int argc, char** argv) {
  const pelton::mpi::Session session(argc, argv);
  const auto comm = pelton::world_communicator();
  const int rank = comm->rank(), size = comm->size();
  expect(session.active() && comm->name() == "mpi", "the run was started by mpirun and is on MPI", rank);
  const auto P = static_cast<std::size_t>(size);

  // Exact sums: 4000 values of wildly different magnitudes, value i on rank i % size. The
  // sum over ranks must be the correctly rounded sum of all of them (what one ExactSum of
  // every value gives), whatever the rank count.
  std::vector<double> all;
  for (int i = 0; i < 4000; ++i) all.push_back(std::ldexp(1.0 + 0.37 * i, (i * 37) % 120 - 60) * (i % 3 == 0 ? -1 : 1));
  all.push_back(1e300);
  all.push_back(-1e300);
  pelton::ExactSum expected, mine;
  for (std::size_t i = 0; i < all.size(); ++i) {
    expected += all[i];
    if (i % P == static_cast<std::size_t>(rank)) mine += all[i];
  }
  std::vector<pelton::ExactSum> partial{mine};
  comm->sum(std::span<pelton::ExactSum>(partial));
  expect(same_bits(partial[0].value(), expected.value()), "ExactSum over ranks is the correctly rounded total", rank);
  expect(partial[0].count() == all.size(), "ExactSum over ranks counts every value", rank);
  // The Real form: one partial per rank, summed exactly.
  const double r_sum = comm->sum(static_cast<double>(rank) + 0.1);
  pelton::ExactSum r_expected;
  for (int r = 0; r < size; ++r) r_expected += static_cast<double>(r) + 0.1;
  expect(same_bits(r_sum, r_expected.value()), "sum of one partial per rank", rank);

  // min / max, and a NaN on the last rank propagates to every rank.
  expect(comm->min(static_cast<double>(rank) - 5) == -5.0, "min over ranks", rank);
  expect(comm->max(static_cast<double>(rank) - 5) == static_cast<double>(size - 6), "max over ranks", rank);
  const double maybe_nan = rank == size - 1 ? std::numeric_limits<double>::quiet_NaN() : 1.0;
  expect(std::isnan(comm->min(maybe_nan)), "a NaN on one rank makes the min NaN", rank);
  expect(comm->any(rank == size - 1), "any() is true when the last rank says so", rank);
  expect(!comm->any(false), "any() of all false is false", rank);

  // Gather in rank order: rank r sends r + 1 values 100 r + i.
  std::vector<double> local;
  for (int i = 0; i <= rank; ++i) local.push_back(100.0 * rank + i);
  std::vector<double> gathered;
  std::vector<std::size_t> counts;
  comm->gather(std::span<const double>(local), gathered, counts);
  if (rank == 0) {
    std::vector<double> want;
    for (int r = 0; r < size; ++r)
      for (int i = 0; i <= r; ++i) want.push_back(100.0 * r + i);
    expect(gathered == want && counts.size() == P, "gather: every rank's values in rank order on rank 0", rank);
  } else {
    expect(gathered.empty(), "gather: nothing on the other ranks", rank);
  }

  // Broadcast from the last rank.
  std::string text = rank == size - 1 ? "from the last rank" : "";
  comm->broadcast(text, size - 1);
  expect(text == "from the last rank", "broadcast of a text", rank);
  std::vector<double> nums = rank == 0 ? std::vector<double>{1.5, -2.5} : std::vector<double>{};
  comm->broadcast(nums, 0);
  expect(nums == std::vector<double>{1.5, -2.5}, "broadcast of values", rank);

  // Halo ring: points 0, 1 owned (values 10 rank + point, two components), halo point 2
  // takes the left neighbour's point 1, halo 3 the right neighbour's point 0, halo 4 this
  // rank's point 0 (a link to itself).
  pelton::HaloPlan plan;
  const int left = (rank + size - 1) % size, right = (rank + 1) % size;
  plan.links = {{2, left, 1}, {3, right, 0}, {4, rank, 0}};
  comm->prepare(plan);
  std::vector<double> field(5 * 2, -1.0);
  for (int p = 0; p < 2; ++p) {
    field[static_cast<std::size_t>(2 * p)] = 10.0 * rank + p;
    field[static_cast<std::size_t>(2 * p + 1)] = -(10.0 * rank + p);
  }
  comm->exchange(plan, field, 2);
  expect(field[4] == 10.0 * left + 1 && field[5] == -(10.0 * left + 1), "halo from the left neighbour", rank);
  expect(field[6] == 10.0 * right && field[7] == -(10.0 * right), "halo from the right neighbour", rank);
  expect(field[8] == 10.0 * rank && field[9] == -(10.0 * rank), "halo link to this rank itself", rank);

  // Global ids numbered rank after rank.
  const std::uint64_t first = comm->first_global_id(static_cast<std::uint64_t>(rank) + 1);
  expect(first == static_cast<std::uint64_t>(rank) * static_cast<std::uint64_t>(rank + 1) / 2,
         "first_global_id is the count on the ranks before", rank);

  const bool ok = !comm->any(failures > 0);
  if (rank == 0) std::printf("%s on %d ranks\n", ok ? "all checks passed" : "FAILED", size);
  return failures > 0 ? 1 : 0;
}
