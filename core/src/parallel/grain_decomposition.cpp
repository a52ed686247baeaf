#include "grain_decomposition.hpp"

#include <algorithm>
#include <stdexcept>

namespace grainflow {

GrainDecomposition::GrainDecomposition(const Communicator& comm, const Eigen::Vector3d& domain_lower_m,
                                       const Eigen::Vector3d& domain_upper_m)
    : comm_(comm), domain_lower_m_(domain_lower_m), domain_upper_m_(domain_upper_m),
      halo_sends_(std::size_t(comm.size())) {}

std::pair<std::size_t, std::size_t> GrainDecomposition::own_block(std::size_t count, const Communicator& comm) {
  const std::size_t ranks = std::size_t(comm.size()), r = std::size_t(comm.rank());
  return {count * r / ranks, count * (r + 1) / ranks};
}

void GrainDecomposition::keep_own_block(ParticleStore& store) const {
  const auto [first, last] = own_block(store.size(), comm_);
  std::vector<std::uint32_t> kept;
  for (std::size_t i = first; i < last; ++i) kept.push_back(std::uint32_t(i));
  store.select(kept);
}

void GrainDecomposition::migrate(ParticleStore& store, ParticleStore::FieldId position) {
  const std::size_t n = store.size();
  const std::array<const double*, 3> x{store.component(position, 0), store.component(position, 1),
                                       store.component(position, 2)};
  const double mean = double(comm_.sum(n)) / comm_.size();
  if (!partitioned_ || comm_.max(double(n)) > kRebalanceImbalance * mean) {
    partition_ = RcbPartition::build(domain_lower_m_, domain_upper_m_, comm_.size(), x, n, comm_);
    partitioned_ = true;
  }
  std::vector<std::vector<std::uint32_t>> leaving(std::size_t(comm_.size()));
  std::vector<std::uint32_t> kept;
  for (std::size_t i = 0; i < n; ++i) {
    const int owner = partition_.owner({x[0][i], x[1][i], x[2][i]});
    (owner == comm_.rank() ? kept : leaving[std::size_t(owner)]).push_back(std::uint32_t(i));
  }
  std::vector<std::vector<double>> send(std::size_t(comm_.size()));
  for (std::size_t r = 0; r < send.size(); ++r) store.pack_rows(leaving[r], send[r]);
  const std::vector<std::vector<double>> received = comm_.exchange(send);
  store.select(kept);
  for (const auto& rows : received) store.append_rows(rows);
}

void GrainDecomposition::plan_halo(const std::array<const double*, 3>& x, std::size_t count,
                                   std::span<const std::pair<std::uint32_t, Eigen::Vector3d>> images,
                                   double range_m) {
  const int ranks = comm_.size();
  for (int r = 0; r < ranks; ++r) {
    std::vector<std::uint32_t>& sends = halo_sends_[std::size_t(r)];
    sends.clear();
    if (r == comm_.rank()) continue;
    const PartBox& box = partition_.box(r);
    for (std::size_t i = 0; i < count; ++i)
      if (box.distance_m({x[0][i], x[1][i], x[2][i]}) < range_m) sends.push_back(std::uint32_t(i));
    for (const auto& [source, at] : images)
      if (box.distance_m(at) < range_m) sends.push_back(source);
    std::sort(sends.begin(), sends.end());
    sends.erase(std::unique(sends.begin(), sends.end()), sends.end());
  }
  // The one exchange over all ranks of a list build: who sends this rank how many copies.
  // The refreshes between builds then pass messages between partners only.
  std::vector<std::vector<double>> counts(halo_sends_.size());
  for (int r = 0; r < ranks; ++r) counts[std::size_t(r)].assign(1, double(halo_sends_[std::size_t(r)].size()));
  const std::vector<std::vector<double>> received = comm_.exchange(counts);
  send_partners_.clear();
  receive_partners_.clear();
  received_per_partner_.clear();
  halo_size_ = 0;
  for (int r = 0; r < ranks; ++r) {
    if (!halo_sends_[std::size_t(r)].empty()) send_partners_.push_back(r);
    const auto copies = std::size_t(received[std::size_t(r)].at(0));
    if (copies == 0) continue;
    receive_partners_.push_back(r);
    received_per_partner_.push_back(copies);
    halo_size_ += copies;
  }
}

template <class Pack>
void GrainDecomposition::exchange_halo(std::size_t width, Pack pack, double* into) const {
  std::vector<std::vector<double>> send(send_partners_.size());
  for (std::size_t k = 0; k < send_partners_.size(); ++k) pack(halo_sends_[std::size_t(send_partners_[k])], send[k]);
  std::vector<std::size_t> counts(received_per_partner_.size());
  for (std::size_t k = 0; k < counts.size(); ++k) counts[k] = received_per_partner_[k] * width;
  comm_.exchange_with(send_partners_, send, receive_partners_, counts, into);
}

std::vector<double> GrainDecomposition::halo_rows(const ParticleStore& store) const {
  const std::size_t width = store.row_width();
  std::vector<double> rows(halo_size_ * width);
  exchange_halo(width, [&](const std::vector<std::uint32_t>& particles, std::vector<double>& out) {
    store.pack_rows(particles, out);
  }, rows.data());
  return rows;
}

void GrainDecomposition::gather(const ParticleStore& store, ParticleStore& into) const {
  std::vector<std::uint32_t> all(store.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
  std::vector<std::vector<double>> send(std::size_t(comm_.size()));
  store.pack_rows(all, send[0]);
  into.select({});  // `into` has store's fields; any particles it held go
  for (const auto& rows : comm_.exchange(send)) into.append_rows(rows);
}

void GrainDecomposition::refresh(double* records, std::size_t width, std::size_t first_halo, std::size_t first,
                                 std::size_t count) const {
  if (first + count > width) throw std::logic_error("GrainDecomposition::refresh: a part beyond the record");
  const auto pack = [&](const std::vector<std::uint32_t>& particles, std::vector<double>& out) {
    out.resize(particles.size() * count);
    for (std::size_t p = 0; p < particles.size(); ++p)
      std::copy_n(records + std::size_t(particles[p]) * width + first, count, out.data() + p * count);
  };
  if (count == width) {
    exchange_halo(width, pack, records + first_halo * width);
    return;
  }
  std::vector<double> parts(halo_size_ * count);
  exchange_halo(count, pack, parts.data());
  for (std::size_t k = 0; k < halo_size_; ++k)
    std::copy_n(parts.data() + k * count, count, records + (first_halo + k) * width + first);
}

}  // namespace grainflow
