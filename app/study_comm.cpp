#include "app/study_comm.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <string>

namespace bubbly {

namespace {

int env_int(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return 0;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  return end && *end == '\0' && n > 0 ? static_cast<int>(n) : 0;
}

}  // namespace

void Communicator::abort(int code) { std::exit(code); }

int launcher_ranks() {
  // Open MPI, then MPICH / Intel MPI (Hydra's PMI).
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const int n = env_int(v)) return n;
  return 1;
}

int launcher_rank() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"})
    if (const int n = env_int(v)) return n;
  return 0;
}

int launcher_local_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"})
    if (const int n = env_int(v)) return n;
  return 1;
}

std::unique_ptr<Communicator> study_communicator() {
  const int ranks = launcher_ranks();
  if (ranks > 1)
    throw StudyUsageError(fmt::format(
        "started as one of {} MPI ranks, but this build has no MPI: each rank would run the "
        "whole study. Run `bubbly study` without mpirun (its --jobs share one machine's "
        "cores).",
        ranks));
  return std::make_unique<Communicator>();
}

}  // namespace bubbly
