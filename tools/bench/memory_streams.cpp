// grainflow-memory-streams: what the particle store's layout costs once the particles no
// longer fit in the caches. Reads `width` doubles per particle and writes one, either from
// `width` separate arrays (one per component, as ParticleStore::add_field keeps them) or
// from one array with a row per particle (ParticleStore::add_interleaved_fields), for a
// particle count that fits in the caches and one that does not. Prints nanoseconds per
// particle, the best of seven sweeps each.
//
//   grainflow-memory-streams [width...]      (default: 4 8 16 25 48)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

template <class Sweep>
double best_ns_per_particle(std::size_t n, Sweep sweep) {
  double best = 1e30;
  for (int repeat = 0; repeat < 7; ++repeat) {
    const auto start = std::chrono::steady_clock::now();
    sweep();
    const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
    best = std::min(best, took.count());
  }
  return best / double(n) * 1e9;
}

/// ns per particle for `width` separate arrays and for rows of `width`; `sink` keeps the sums.
void measure(std::size_t n, std::size_t width, std::vector<double>& sink) {
  std::vector<std::vector<double>> columns(width, std::vector<double>(n, 1.0));
  std::vector<const double*> column(width);
  for (std::size_t c = 0; c < width; ++c) column[c] = columns[c].data();
  std::vector<double> rows(n * width, 1.0);
  sink.assign(n, 0.0);
  const double separate = best_ns_per_particle(n, [&] {
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0;
      for (std::size_t c = 0; c < width; ++c) sum += column[c][i];
      sink[i] = sum;
    }
  });
  const double interleaved = best_ns_per_particle(n, [&] {
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0;
      const double* row = &rows[i * width];
      for (std::size_t c = 0; c < width; ++c) sum += row[c];
      sink[i] = sum;
    }
  });
  std::printf("%10zu %6zu %14.2f %14.2f\n", n, width, separate, interleaved);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> widths = {4, 8, 16, 25, 48};
  if (argc > 1) {
    widths.clear();
    for (int a = 1; a < argc; ++a) widths.push_back(std::size_t(std::strtoul(argv[a], nullptr, 10)));
  }
  std::vector<double> sink;
  std::printf("%10s %6s %14s %14s\n", "particles", "width", "arrays [ns]", "rows [ns]");
  for (const std::size_t n : {std::size_t(9000), std::size_t(1008000)})
    for (const std::size_t width : widths) measure(n, width, sink);
  return sink.empty() ? 1 : 0;
}
