#pragma once
// The ranks one case runs on (issue 35; docs/notes/mpi-design.md). The core's only door to
// MPI: everything else sees this class, which on one rank (a program not started by a
// launcher, or a build without MPI) does no message passing at all, so that the one-rank
// path is today's code.
//
// Every collective here gives the same bits on every rank. Sums of doubles over ranks are
// MPI's, in the order its reduction takes (fixed for a given rank count); where a sum must
// not depend on the rank count, sum per-block partials in block order instead.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace grainflow {

class Communicator {
 public:
  /// One rank: every collective returns its argument.
  Communicator() = default;
  /// MPI_COMM_WORLD where MpiSession initialised MPI, else one rank.
  static Communicator world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  /// The communicator as MPI_Comm_c2f gives it, for a library that calls MPI itself
  /// (ModelContext::mpi_communicator); -1 where MPI is not running (a program not started
  /// by a launcher, a build without MPI).
  int mpi_handle() const;

  double min(double value) const;
  double max(double value) const;
  double sum(double value) const;
  std::size_t sum(std::size_t value) const;
  /// Element by element over ranks, in place.
  void sum(std::span<double> values) const;
  void min(std::span<double> values) const;
  void max(std::span<double> values) const;
  /// Every rank's `mine`, one rank after another in rank order, on every rank.
  std::vector<double> gather_all(std::span<const double> mine) const;
  bool any(bool value) const;
  /// Rank `from`'s text on every rank.
  std::string broadcast(const std::string& text, int from) const;
  /// The lowest rank where `mine` holds, or -1 where it holds on none.
  int lowest_rank_where(bool mine) const;
  /// send[r] goes to rank r (size() buffers, empty ones allowed); returns what each rank
  /// sent this one, indexed by sender.
  std::vector<std::vector<double>> exchange(const std::vector<std::vector<double>>& send) const;
  /// Messages between the named ranks only (a halo's neighbours), where each side knows what
  /// it receives: send[k] goes to rank to[k]; from rank from[k] come receive_counts[k]
  /// doubles, written to `into` one sender after another in the order of `from`. Unlike
  /// exchange(), no collective over all ranks: its cost follows the partners, not size().
  void exchange_with(std::span<const int> to, const std::vector<std::vector<double>>& send, std::span<const int> from,
                     std::span<const std::size_t> receive_counts, double* into) const;
  /// Ends the program on every rank with `code` (MPI_Abort): for an error that one rank
  /// may meet alone, where the others would wait for it in their next collective.
  [[noreturn]] void abort(int code) const;

 private:
  int rank_ = 0, size_ = 1;
};

/// Initialises MPI for the program's lifetime where a launcher started it (mpirun, srun:
/// the variables they set), and finalises it at the end; does nothing otherwise, so that a
/// program run by hand never opens MPI (its start-up costs a few tenths of a second).
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  /// Whether the environment shows a launcher (OpenMPI's, PMIx's or Slurm's srun).
  static bool launched_by_mpi();
  /// Whether this build can run on many ranks (GRAINFLOW_MPI).
  static bool built_with_mpi();

 private:
  bool initialised_ = false;
};

}  // namespace grainflow
