#pragma once
// The CPU pair-loop driver (OpenMP + SIMD). For a particle i it visits the candidate
// partners j — contiguous index ranges of cell-sorted particles, one per row of cells
// (see CellGrid) — eight at a time, evaluates a physics term's per-pair function on each
// lane and accumulates N sums in fixed lanes. Pairs outside radius h (and j == i) are
// masked out; a window with no partner within h skips the physics term. Because the lane a
// candidate lands in depends only on its place in its range, the sums do not depend on the
// thread count, memory alignment or schedule. The ranges come from a search now
// (find_candidate_ranges) or from a RangeTable found at the last neighbour rebuild.
//
// A physics term provides   void operator()(std::uint32_t j, float dx, float dy, float dz,
//                                           float r2, float (&c)[N]) const
// filling its N contributions for one pair (r_ij = r_i - r_j = (dx, dy, dz)); the driver
// never sees the physics, the physics never sees OpenMP. A CUDA driver would call the same
// per-pair function from one thread per (i, j-chunk).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "core/cell_grid.hpp"
#include "core/parallel_errors.hpp"
#include "core/particles.hpp"

namespace pfsph {

// A particle's candidate partners as n index ranges [begin[r], end[r]).
struct RangeView {
  int n = 0;
  const std::uint32_t* begin = nullptr;
  const std::uint32_t* end = nullptr;
};

struct CandidateRanges {
  static constexpr int kMax = 128;  // 25 rows x (fluid, solid) x (local, ghost) at most
  int n = 0;
  std::uint32_t begin[kMax], end[kMax];
  operator RangeView() const { return {n, begin, end}; }
};

// Which partners a search returns (the particles are sorted by kind, see CellGrid).
enum class Partners { all, fluid_only, solid_only };

// Ranges of particles that can lie within `radius` (<= grid.cut) of particle i now (rows of
// cells clipped to the sphere's chord; per row the fluid, then the solid segment, locals
// then ghosts). A particle's cell is the one it was sorted into at the last rebuild: with
// every particle displaced by at most D since, radius = h + D finds all partners within h
// (Simulation::search_radius).
inline void find_candidate_ranges(const CellGrid& g, double xi, double yi, double zi,
                                  CandidateRanges& cr, double radius,
                                  Partners partners = Partners::all) {
  cr.n = 0;
  const int cy = g.coord(1, yi), cz = g.coord(2, zi);
  const double R = radius, R2 = R * R;
  const std::vector<std::uint32_t>* seg[4];
  int nseg = 0;
  const bool ghosts = !g.ghost_fluid_start.empty();
  if (partners != Partners::solid_only) {
    seg[nseg++] = &g.fluid_start;
    if (ghosts) seg[nseg++] = &g.ghost_fluid_start;
  }
  if (partners != Partners::fluid_only) {
    seg[nseg++] = &g.solid_start;
    if (ghosts) seg[nseg++] = &g.ghost_solid_start;
  }
  for (int dz = -g.reach[2]; dz <= g.reach[2]; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= g.nc[2]) continue;
    const double zlo = g.origin[2] + z * g.cell_size[2], zhi = zlo + g.cell_size[2];
    const double ddz = zi < zlo ? zlo - zi : (zi > zhi ? zi - zhi : 0.0);
    if (ddz >= R) continue;
    for (int dy = -g.reach[1]; dy <= g.reach[1]; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= g.nc[1]) continue;
      const double ylo = g.origin[1] + y * g.cell_size[1], yhi = ylo + g.cell_size[1];
      const double ddy = yi < ylo ? ylo - yi : (yi > yhi ? yi - yhi : 0.0);
      const double d2 = ddy * ddy + ddz * ddz;
      if (d2 >= R2) continue;
      // The row of cells along x, clipped to the sphere's chord at this (y, z) distance.
      const double w = std::sqrt(R2 - d2);
      const int x0 = g.coord(0, xi - w), x1 = g.coord(0, xi + w);
      const std::uint32_t c0 = g.index(x0, y, z), c1 = g.index(x1, y, z) + 1;
      for (int s = 0; s < nseg; ++s) {
        const std::uint32_t b = (*seg[s])[c0], e = (*seg[s])[c1];
        if (b < e) {
          cr.begin[cr.n] = b;
          cr.end[cr.n++] = e;
        }
      }
    }
  }
}

