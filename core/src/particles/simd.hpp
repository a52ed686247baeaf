#pragma once
// Eight doubles as one value (GCC and Clang vector extensions; an AVX-512 register where
// the build targets one, pairs or quadruples of narrower registers elsewhere), and the 8x8
// transpose that turns eight neighbours' records into eight fields: the neighbour loops
// load whole cache lines instead of gathering one field at a time.

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace grainflow::simd {

using v8d = double __attribute__((vector_size(64)));

inline v8d broadcast(double x) { return v8d{} + x; }

/// Rows r[0..7] of eight doubles into columns c[0..7]: c[f][l] = r[l][f].
inline void transpose8(const v8d r[8], v8d c[8]) {
  v8d t[8], u[8];
  for (int i = 0; i < 8; i += 2) {
    t[i] = __builtin_shufflevector(r[i], r[i + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    t[i + 1] = __builtin_shufflevector(r[i], r[i + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  for (int i = 0; i < 8; i += 4)
    for (int j = 0; j < 2; ++j) {
      u[i + j] = __builtin_shufflevector(t[i + j], t[i + j + 2], 0, 1, 8, 9, 4, 5, 12, 13);
      u[i + j + 2] = __builtin_shufflevector(t[i + j], t[i + j + 2], 2, 3, 10, 11, 6, 7, 14, 15);
    }
  for (int j = 0; j < 4; ++j) {
    c[j] = __builtin_shufflevector(u[j], u[j + 4], 0, 1, 2, 3, 8, 9, 10, 11);
    c[j + 4] = __builtin_shufflevector(u[j], u[j + 4], 4, 5, 6, 7, 12, 13, 14, 15);
  }
}

inline v8d sqrt(v8d x) {
  v8d r;
  for (int l = 0; l < 8; ++l) r[l] = __builtin_sqrt(x[l]);
  return r;
}

/// Bit l set where a[l] < b[l].
inline unsigned less_mask(v8d a, v8d b) {
#if defined(__AVX512F__)
  return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ);  // one instruction where GCC's generic code takes a dozen
#else
  const auto less = a < b;  // -1 or 0 per lane
  unsigned bits = 0;
  for (int l = 0; l < 8; ++l) bits |= unsigned(less[l] & 1) << l;
  return bits;
#endif
}

/// Sum of the eight lanes, in a fixed order.
inline double sum(v8d v) {
  double s = 0;
  for (int l = 0; l < 8; ++l) s += v[l];
  return s;
}

/// sum() of eight vectors at once: out[a] = sum(v[a]), the same additions in the same order
/// (0 + lane 0 + lane 1 ... + lane 7), as seven vector additions after one transpose
/// instead of 56 scalar ones.
inline void sum8(const v8d v[8], double out[8]) {
  v8d lanes[8];
  transpose8(v, lanes);  // lanes[l][a] = v[a][l]
  v8d total = v8d{} + lanes[0];
  for (int l = 1; l < 8; ++l) total += lanes[l];
  for (int a = 0; a < 8; ++a) out[a] = total[a];
}

}  // namespace grainflow::simd
