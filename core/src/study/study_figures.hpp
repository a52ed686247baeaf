#pragma once
// The study's figures (SVG), written with study.md.

#include "study.hpp"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace grainflow {

/// The variants a figure compares: each one's name (its axis values, "sealed, on, off"), and
/// the axes those values are of ("bin, voidage, displacement"), for the caption.
struct FigureVariants {
  std::string axes;
  std::vector<std::string> names;
};

/// One metric against the variants: each replicate, their mean with its standard error, and
/// the metric's reference band. `values[k]` are variant k's finished replicates.
void write_metric_figure(const std::filesystem::path& file, const StudyMetric& metric, const FigureVariants& variants,
                         const std::vector<std::vector<double>>& values);

/// One column of series.csv against time, per variant the mean over its replicates with a band
/// of one standard deviation. `series[k][r]` are replicate r of variant k's (t [s], value) rows.
void write_series_band_figure(const std::filesystem::path& file, const std::string& column, const std::string& unit,
                              const FigureVariants& variants,
                              const std::vector<std::vector<std::vector<std::pair<double, double>>>>& series);

}  // namespace grainflow
