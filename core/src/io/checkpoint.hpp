#pragma once
// Checkpoints: everything a run needs to continue, in one file with a checksum.
//
// Layout (little-endian): the line "GRAINFLOW-CHECKPOINT 1\n", a uint64 header length, the
// header (JSON: versions, clock, removed walls, plugins, the list of fields), the values of
// every field component as N doubles, the air's state (header "air_state_values" doubles),
// and a uint64 FNV-1a checksum of all that precedes it.
//
// In pieces (a run on many ranks): the file holds no particles, and its header's "pieces"
// lists the files beside it that do, one a rank (<file>.pieces/rank_RRRRR.chk, each itself a
// checkpoint of that rank's particles), with each piece's particles and checksum. A reader on
// any rank count reads them all between its ranks.

#include "particle_store.hpp"
#include "sph_solver.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow {

struct CheckpointInfo {
  SphSolver::ClockState clock;
  std::vector<std::string> removed_walls;
  nlohmann::json plugins;  ///< [{kind, name, version}]
  double particle_mass_kg = 0;
  int dimensions = 3;
  nlohmann::json observers = nlohmann::json::object();  ///< each observer's save_state() by its name
  std::vector<double> air_state;  ///< the air and its coupling (GrainAirExchange::save_state()), or empty
  /// "settling" (a run continued from it settles on) or "running" (the run proper).
  std::string phase = "running";
  /// The run loop's own state (its schedules, collections and averages), so that a run
  /// continued from the checkpoint writes what the uninterrupted run writes.
  nlohmann::json run_state = nlohmann::json::object();
  /// In pieces: [{"file" (relative to the checkpoint's folder), "particles", "checksum"}];
  /// empty for a checkpoint that holds its particles.
  nlohmann::json pieces = nlohmann::json::array();
};

void write_checkpoint(const std::filesystem::path& file, const ParticleStore& store, const CheckpointInfo& info);
/// The bytes write_checkpoint() writes.
std::string checkpoint_bytes(const ParticleStore& store, const CheckpointInfo& info);
/// The pieces a checkpoint of many ranks lists, relative to its folder: piece_file(file, r)
/// is rank r's ("final.chk" -> "final.chk.pieces/rank_00001.chk").
std::filesystem::path piece_file(const std::filesystem::path& file, int rank);
/// A rank's share of a checkpoint written whole or in pieces, into `store` (resized to what
/// it reads): of a whole one every particle (the rank keeps its own later), of one in pieces
/// the pieces k with k % ranks == rank (`in_pieces` says which). `case_particles` is the
/// case's number of particles, which the checkpoint must hold. The checks and messages of
/// read_checkpoint(), and a piece whose checksum is not the one its checkpoint lists is
/// refused (a piece of another checkpoint).
CheckpointInfo read_checkpoint_share(const std::filesystem::path& file, ParticleStore& store, int rank, int ranks,
                                     std::size_t case_particles, std::vector<std::string>& missing,
                                     std::vector<std::string>& ignored, bool& in_pieces);

/// Reads a checkpoint into `store`, which must hold as many particles as the checkpoint.
/// Fields of the store that the checkpoint lacks keep their initial values and are listed in
/// `missing`; fields of the checkpoint that the store lacks are listed in `ignored`. Throws
/// InputError for a file that is not a checkpoint, is truncated, fails its checksum, has a
/// header with a key missing or a clock that cannot be (a negative or non-finite time), holds
/// another number of particles, or a value that is not finite.
CheckpointInfo read_checkpoint(const std::filesystem::path& file, ParticleStore& store,
                               std::vector<std::string>& missing, std::vector<std::string>& ignored);
/// The checksum a checkpoint ends with (its last 8 bytes): FNV-1a 64 of all the
/// bytes before it.
std::uint64_t checkpoint_checksum(std::string_view bytes);
/// The checksum a checkpoint's bytes end with, as stored (0 for fewer than 8 bytes).
std::uint64_t stored_checksum(std::string_view bytes);
/// read_checkpoint() on the file's bytes; `source` names it in the messages.
CheckpointInfo parse_checkpoint(const std::string& bytes, const std::string& source, ParticleStore& store,
                                std::vector<std::string>& missing, std::vector<std::string>& ignored);

}  // namespace grainflow