// The same for particle i at its position now.
inline void find_candidate_ranges(const Particles& p, const CellGrid& g, std::size_t i,
                                  CandidateRanges& cr, double radius,
                                  Partners partners = Partners::all) {
  find_candidate_ranges(g, p.x[i], p.y[i], p.z[i], cr, radius, partners);
}

// Positions the pair loop reads: float copies relative to the grid origin (see
// Simulation::refresh_pair_positions), so a relative position costs one float subtraction.
// Float keeps |r_ij| to about 1e-7 of the domain size, and r_ij = -r_ji exactly.
struct PairPositions {
  const float *x, *y, *z;
  std::size_t n;  // particles (locals and ghosts): every index a window may read is below n
};

// Whether any of the 8 candidates at X, Y, Z from lane `first` on lies within 0 < r < h of
// (xi, yi, zi): the cheap test before a window's physics term. With AVX2 it is one compare
// and a movemask (the portable loop's OR reduction costs about as much again); both give
// the same answer, so results do not depend on the build.
inline bool any_partner(const float* X, const float* Y, const float* Z, float xi, float yi,
                        float zi, float h2, int first, int last) {
#if defined(__AVX2__)
  const __m256 dx = _mm256_sub_ps(_mm256_set1_ps(xi), _mm256_loadu_ps(X));
  const __m256 dy = _mm256_sub_ps(_mm256_set1_ps(yi), _mm256_loadu_ps(Y));
  const __m256 dz = _mm256_sub_ps(_mm256_set1_ps(zi), _mm256_loadu_ps(Z));
  // The same operation order as the lanes' r2 (no contraction: -ffp-contract=off).
  const __m256 r2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                  _mm256_mul_ps(dz, dz));
  const __m256 in = _mm256_and_ps(_mm256_cmp_ps(r2, _mm256_set1_ps(h2), _CMP_LT_OQ),
                                  _mm256_cmp_ps(r2, _mm256_setzero_ps(), _CMP_GT_OQ));
  const int lanes = ((1 << last) - 1) & ~((1 << first) - 1);
  return (_mm256_movemask_ps(in) & lanes) != 0;
#else
  int any = 0;
#pragma omp simd reduction(| : any)
  for (int l = 0; l < 8; ++l) {
    const float dx = xi - X[l], dy = yi - Y[l], dz = zi - Z[l];
    const float r2 = dx * dx + dy * dy + dz * dz;
    any |= int((l >= first) & (l < last) & (r2 < h2) & (r2 > 0.0f));
  }
  return any != 0;
#endif
}

#if defined(__AVX512F__)
// 8 floats to 8 doubles (vcvtps2pd; the unmasked _mm512_cvtps_pd draws a false
// -Wmaybe-uninitialized from GCC 12, and __builtin_convertvector splits it in two).
inline __m512d widen_pd(__m256 v) { return _mm512_maskz_cvtps_pd(__mmask8(0xFF), v); }
#endif

// The lane a candidate lands in (sum_pairs): in a range [b, e) its place counted in
// windows of L from b, except in the last, partial window, which holds the L candidates
// ending at e (lanes counted from e - L); a range ending below L has no such window and
// keeps its place from b. Depends only on b, e and j.
constexpr int pair_lane(std::uint32_t b, std::uint32_t e, std::uint32_t j, int L = 8) {
  if (e < std::uint32_t(L)) return int(j - b);
  const std::uint32_t k = b + (j - b) / std::uint32_t(L) * std::uint32_t(L);
  return k + std::uint32_t(L) <= e ? int(j - k) : int(j - (e - std::uint32_t(L)));
}

