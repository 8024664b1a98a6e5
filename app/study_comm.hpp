#pragma once
// How the ranks of a study talk: a process alone, or the ranks of an MPI launch (`mpirun -np N
// bubbly study ...`). Only the study uses it; a run never starts MPI.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace bubbly {

/// A launch this build cannot serve (several ranks without MPI): exit code 2.
class StudyUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const { return 0; }
  virtual int size() const { return 1; }
  /// Makes `text` on every rank what it is on rank `root`.
  virtual void broadcast(std::string& /*text*/, int /*root*/) {}
  /// Every rank's `text`, in rank order, on rank 0 (empty on the others).
  virtual std::vector<std::string> gather(const std::string& text) { return {text}; }
  /// Ends every rank: a rank that cannot go on would leave the others waiting for it.
  [[noreturn]] virtual void abort(int code);
};

/// How many ranks a launcher (mpirun, mpiexec) started this process among; 1 when none did.
int launcher_ranks();
/// This process's rank among them (0 when no launcher says).
int launcher_rank();
/// The ranks on this host, as the launcher says (1 when it says nothing).
int launcher_local_ranks();

/// MPI's ranks when a launcher started this process and the build has MPI, else this process
/// alone. Throws StudyUsageError for a launch of several ranks in a build without MPI, where
/// each rank would otherwise run the whole study.
std::unique_ptr<Communicator> study_communicator();

}  // namespace bubbly
