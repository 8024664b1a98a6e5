#include "app/study_comm.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <string>

#ifdef BUBBLY_HAVE_MPI
#include <mpi.h>
#endif

namespace bubbly {

namespace {

int env_int(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return 0;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  return end && *end == '\0' && n > 0 ? static_cast<int>(n) : 0;
}

#ifdef BUBBLY_HAVE_MPI
class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiCommunicator() override { MPI_Finalize(); }
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  void broadcast(std::string& text, int root) override {
    int n = static_cast<int>(text.size());
    MPI_Bcast(&n, 1, MPI_INT, root, MPI_COMM_WORLD);
    text.resize(static_cast<std::size_t>(n));
    MPI_Bcast(text.data(), n, MPI_CHAR, root, MPI_COMM_WORLD);
  }

  std::vector<std::string> gather(const std::string& text) override {
    const int n = static_cast<int>(text.size());
    std::vector<int> sizes(rank_ == 0 ? static_cast<std::size_t>(size_) : 0);
    MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<int> offsets(sizes.size(), 0);
    std::string all;
    if (rank_ == 0) {
      int total = 0;
      for (std::size_t r = 0; r < sizes.size(); ++r) offsets[r] = total, total += sizes[r];
      all.resize(static_cast<std::size_t>(total));
    }
    MPI_Gatherv(text.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0,
                MPI_COMM_WORLD);
    std::vector<std::string> out;
    for (std::size_t r = 0; r < sizes.size(); ++r)
      out.push_back(
          all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(sizes[r])));
    return out;
  }

  [[noreturn]] void abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }

 private:
  int rank_ = 0, size_ = 1;
};
#endif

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
#ifdef BUBBLY_HAVE_MPI
  // Started without a launcher the study stays a plain process: MPI_Init as a singleton would
  // only cost start-up time.
  if (ranks > 1 || std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE"))
    return std::make_unique<MpiCommunicator>();
#else
  if (ranks > 1)
    throw StudyUsageError(fmt::format(
        "started as one of {} MPI ranks, but this build has no MPI: each rank would run the "
        "whole study. Run `bubbly study` without mpirun (its --jobs share one machine's "
        "cores), or configure the build where CMake finds MPI (Debian: libopenmpi-dev).",
        ranks));
#endif
  return std::make_unique<Communicator>();
}

}  // namespace bubbly
