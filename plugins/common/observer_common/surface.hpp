#pragma once
// Free surfaces of piles: the top of the material column by column, and the angle of its
// flanks (angle of repose, paper section 5.1 and Fig. 5).

#include <grainflow/observer.hpp>

#include <span>
#include <vector>

namespace grainflow {

/// Highest particle per column of width `column_width_m` along x over [x_min, x_max],
/// among the particles with z in [z_min, z_max). Columns without particles are left out.
/// On many ranks (x, z: this rank's particles) each column's top is the highest over `ranks`.
struct SurfaceProfile {
  std::vector<double> x_m, top_m;
};
SurfaceProfile surface_profile(std::span<const double> x, std::span<const double> z, double x_min, double x_max,
                               double z_min, double z_max, double column_width_m,
                               const RankReduction& ranks = RankReduction());

/// Height of the free surface over x (the top of x's column); -inf where the column is empty.
double surface_height(const SurfaceProfile& profile, double x, double column_width_m);

/// Angles [degrees] of the two flanks of a profile split at x = split_x_m: a straight-line fit
/// of the columns whose heights lie in the middle 20-80 % of that flank's range of heights
/// (leaving out the crest and the toe, where a pile is rounded). NaN for a flank with fewer
/// than three such columns.
struct FlankAngles {
  double left_deg, right_deg;
  double mean_deg() const;  ///< of the flanks that have an angle; NaN if neither
};
FlankAngles flank_angles(const SurfaceProfile& profile, double split_x_m);

/// The profile's outer flanks about x = split_x_m (its crest): on each side, the columns from
/// the side's outer end inward as far as the surface rises. Where it falls on the way by more
/// than a tenth of the side's range of heights (the median of three columns, so that a grain's
/// noise does not count), the side ends at the highest column before the fall. A heap with one
/// crest keeps every column; a heap with two crests and a crater between them (a stream that
/// dug into its top) loses the crater's walls, so that flank_angles() fits the outer slopes.
SurfaceProfile outer_flanks(const SurfaceProfile& profile, double split_x_m);

}  // namespace grainflow
