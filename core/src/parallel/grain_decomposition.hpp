#pragma once
// The grains divided among ranks (issue 35, item 1; docs/notes/mpi-design.md): each rank
// owns the particles in its box of a recursive coordinate bisection (rcb_partition.hpp) and
// holds halo copies of the other ranks' particles within the interaction range of its box.
// The solver calls it at each neighbour-list build (migration, the halo's membership) and at
// each stage whose records its pair loops read (the halo's records refreshed). The records
// of the halo follow this rank's own particles in the solver's arrays; the wall ghosts and
// periodic images of both follow the halo, made by the boundary model on each rank from
// the particles it holds, so that the boundary plugins see no ranks.

#include "communicator.hpp"
#include "particle_store.hpp"
#include "rcb_partition.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace grainflow {

class GrainDecomposition {
 public:
  /// The boxes are re-cut at a build where the most particles a rank owns exceed the mean
  /// by this factor (the hopper empties into the bin: the load moves).
  static constexpr double kRebalanceImbalance = 1.1;

  GrainDecomposition(const Communicator& comm, const Eigen::Vector3d& domain_lower_m,
                     const Eigen::Vector3d& domain_upper_m);
  const Communicator& comm() const { return comm_; }
  const RcbPartition& partition() const { return partition_; }

  /// This rank's share of `count` particles laid out alike on every rank (the bed): the
  /// rank-th of comm.size() equal blocks, [first, last). The first migrate() sorts them out.
  static std::pair<std::size_t, std::size_t> own_block(std::size_t count, const Communicator& comm);
  /// Of particles laid out alike on every rank, keeps own_block()'s.
  void keep_own_block(ParticleStore& store) const;
  /// Re-cuts the boxes at the first call and where the load has become uneven, then sends
  /// every particle to the rank whose box holds it. The particles kept come first in their
  /// order, then those received, by sending rank.
  void migrate(ParticleStore& store, ParticleStore::FieldId position);
  /// Chooses the halo: for each other rank, this rank's particles within `range_m` of its
  /// box, themselves or through one of their images (`images`: the source and position of
  /// each ghost the boundary makes of this rank's particles). x: this rank's particles'
  /// coordinates, three columns of `count`.
  void plan_halo(const std::array<const double*, 3>& x, std::size_t count,
                 std::span<const std::pair<std::uint32_t, Eigen::Vector3d>> images, double range_m);
  /// Particles in this rank's halo (after plan_halo()).
  std::size_t halo_size() const { return halo_size_; }
  /// The halo particles' store rows (ParticleStore::pack_rows), in halo order.
  std::vector<double> halo_rows(const ParticleStore& store) const;
  /// Records of `width` doubles, this rank's particles' first: writes the halo's copies of
  /// their owners' records from records + first_halo * width on, in halo order; only the
  /// `count` doubles from `first` on in each record where the rest has not changed.
  void refresh(double* records, std::size_t width, std::size_t first_halo) const {
    refresh(records, width, first_halo, 0, width);
  }
  void refresh(double* records, std::size_t width, std::size_t first_halo, std::size_t first, std::size_t count) const;
  /// Every rank's particles, by rank, into `into` (a store with the same fields) on rank 0;
  /// `into` is left empty on the others.
  void gather(const ParticleStore& store, ParticleStore& into) const;

 private:
  /// Sends `width` doubles a halo particle to each send partner (pack(particles, out) fills
  /// the buffer of the particles it keeps) and writes what the receive partners send, in
  /// halo order, to `into`.
  template <class Pack>
  void exchange_halo(std::size_t width, Pack pack, double* into) const;

  Communicator comm_;
  Eigen::Vector3d domain_lower_m_, domain_upper_m_;
  RcbPartition partition_;
  bool partitioned_ = false;
  /// Per rank: this rank's particles that rank keeps in its halo, ascending.
  std::vector<std::vector<std::uint32_t>> halo_sends_;
  /// The ranks this rank sends halo copies to, and those it receives from with how many
  /// particles from each (ascending ranks: the halo's order).
  std::vector<int> send_partners_, receive_partners_;
  std::vector<std::size_t> received_per_partner_;
  std::size_t halo_size_ = 0;
};

}  // namespace grainflow