// sum_pairs for a system of fewer than 2 L particles, where a window may not fit: candidate
// by candidate, each on the lane sum_pairs gives it, so the sums are the same to the bit.
// (Out of line: in sum_pairs itself this path made GCC keep the lane sums in memory.)
template <int N, class Term>
[[gnu::noinline]] void sum_pairs_few(const PairPositions& pos, std::size_t i, RangeView cr,
                                     double h, const Term& term, double (&out)[N]) {
  constexpr int L = 8;
  const float xi = pos.x[i], yi = pos.y[i], zi = pos.z[i];
  const float h2 = float(h * h);
  double acc[N][L] = {};
  for (int r = 0; r < cr.n; ++r) {
    const std::uint32_t b = cr.begin[r], e = cr.end[r];
    for (std::uint32_t j = b; j < e; ++j) {
      const float dx = xi - pos.x[j], dy = yi - pos.y[j], dz = zi - pos.z[j];
      const float r2 = dx * dx + dy * dy + dz * dz;
      if (!(r2 < h2 && r2 > 0.0f)) continue;  // (a masked lane adds zero)
      float c[N];
      term(j, dx, dy, dz, r2, c);
      const int l = pair_lane(b, e, j, L);
      for (int a = 0; a < N; ++a) acc[a][l] += double(c[a]);
    }
  }
  for (int a = 0; a < N; ++a) {
    double s = 0;
    for (int l = 0; l < L; ++l) s += acc[a][l];
    out[a] = s;
  }
}

