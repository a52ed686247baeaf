#include "communicator.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef GRAINFLOW_HAVE_MPI
#include <mpi.h>
#endif

namespace grainflow {

bool MpiSession::launched_by_mpi() {
  // OpenMPI's mpirun, a PMIx launcher (srun --mpi=pmix, prterun), PMI-1/2 (srun, MPICH).
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(name)) return true;
  return false;
}

#ifdef GRAINFLOW_HAVE_MPI

bool MpiSession::built_with_mpi() { return true; }

MpiSession::MpiSession(int& argc, char**& argv) {
  int already = 0;
  MPI_Initialized(&already);
  if (already || !launched_by_mpi()) return;
  int provided = 0;
  // Only the thread that calls the core passes messages; OpenMP threads compute between.
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  initialised_ = true;
}

MpiSession::~MpiSession() {
  if (initialised_) MPI_Finalize();
}

namespace {
bool mpi_running() {
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  return initialised && !finalised;
}
template <class T>
T reduce(T value, MPI_Datatype type, MPI_Op op, int size) {
  if (size == 1) return value;
  MPI_Allreduce(MPI_IN_PLACE, &value, 1, type, op, MPI_COMM_WORLD);
  return value;
}
}  // namespace

Communicator Communicator::world() {
  Communicator c;
  if (mpi_running()) {
    MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
  }
  return c;
}

double Communicator::min(double value) const { return reduce(value, MPI_DOUBLE, MPI_MIN, size_); }
double Communicator::max(double value) const { return reduce(value, MPI_DOUBLE, MPI_MAX, size_); }
double Communicator::sum(double value) const { return reduce(value, MPI_DOUBLE, MPI_SUM, size_); }
std::size_t Communicator::sum(std::size_t value) const {
  return std::size_t(reduce<unsigned long long>(value, MPI_UNSIGNED_LONG_LONG, MPI_SUM, size_));
}
bool Communicator::any(bool value) const { return reduce<int>(value ? 1 : 0, MPI_INT, MPI_MAX, size_) != 0; }

void Communicator::sum(std::span<double> values) const {
  if (size_ > 1 && !values.empty())
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}

void Communicator::min(std::span<double> values) const {
  if (size_ > 1 && !values.empty())
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
}

void Communicator::max(std::span<double> values) const {
  if (size_ > 1 && !values.empty())
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
}

std::vector<double> Communicator::gather_all(std::span<const double> mine) const {
  if (size_ == 1) return {mine.begin(), mine.end()};
  const int count = int(mine.size());
  std::vector<int> counts(size_), offsets(size_ + 1, 0);
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int r = 0; r < size_; ++r) offsets[r + 1] = offsets[r] + counts[r];
  std::vector<double> all(static_cast<std::size_t>(offsets[size_]));
  MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  return all;
}

int Communicator::lowest_rank_where(bool mine) const {
  const int lowest = reduce<int>(mine ? rank_ : size_, MPI_INT, MPI_MIN, size_);
  return lowest == size_ ? -1 : lowest;
}

std::string Communicator::broadcast(const std::string& text, int from) const {
  if (size_ == 1) return text;
  unsigned long long length = text.size();
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, from, MPI_COMM_WORLD);
  std::string out = rank_ == from ? text : std::string(length, '\0');
  MPI_Bcast(out.data(), int(length), MPI_CHAR, from, MPI_COMM_WORLD);
  return out;
}

std::vector<std::vector<double>> Communicator::exchange(const std::vector<std::vector<double>>& send) const {
  if (int(send.size()) != size_) throw std::logic_error("Communicator::exchange: one buffer per rank expected");
  if (size_ == 1) return send;
  std::vector<int> send_counts(size_), receive_counts(size_), send_offsets(size_ + 1, 0), receive_offsets(size_ + 1, 0);
  for (int r = 0; r < size_; ++r) {
    send_counts[r] = int(send[r].size());
    send_offsets[r + 1] = send_offsets[r] + send_counts[r];
  }
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int r = 0; r < size_; ++r) receive_offsets[r + 1] = receive_offsets[r] + receive_counts[r];
  std::vector<double> packed(static_cast<std::size_t>(send_offsets[size_])),
      received(static_cast<std::size_t>(receive_offsets[size_]));
  for (int r = 0; r < size_; ++r) std::copy(send[r].begin(), send[r].end(), packed.begin() + send_offsets[r]);
  MPI_Alltoallv(packed.data(), send_counts.data(), send_offsets.data(), MPI_DOUBLE, received.data(),
                receive_counts.data(), receive_offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  std::vector<std::vector<double>> out(size_);
  for (int r = 0; r < size_; ++r)
    out[r].assign(received.begin() + receive_offsets[r], received.begin() + receive_offsets[r + 1]);
  return out;
}

void Communicator::exchange_with(std::span<const int> to, const std::vector<std::vector<double>>& send,
                                 std::span<const int> from, std::span<const std::size_t> receive_counts,
                                 double* into) const {
  if (to.size() != send.size() || from.size() != receive_counts.size())
    throw std::logic_error("Communicator::exchange_with: one buffer per partner expected");
  constexpr int kTag = 35;
  std::vector<MPI_Request> requests;
  requests.reserve(to.size() + from.size());
  for (std::size_t k = 0; k < from.size(); ++k) {
    requests.emplace_back();
    MPI_Irecv(into, int(receive_counts[k]), MPI_DOUBLE, from[k], kTag, MPI_COMM_WORLD, &requests.back());
    into += receive_counts[k];
  }
  for (std::size_t k = 0; k < to.size(); ++k) {
    requests.emplace_back();
    MPI_Isend(send[k].data(), int(send[k].size()), MPI_DOUBLE, to[k], kTag, MPI_COMM_WORLD, &requests.back());
  }
  MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
}

void Communicator::abort(int code) const {
  if (size_ > 1) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

int Communicator::mpi_handle() const { return mpi_running() ? int(MPI_Comm_c2f(MPI_COMM_WORLD)) : -1; }

#else  // a build without MPI: one rank

void Communicator::abort(int code) const { std::exit(code); }
int Communicator::mpi_handle() const { return -1; }

bool MpiSession::built_with_mpi() { return false; }
MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;
Communicator Communicator::world() { return {}; }
double Communicator::min(double value) const { return value; }
double Communicator::max(double value) const { return value; }
double Communicator::sum(double value) const { return value; }
std::size_t Communicator::sum(std::size_t value) const { return value; }
bool Communicator::any(bool value) const { return value; }
void Communicator::sum(std::span<double>) const {}
void Communicator::min(std::span<double>) const {}
void Communicator::max(std::span<double>) const {}
std::vector<double> Communicator::gather_all(std::span<const double> mine) const { return {mine.begin(), mine.end()}; }
int Communicator::lowest_rank_where(bool mine) const { return mine ? 0 : -1; }
std::string Communicator::broadcast(const std::string& text, int) const { return text; }
std::vector<std::vector<double>> Communicator::exchange(const std::vector<std::vector<double>>& send) const {
  if (send.size() != 1) throw std::logic_error("Communicator::exchange: one buffer per rank expected");
  return send;
}
void Communicator::exchange_with(std::span<const int> to, const std::vector<std::vector<double>>&,
                                 std::span<const int> from, std::span<const std::size_t>, double*) const {
  if (!to.empty() || !from.empty()) throw std::logic_error("Communicator::exchange_with: one rank has no partners");
}

#endif

}  // namespace grainflow
