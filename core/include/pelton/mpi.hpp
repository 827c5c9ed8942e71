#pragma once
// Distributed runs (docs/adr/0012-distributed-runs.md): MPI started by the driver, and the
// Communicator over MPI_COMM_WORLD that the run's Context then carries. A build without
// MPI (cmake -DPELTON_MPI=OFF, or no MPI found) has the same interface: available() is
// false and a Session stays serial.
#include <memory>

#include "pelton/communicator.hpp"

namespace pelton::mpi {

/// True when this build has MPI.
[[nodiscard]] bool available();

/// True when the environment says an MPI launcher (mpirun, mpiexec, srun) started this
/// process: only then does a Session initialise MPI, so that a plain `pelton run` never
/// pays for it.
[[nodiscard]] bool launched();

/// The rank count the launcher says it started (1 when none did), and this process's rank
/// among them (0 when none did).
[[nodiscard]] int launched_ranks();
[[nodiscard]] int launched_rank();

/// MPI for the life of the process's main(): initialised (with threads funnelled through
/// the thread that calls it) when launched() and available(), finalised by the destructor.
/// Installs its communicator as the world communicator (set_world_communicator()).
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  [[nodiscard]] bool active() const { return active_; }
  [[nodiscard]] const std::shared_ptr<Communicator>& comm() const { return comm_; }
  /// Ends every rank with this exit code (MPI_Abort): for an error on one rank after the
  /// ranks began to depend on each other, when returning would leave the others waiting.
  [[noreturn]] void abort(int code) const;

 private:
  bool active_ = false;
  std::shared_ptr<Communicator> comm_;
};

}  // namespace pelton::mpi