// Sum a physics term over the partners of i within radius h. out[a] receives sum a.
template <int N, class Term>
inline void sum_pairs(const PairPositions& pos, std::size_t i, RangeView cr, double h,
                      const Term& term, double (&out)[N]) {
  constexpr int L = 8;
  if (pos.n < std::size_t(2 * L)) return sum_pairs_few(pos, i, cr, h, term, out);
  const float xi = pos.x[i], yi = pos.y[i], zi = pos.z[i];
  const float* __restrict X = pos.x;
  const float* __restrict Y = pos.y;
  const float* __restrict Z = pos.z;
  const float h2 = float(h * h);
  alignas(32) double acc[N][L] = {};
#if defined(__AVX512F__)
  __m512d accv[N];  // the lane sums, in registers
  for (int a = 0; a < N; ++a) accv[a] = _mm512_setzero_pd();
#elif defined(__AVX2__)
  __m256d acc_lo[N], acc_hi[N];  // the lane sums, in registers
  for (int a = 0; a < N; ++a) acc_lo[a] = acc_hi[a] = _mm256_setzero_pd();
#endif
#if defined(__AVX2__)
  const __m256 vxi = _mm256_set1_ps(xi), vyi = _mm256_set1_ps(yi), vzi = _mm256_set1_ps(zi);
  const __m256 vh2 = _mm256_set1_ps(h2), vzero = _mm256_setzero_ps();
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
#endif
#if !defined(__AVX2__)
  // Candidate j on lane l: contributions masked unless first <= l < last (lanes below
  // `first` were visited by the previous window, lanes from `last` on lie past the range)
  // and 0 < r < h.
  auto lane = [&](std::size_t j, int l, int first, int last) {
    const float dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
    const float r2 = dx * dx + dy * dy + dz * dz;
    const bool in = (l >= first) & (l < last) & (r2 < h2) & (r2 > 0.0f);  // no short-circuit: SIMD
    const float r2_safe = in ? r2 : h2;   // keeps masked lanes finite
    const float keep = in ? 1.0f : 0.0f;  // multiply, not branch: stays a SIMD select
    float c[N];
    term(j, dx, dy, dz, r2_safe, c);
    for (int a = 0; a < N; ++a) acc[a][l] += double(keep * c[a]);
  };
#endif
  for (int r = 0; r < cr.n; ++r) {
    const std::uint32_t b = cr.begin[r], e = cr.end[r];
    for (std::uint32_t k = b; k < e; k += L) {
      // A window of L contiguous candidates [w, w + L): the chunk itself, or for the last,
      // partial chunk the L candidates ending at e with the already-visited lanes masked;
      // a range ending below L (no L candidates end at e) is one window from b with the
      // lanes past e masked (they hold particles e..b+L-1, which exist: n >= 2 L). Contiguous
      // loads vectorise; the lane of a candidate depends only on b and e (pair_lane).
      std::uint32_t w = k;
      int first = 0, last = L;
      if (k + L > e) {
        if (e >= std::uint32_t(L)) {
          w = e - L;
          first = int(k - w);  // lanes [0, first) belong to the previous window
        } else {
          last = int(e - b);  // (k == b: the range is shorter than L)
        }
      }
#if defined(__AVX2__)
      // The same as the portable loop below (lane()), with the distances computed once for
      // the test and the term, and the lane sums kept in registers (in memory, acc[a][l]
      // cost a store and a load per window). Masked lanes: r2 = h^2, contributions x 0.
      const __m256 dx = _mm256_sub_ps(vxi, _mm256_loadu_ps(X + w));
      const __m256 dy = _mm256_sub_ps(vyi, _mm256_loadu_ps(Y + w));
      const __m256 dz = _mm256_sub_ps(vzi, _mm256_loadu_ps(Z + w));
      const __m256 r2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                      _mm256_mul_ps(dz, dz));
      const __m256 in = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(r2, vh2, _CMP_LT_OQ),
                                                    _mm256_cmp_ps(r2, vzero, _CMP_GT_OQ)),
                                      _mm256_castsi256_ps(_mm256_cmpgt_epi32(
                                          _mm256_set1_epi32(last), iota)));
      const __m256 inw = _mm256_and_ps(in, _mm256_castsi256_ps(_mm256_cmpgt_epi32(
                                               iota, _mm256_set1_epi32(first - 1))));
      // First the distances alone: about a third of the windows hold no partner within h
      // (row ends, rows at the edge of the sphere), and those skip the physics term.
      if (_mm256_movemask_ps(inw) == 0) continue;
      alignas(32) float tdx[L], tdy[L], tdz[L], tr2[L], tkeep[L];
      _mm256_store_ps(tdx, dx);
      _mm256_store_ps(tdy, dy);
      _mm256_store_ps(tdz, dz);
      _mm256_store_ps(tr2, _mm256_blendv_ps(vh2, r2, inw));      // masked lanes: h^2
      _mm256_store_ps(tkeep, _mm256_and_ps(inw, _mm256_set1_ps(1.0f)));  // 1 or 0
      alignas(32) float tc[N][L];
#pragma omp simd
      for (int l = 0; l < L; ++l) {
        float c[N];
        term(std::size_t(w) + l, tdx[l], tdy[l], tdz[l], tr2[l], c);
        for (int a = 0; a < N; ++a) tc[a][l] = tkeep[l] * c[a];
      }
      for (int a = 0; a < N; ++a) {
        const __m256 v = _mm256_load_ps(tc[a]);
#if defined(__AVX512F__)
        accv[a] = _mm512_add_pd(accv[a], widen_pd(v));
#else
        acc_lo[a] = _mm256_add_pd(acc_lo[a], _mm256_cvtps_pd(_mm256_castps256_ps128(v)));
        acc_hi[a] = _mm256_add_pd(acc_hi[a], _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1)));
#endif
      }
#else
      // First the distances alone: about a third of the windows hold no partner within h
      // (row ends, rows at the edge of the sphere), and those skip the physics term.
      if (!any_partner(X + w, Y + w, Z + w, xi, yi, zi, h2, first, last)) continue;
#pragma omp simd
      for (int l = 0; l < L; ++l) lane(std::size_t(w) + l, l, first, last);
#endif
    }
  }
#if defined(__AVX512F__)
  for (int a = 0; a < N; ++a) _mm512_storeu_pd(acc[a], accv[a]);
