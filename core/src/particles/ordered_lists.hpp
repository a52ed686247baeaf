#pragma once
// Variable-length lists, one per item, built in parallel and joined in item order whatever
// the number of threads (neighbour lists, the deposit's cell weights).

#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace grainflow {

/// append(i, list) appends item i's entries to `list`, for every item i in [0, n). Thread t
/// takes the items [n t / T, n (t + 1) / T) into scratch[t], so that the lists joined in
/// thread order are the entries in item order. On return item i's entries are
/// joined[offsets[i], offsets[i + 1]). The caller keeps `scratch`: once it has grown,
/// repeated builds allocate nothing.
template <class Entry, class Append>
void build_ordered_lists(std::size_t n, std::vector<std::vector<Entry>>& scratch, std::vector<std::uint32_t>& offsets,
                         std::vector<Entry>& joined, Append&& append) {
  const int threads = omp_get_max_threads();
  scratch.resize(std::size_t(threads));
  for (auto& list : scratch) list.clear();  // the region may get fewer threads than asked for
  offsets.assign(n + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = std::size_t(omp_get_thread_num()), T = std::size_t(omp_get_num_threads());
    std::vector<Entry>& list = scratch[t];
    for (std::size_t i = n * t / T; i < n * (t + 1) / T; ++i) {
      const std::size_t before = list.size();
      append(i, list);
      offsets[i + 1] = std::uint32_t(list.size() - before);
    }
  }
  std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
  joined.resize(offsets[n]);
  // The join, each list copied by a thread of its own to where the lists before it end.
  std::vector<std::size_t> start(scratch.size() + 1, 0);
  for (std::size_t t = 0; t < scratch.size(); ++t) start[t + 1] = start[t] + scratch[t].size();
  const std::ptrdiff_t lists = std::ptrdiff_t(scratch.size());
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t t = 0; t < lists; ++t)
    std::copy(scratch[std::size_t(t)].begin(), scratch[std::size_t(t)].end(), joined.begin() + std::ptrdiff_t(start[std::size_t(t)]));
}

}  // namespace grainflow
