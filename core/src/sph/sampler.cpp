#include "sampler.hpp"

#include "allocation_error.hpp"
#include "output_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <sstream>

namespace grainflow {

ParticleSampler::ParticleSampler(std::span<const SphSolver::PairPoint> points, const SphSettings& settings,
                                 const Communicator& ranks)
    : points_(points),
      ranks_(ranks),
      mass_(settings.pair_mass()),
      density_(settings.particle_density_kg_per_m3),
      plane_(settings.dimensions == 2),
      plane_y_m_(0.5 * (settings.domain_min_m[1] + settings.domain_max_m[1])),
      kernel_(settings.dimensions) {
  const Eigen::Vector3d& lower_m = settings.domain_min_m;
  const Eigen::Vector3d& upper_m = settings.domain_max_m;
  double h_max = 0;
  for (const auto& p : points) h_max = std::max(h_max, p.h);
  const double range = h_max > 0 ? 2.0 * h_max : (upper_m - lower_m).maxCoeff();  // no points: one cell
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(range);
  grid_ = CellGrid(lower_m - margin, upper_m + margin, range);
  std::vector<std::uint32_t> cell(points.size());
  cell_start_.assign(grid_.cell_count() + 1, 0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    cell[k] = std::uint32_t(grid_.linear_cell_of(points[k].x, points[k].y, points[k].z));
    ++cell_start_[cell[k] + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  sorted_.resize(points.size());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t k = 0; k < points.size(); ++k) sorted_[fill[cell[k]]++] = std::uint32_t(k);
}

ParticleSampler::Sample ParticleSampler::at(const Eigen::Vector3d& x) const {
  Sample s = sums_at(x);
  complete(std::span<Sample>(&s, 1));
  return s;
}

std::vector<ParticleSampler::Sample> ParticleSampler::at_many(std::span<const Eigen::Vector3d> xs) const {
  std::vector<Sample> samples(xs.size());
  for (std::size_t k = 0; k < xs.size(); ++k) samples[k] = sums_at(xs[k]);
  complete(samples);
  return samples;
}

void ParticleSampler::complete(std::span<Sample> sums) const {
  if (ranks_.distributed()) {
    // The eleven sums of each sample, one exchange for them all.
    constexpr std::size_t kSums = 11;
    std::vector<double> packed(kSums * sums.size());
    for (std::size_t k = 0; k < sums.size(); ++k) {
      double* q = &packed[kSums * k];
      q[0] = sums[k].packing_fraction;
      q[1] = sums[k].weight;
      for (int a = 0; a < 3; ++a) q[2 + a] = sums[k].velocity_m_per_s[a];
      for (int c = 0; c < 6; ++c) q[5 + c] = sums[k].stress_Pa[std::size_t(c)];
    }
    ranks_.sum(packed);
    for (std::size_t k = 0; k < sums.size(); ++k) {
      const double* q = &packed[kSums * k];
      sums[k].packing_fraction = q[0];
      sums[k].weight = q[1];
      for (int a = 0; a < 3; ++a) sums[k].velocity_m_per_s[a] = q[2 + a];
      for (int c = 0; c < 6; ++c) sums[k].stress_Pa[std::size_t(c)] = q[5 + c];
    }
  }
  for (Sample& s : sums)
    if (s.weight > 0) {
      s.velocity_m_per_s /= s.weight;
      for (double& v : s.stress_Pa) v /= s.weight;
    }
}

ParticleSampler::Sample ParticleSampler::sums_at(const Eigen::Vector3d& x) const {
  Sample s;
  const double y = plane_ ? plane_y_m_ : x[1];  // 2-D: every point of a line along y samples the same
  const auto c = grid_.cell_of(x[0], y, x[2]);
  const auto dims = grid_.cells();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::array<int, 3> n = {c[0] + dx, c[1] + dy, c[2] + dz};
        if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= dims[0] || n[1] >= dims[1] || n[2] >= dims[2]) continue;
        const std::size_t cell = grid_.linear(n);
        for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
          const auto& p = points_[sorted_[k]];
          const double r = std::sqrt((x[0] - p.x) * (x[0] - p.x) + (y - p.y) * (y - p.y) + (x[2] - p.z) * (x[2] - p.z));
          const double w = kernel_.value(r, p.h);
          if (w == 0) continue;
          s.packing_fraction += mass_ * w / density_;
          const double vw = p.volume * w;
          s.weight += vw;
          s.velocity_m_per_s += vw * Eigen::Vector3d(p.vx, p.vy, p.vz);
          const double rho2 = p.rho * p.rho;
          for (int c6 = 0; c6 < 6; ++c6) s.stress_Pa[c6] += vw * p.s[c6] * rho2;
        }
      }
  return s;
}