#elif defined(__AVX2__)
  for (int a = 0; a < N; ++a) {
    _mm256_store_pd(acc[a], acc_lo[a]);
    _mm256_store_pd(acc[a] + 4, acc_hi[a]);
  }
#endif
  for (int a = 0; a < N; ++a) {
    double s = 0;
    for (int l = 0; l < L; ++l) s += acc[a][l];
    out[a] = s;
  }
}

// sum_pairs for a costly term (the force pass): the same sums to the bit, with the term
// evaluated only on the candidates within h. The windows are those of sum_pairs; each
// window's partners within h are packed (AVX-512 compress) into a buffer with their
// distances and the Term::kFields partner fields the term reads (Term::fields, at the
// window's contiguous indices), the term (Term::packed) runs over the buffer sixteen at a
// time, and each window's results are put back onto the window's lanes (an expand, as a
// permute) and added to the lane sums in the windows' order, as sum_pairs adds them. A
// lane masked in sum_pairs adds a zero (0 x a finite term) there and nothing here, which
// leaves its sum the same (the sums start at +0 and never become -0; a term that were NaN
// or infinite on a masked lane, from a partner's fields beyond h, would make sum_pairs'
// sum NaN and not this one's). About 45 % of sum_pairs' lanes in windows with a partner
// lie beyond h (the 100k bench block). Without AVX-512 this is sum_pairs.
struct ExpandIndex {
  std::uint8_t v[256][8];
  constexpr ExpandIndex() : v{} {
    for (int m = 0; m < 256; ++m)
      for (int l = 0, k = 0; l < 8; ++l) {
        v[m][l] = std::uint8_t(k);
        if (m >> l & 1) ++k;
      }
  }
};
inline constexpr ExpandIndex kExpandIndex{};

template <int N, class Term>
inline void sum_pairs_packed(const PairPositions& pos, std::size_t i, RangeView cr, double h,
                             const Term& term, double (&out)[N]) {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  constexpr int L = 8;
  if (pos.n < std::size_t(2 * L)) return sum_pairs_few(pos, i, cr, h, term, out);
  constexpr int kCap = 256;  // packed candidates per batch
  const float xi = pos.x[i], yi = pos.y[i], zi = pos.z[i];
  const float h2 = float(h * h);
  constexpr int kPad = 24;  // room for a window's store past kCap - L and a read past the end
  alignas(64) float bx[kCap + kPad], by[kCap + kPad], bz[kCap + kPad], br2[kCap + kPad];
  constexpr int K = Term::kFields;  // the partner fields the term reads, packed with the rest
  alignas(64) float bf[K][kCap + kPad];
  alignas(64) float bc[N][kCap + kPad];
  std::uint8_t wmask[kCap];  // each listed window holds at least one packed candidate
  int n = 0, nwin = 0;
  __m512d acc[N];  // the 8 lane sums of each of the N sums
  for (int a = 0; a < N; ++a) acc[a] = _mm512_setzero_pd();
  const __m256 vxi = _mm256_set1_ps(xi), vyi = _mm256_set1_ps(yi), vzi = _mm256_set1_ps(zi);
  const __m256 vh2 = _mm256_set1_ps(h2), vzero = _mm256_setzero_ps();
  auto flush = [&]() {
    constexpr int E = 16;  // evaluated E at a time (one AVX-512 register of floats)
    const int padded = (n + E - 1) / E * E;
    for (int k = n; k < padded; ++k) {  // finite padding, never added
      bx[k] = by[k] = bz[k] = 0.0f;
      br2[k] = h2;
      for (int f = 0; f < K; ++f) bf[f][k] = 0.0f;
    }
    for (int k0 = 0; k0 < padded; k0 += E) {
#pragma omp simd simdlen(16)
      for (int l = 0; l < E; ++l) {
        const int k = k0 + l;
        float c[N], v[K];
        for (int f = 0; f < K; ++f) v[f] = bf[f][k];
        term.packed(v, bx[k], by[k], bz[k], br2[k], c);
        for (int a = 0; a < N; ++a) bc[a][k] = c[a];
      }
    }
    // (the last window's load below may read up to 7 entries past `padded`)
    for (int a = 0; a < N; ++a) _mm256_storeu_ps(bc[a] + padded, _mm256_setzero_ps());
    int off = 0;
    for (int w = 0; w < nwin; ++w) {
      const __mmask8 m = wmask[w];
      // lane l of the window takes packed entry popcount(m below l) (an expand, as a permute)
      const __m256i idx = _mm256_cvtepu8_epi32(
          _mm_loadl_epi64(reinterpret_cast<const __m128i*>(kExpandIndex.v[m])));
      for (int a = 0; a < N; ++a) {
        const __m256 v = _mm256_maskz_permutexvar_ps(m, idx, _mm256_loadu_ps(bc[a] + off));
        acc[a] = _mm512_add_pd(acc[a], widen_pd(v));
      }
      off += __builtin_popcount(unsigned(m));
    }
    n = nwin = 0;
  };
  for (int r = 0; r < cr.n; ++r) {
    const std::uint32_t b = cr.begin[r], e = cr.end[r];
    for (std::uint32_t k = b; k < e; k += L) {
      std::uint32_t w = k;  // the window of sum_pairs
      int first = 0, last = L;
      if (k + L > e) {
        if (e >= std::uint32_t(L)) {
          w = e - L;
          first = int(k - w);
        } else {
          last = int(e - b);
        }
      }
      const __m256 dx = _mm256_sub_ps(vxi, _mm256_loadu_ps(pos.x + w));
      const __m256 dy = _mm256_sub_ps(vyi, _mm256_loadu_ps(pos.y + w));
      const __m256 dz = _mm256_sub_ps(vzi, _mm256_loadu_ps(pos.z + w));
      const __m256 r2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                      _mm256_mul_ps(dz, dz));
      const unsigned lanes = ((1u << last) - 1u) & ~((1u << first) - 1u);
      const __mmask8 m = __mmask8(_mm256_cmp_ps_mask(r2, vh2, _CMP_LT_OQ) &
                                  _mm256_cmp_ps_mask(r2, vzero, _CMP_GT_OQ) & lanes);
      if (!m) continue;
      // (compress in registers, then a plain store: the store form is slow on some CPUs)
      _mm256_storeu_ps(bx + n, _mm256_maskz_compress_ps(m, dx));
      _mm256_storeu_ps(by + n, _mm256_maskz_compress_ps(m, dy));
      _mm256_storeu_ps(bz + n, _mm256_maskz_compress_ps(m, dz));
      _mm256_storeu_ps(br2 + n, _mm256_maskz_compress_ps(m, r2));
      for (int f = 0; f < K; ++f)
        _mm256_storeu_ps(bf[f] + n, _mm256_maskz_compress_ps(m, _mm256_loadu_ps(term.fields[f] + w)));
      wmask[nwin++] = m;
      n += __builtin_popcount(unsigned(m));
      if (n > kCap - L) flush();
    }
  }
  if (nwin > 0) flush();
  for (int a = 0; a < N; ++a) {
    alignas(64) double lane[L];
    _mm512_store_pd(lane, acc[a]);
    double s = 0;
    for (int l = 0; l < L; ++l) s += lane[l];
    out[a] = s;
  }
#else
  sum_pairs(pos, i, cr, h, term, out);
#endif
}

// Parallel loop over the selected local particles i in [begin, end) (a kind's segment of
// the cell-sorted locals, so consecutive i are neighbours in space): for each, find its
// candidate partners within `radius` and call body(i, ranges). Dynamic schedule over
// chunks: load balance; the sums do not depend on which thread does a particle.
template <class Select, class Body>
void for_each_particle(const Particles& p, const CellGrid& grid, std::size_t begin,
                       std::size_t end, double radius, Partners partners, Select&& select,
                       Body&& body) {
  constexpr long kChunk = 64;
  const long nchunks = (long(end) - long(begin) + kChunk - 1) / kChunk;
#pragma omp parallel
  {
    CandidateRanges cr;
#pragma omp for schedule(dynamic, 1)
    for (long k = 0; k < nchunks; ++k) {
      const std::size_t b = begin + std::size_t(k * kChunk);
      const std::size_t e = std::min(end, b + std::size_t(kChunk));
      for (std::size_t i = b; i < e; ++i) {
        if (!select(i)) continue;
        find_candidate_ranges(p, grid, i, cr, radius, partners);
        body(i, cr);
      }
    }
  }
}