FieldGrid sample_grid(const ParticleSampler& sampler, const GridSpec& spec) {
  FieldGrid grid{spec.origin_m, spec.cell_size_m, spec.cells, {}};
  allocating(double(spec.count()) * sizeof(FieldSample),
             fmt::format("the output grid of {} cells (/output/grid/cell_size_m)", spec.count()),
             [&] { grid.samples.resize(spec.count()); });
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t idx = 0; idx < grid.samples.size(); ++idx) {
    const int i = int(idx % std::size_t(grid.cells[0]));
    const int j = int((idx / std::size_t(grid.cells[0])) % std::size_t(grid.cells[1]));
    const int k = int(idx / (std::size_t(grid.cells[0]) * std::size_t(grid.cells[1])));
    grid.samples[idx] = sampler.sums_at(grid.centre(i, j, k));
  }
  sampler.complete(grid.samples);
  return grid;
}

std::vector<GridArray> grid_arrays(const FieldGrid& grid) {
  const std::size_t n = grid.samples.size();
  GridArray packing{"packing_fraction", 1, std::vector<double>(n)};
  GridArray velocity{"velocity_m_per_s", 3, std::vector<double>(3 * n)};
  GridArray stress{"stress_Pa", 6, std::vector<double>(6 * n)};
  GridArray tau_zz{"tau_zz_Pa", 1, std::vector<double>(n)};
  for (std::size_t idx = 0; idx < n; ++idx) {
    const FieldSample& s = grid.samples[idx];
    packing.values[idx] = s.packing_fraction;
    for (int a = 0; a < 3; ++a) velocity.values[3 * idx + a] = s.velocity_m_per_s[a];
    for (int c = 0; c < 6; ++c) stress.values[6 * idx + c] = s.stress_Pa[c];
    tau_zz.values[idx] = s.stress_Pa[2];
  }
  return {packing, velocity, stress, tau_zz};
}

void write_grid_vti(const std::filesystem::path& file, const GridSpec& grid, const std::vector<GridArray>& arrays) {
  std::ostringstream out(std::ios::binary);
  std::uint64_t offset = 0;
  std::string header = "<?xml version=\"1.0\"?>\n";
  header += "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  header += fmt::format("  <ImageData WholeExtent=\"0 {} 0 {} 0 {}\" Origin=\"{:.9g} {:.9g} {:.9g}\" Spacing=\"{:.9g} {:.9g} {:.9g}\">\n",
                        grid.cells[0], grid.cells[1], grid.cells[2], grid.origin_m[0], grid.origin_m[1], grid.origin_m[2],
                        grid.cell_size_m, grid.cell_size_m, grid.cell_size_m);
  header += fmt::format("    <Piece Extent=\"0 {} 0 {} 0 {}\">\n      <CellData>\n", grid.cells[0], grid.cells[1], grid.cells[2]);
  for (const auto& a : arrays) {
    header += fmt::format(
        "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
        a.name, a.components, offset);
    offset += sizeof(std::uint64_t) + a.values.size() * sizeof(double);
  }
  header += "      </CellData>\n    </Piece>\n  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _";
  out << header;
  for (const auto& a : arrays) {
    const std::uint64_t bytes = a.values.size() * sizeof(double);
    out.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
    out.write(reinterpret_cast<const char*>(a.values.data()), std::streamsize(bytes));
  }
  out << "\n  </AppendedData>\n</VTKFile>\n";
  write_file_atomically(file, out.view());
}

}  // namespace grainflow