// Candidate ranges of the particles [first, last), found once at a neighbour rebuild and
// kept until the next one (CSR: 8 bytes a range, about 25 ranges a particle). Found with
// radius cut = h (1 + skin) from the positions at the rebuild, they hold every partner
// within h until the next rebuild: a particle and its partner each move by at most D, and
// the rebuild rule keeps h + 2 D <= cut (see Simulation::step). The pair passes of a step
// then read the ranges instead of searching the cell rows again (two passes a step, a
// rebuild every few steps).
class RangeTable {
 public:
  // position(k, x, y, z) gives the position to search around for particle first + k;
  // include(k) false gives it no ranges.
  template <class Position, class Include>
  void build(const CellGrid& g, std::size_t first, std::size_t last, double radius,
             Partners partners, Position&& position, Include&& include);
  template <class Position>
  void build(const CellGrid& g, std::size_t first, std::size_t last, double radius,
             Partners partners, Position&& position) {
    build(g, first, last, radius, partners, position, [](std::size_t) { return true; });
  }
  bool covers(std::size_t first, std::size_t last) const {
    return first == first_ && last == last_ && offset_.size() == last - first + 1;
  }
  RangeView of(std::size_t i) const {
    const std::size_t k = i - first_;
    const std::uint32_t o = offset_[k];
    return {int(offset_[k + 1] - o), begin_.data() + o, end_.data() + o};
  }
  std::size_t bytes() const {
    return (offset_.capacity() + begin_.capacity() + end_.capacity()) * sizeof(std::uint32_t);
  }
  // After particles were removed without a rebuild: new_index[x] is the number of surviving
  // particles with index < x (x up to the old size), dead[x] whether x was removed. Rows of
  // removed particles go, every range keeps its survivors, empty ranges go: the table equals
  // one found anew (same positions, the starts mapped the same way).
  void drop(const std::vector<std::uint32_t>& new_index, const std::vector<std::uint8_t>& dead);

 private:
  std::size_t first_ = 0, last_ = 0;
  std::vector<std::uint32_t> offset_{0}, begin_, end_;
};

template <class Position, class Include>
void RangeTable::build(const CellGrid& g, std::size_t first, std::size_t last, double radius,
                       Partners partners, Position&& position, Include&& include) {
  // Each chunk's buffer below is sized for the last build's ranges per particle that had
  // any and a little more, so that it rarely grows (each growth copies it).
  std::size_t rows = 0;
  for (std::size_t k = 0; k + 1 < offset_.size(); ++k) rows += offset_[k + 1] > offset_[k] ? 1 : 0;
  const std::size_t per_particle = rows > 0 ? offset_.back() / rows + 2 : 32;
  first_ = first;
  last_ = last;
  const long n = long(last) - long(first);
  offset_.assign(std::size_t(n) + 1, 0);
  // Each chunk of particles finds its ranges into its own buffer (the counts go straight
  // into offset_), then the buffers are placed after the prefix sum: where a particle's
  // ranges go depends only on the counts, not on the threads.
  constexpr long kChunk = 1024;
  const long nchunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<std::uint32_t>> found(std::size_t(std::max(nchunks, 0L)));
  ParallelErrors errors;  // (the buffers may meet bad_alloc)
#pragma omp parallel
  {
    CandidateRanges cr;
#pragma omp for schedule(dynamic, 1)
    for (long c = 0; c < nchunks; ++c) {
      errors.run([&] {
        auto& buf = found[std::size_t(c)];
        // (for the particles it includes: all the chunks' buffers live at once, and a table
        // of the solids near the fluid includes few of a wall's; sized for every particle,
        // the first build of a 6-million-solid wall took 1.5 GB for them)
        std::size_t included = 0;
        for (long k = c * kChunk; k < std::min(n, (c + 1) * kChunk); ++k) included += include(std::size_t(k)) ? 1 : 0;
        buf.reserve(2 * per_particle * included);
        for (long k = c * kChunk; k < std::min(n, (c + 1) * kChunk); ++k) {
          if (!include(std::size_t(k))) continue;  // (offset_ stays 0: no ranges)
          double x, y, z;
          position(std::size_t(k), x, y, z);
          find_candidate_ranges(g, x, y, z, cr, radius, partners);
          offset_[std::size_t(k) + 1] = std::uint32_t(cr.n);
          for (int r = 0; r < cr.n; ++r) {
            buf.push_back(cr.begin[r]);
            buf.push_back(cr.end[r]);
          }
        }
      });
    }
  }
  errors.rethrow();
  // (the offsets are 32-bit, half the table's memory: about 2e8 particles of one process at
  // 21 ranges each reach 2^32, which must stop the run, not wrap the offsets)
  std::uint64_t running = 0;
  for (long k = 0; k < n; ++k) {
    running += offset_[std::size_t(k) + 1];
    if (running > std::uint64_t(UINT32_MAX))
      throw std::length_error(
          "the neighbour table of this process would hold more than 2^32 cell ranges (" + std::to_string(n) +
          " particles in it): run on more processes (mpirun -np N), each then holds a slab's share");
    offset_[std::size_t(k) + 1] = std::uint32_t(running);
  }
  // Grown by a little more than needed, not doubled (vector growth): the table is most of
  // the neighbour structure's memory.
  const std::size_t total = offset_.back();
  if (total > begin_.capacity()) {
    begin_.reserve(total + total / 64);
    end_.reserve(total + total / 64);
  }
  begin_.resize(total);
  end_.resize(total);
#pragma omp parallel for schedule(dynamic, 1)
  for (long c = 0; c < nchunks; ++c) {
    const auto& buf = found[std::size_t(c)];
    const std::size_t o = offset_[std::size_t(c * kChunk)];
    for (std::size_t r = 0; 2 * r < buf.size(); ++r) {
      begin_[o + r] = buf[2 * r];
      end_[o + r] = buf[2 * r + 1];
    }
  }
}

inline void RangeTable::drop(const std::vector<std::uint32_t>& new_index,
                             const std::vector<std::uint8_t>& dead) {
  std::vector<std::uint32_t> offset{0};
  offset.reserve(offset_.size());
  std::size_t out = 0;
  for (std::size_t k = 0; k + 1 < offset_.size(); ++k) {
    if (dead[first_ + k]) continue;
    for (std::uint32_t r = offset_[k]; r < offset_[k + 1]; ++r) {
      const std::uint32_t b = new_index[begin_[r]], e = new_index[end_[r]];
      if (b < e) { begin_[out] = b; end_[out++] = e; }
    }
    offset.push_back(std::uint32_t(out));
  }
  begin_.resize(out);
  end_.resize(out);
  offset_ = std::move(offset);
  first_ = new_index[first_];
  last_ = first_ + offset_.size() - 1;
}

// for_each_particle with the ranges from a table (built for a range covering [begin, end)).
template <class Body>
void for_each_listed(const RangeTable& table, std::size_t begin, std::size_t end, Body&& body) {
  constexpr long kChunk = 64;
  const long nchunks = (long(end) - long(begin) + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(dynamic, 1)
  for (long k = 0; k < nchunks; ++k) {
    const std::size_t b = begin + std::size_t(k * kChunk);
    const std::size_t e = std::min(end, b + std::size_t(kChunk));
    for (std::size_t i = b; i < e; ++i) body(i, table.of(i));
  }
}

}  // namespace pfsph
