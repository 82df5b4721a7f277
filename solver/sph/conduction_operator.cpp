#include "solver/sph/conduction_operator.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

#ifdef __AVX2__
#include <immintrin.h>
#endif

#include "solver/base/parallel.hpp"
#include "solver/core/particles.hpp"

namespace lpbf::sph {

using neighbors::Box;
using neighbors::Positions;

double conduction_weight(const ConductionGeometry& g, double r) {
  return -4.0 * g.weight_scale * r * kernel_dWdr(g.kernel, r, g.h_m) / (r * r + g.eta2_m2());
}

double lattice_laplacian_moment(KernelKind kernel, double h_over_p) {
  ConductionGeometry g;
  g.kernel = kernel;
  g.h_m = h_over_p;   // p = 1
  const int reach = static_cast<int>(std::ceil(g.support_m()));
  double sum = 0.0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int l = -reach; l <= reach; ++l) {
        const double r = std::sqrt(double(i * i + j * j + l * l));
        if (r > 0.0) sum += conduction_weight(g, r) * double(i * i);
      }
  return 0.25 * sum;
}

namespace {
// The pairs of particles with unequal smoothing lengths: for each pair of h levels (L, M), a cell
// grid of the level-M particles with cells of the pair support 2 h_LM, searched from every
// level-L particle, so no row scans the neighbourhood of the coarsest support.
void build_unequal_pairs(const Positions& p, const Box& box, const double* h,
                         const neighbors::GroupFilter& filter, neighbors::PairList& out) {
  const std::size_t n = p.n;
  std::vector<double> levels(h, h + n);
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  std::vector<std::uint8_t> level(n);
  for (std::size_t i = 0; i < n; ++i)
    level[i] = static_cast<std::uint8_t>(std::lower_bound(levels.begin(), levels.end(), h[i]) - levels.begin());
  const std::size_t L = levels.size();
  struct Subset {
    std::vector<double> x, y, z;
    std::vector<std::uint32_t> id;
  };
  std::vector<Subset> sub(L);
  for (std::size_t i = 0; i < n; ++i) {
    Subset& m = sub[level[i]];
    m.x.push_back(p.x[i]);
    m.y.push_back(p.y[i]);
    m.z.push_back(p.z[i]);
    m.id.push_back(static_cast<std::uint32_t>(i));
  }
  // grids[a * L + b]: level-b particles in cells of the (a, b) pair support.
  std::vector<neighbors::CellGrid> grids(L * L);
  for (std::size_t a = 0; a < L; ++a)
    for (std::size_t b = 0; b < L; ++b)
      grids[a * L + b].build({sub[b].x.data(), sub[b].y.data(), sub[b].z.data(), sub[b].id.size()},
                             kKernelSupport * 0.5 * (levels[a] + levels[b]), box);
  const double C2 = filter.cross_radius * filter.cross_radius;
  // Two passes (count, then fill) over the same candidates: one row's search is independent.
  const auto row = [&](std::size_t i, auto&& emit) {
    const std::size_t la = level[i];
    for (std::size_t lb = 0; lb < L; ++lb) {
      const double S = kKernelSupport * 0.5 * (h[i] + levels[lb]), S2 = S * S;
      const Subset& m = sub[lb];
      grids[la * L + lb].for_each_candidate(p.x[i], p.y[i], p.z[i], [&](std::uint32_t k) {
        const std::uint32_t j = m.id[k];
        if (j == i) return;
        const double dx = box.wrap(0, p.x[i] - m.x[k]), dy = box.wrap(1, p.y[i] - m.y[k]), dz = box.wrap(2, p.z[i] - m.z[k]);
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (!(r2 < S2)) return;
        if (filter.group && filter.group[i] != filter.group[j] && !(r2 < C2)) return;
        emit(j);
      });
    }
  };
  out.row_start.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t c = 0;
    row(i, [&](std::uint32_t) { ++c; });
    out.row_start[i + 1] = c;
  }
  for (std::size_t i = 0; i < n; ++i) out.row_start[i + 1] += out.row_start[i];
  out.col.resize(out.row_start[n]);
#pragma omp parallel for schedule(dynamic, 256) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t k = out.row_start[i];
    row(i, [&](std::uint32_t j) { out.col[k++] = j; });
    std::sort(out.col.begin() + std::ptrdiff_t(out.row_start[i]), out.col.begin() + std::ptrdiff_t(k));
  }
}
}  // namespace

void FrozenConduction::build(const Positions& p, const Box& box, const ConductionGeometry& g, const double* V,
                             const std::int32_t* grain_id, const double* h) {
  const double contact = g.contact_m > 0.0 ? g.contact_m : g.support_m();
  if (h) {
    build_unequal_pairs(p, box, h, {grain_id, contact}, pairs_);
  } else {
    neighbors::CellGrid grid;
    neighbors::build_pairs(p, g.support_m(), box, grid, pairs_, {grain_id, contact});
  }
  build_upper(p, box, g, V, h);
}

void FrozenConduction::build_upper(const Positions& p, const Box& box, const ConductionGeometry& g, const double* V,
                                   const double* h) {
  const std::size_t n = p.n;
  const std::size_t* rs = pairs_.row_start.data();
  const std::uint32_t* col = pairs_.col.data();
  // Row a as stored: ascending columns (the adds to the upper ends walk memory forwards), first
  // in groups of four, each a window [c, c + 4) holding at least kRunMin of the row's columns,
  // the missing ones as padding of weight 0 (c + 3 < n), stored in lane order (c, c+2, c+1, c+3):
  // the sweep reads a group's (T, k) as two 32-byte loads and adds to its P as one vector
  // ("Half-list sweep"); then the other columns. Returns the number of groups.
  constexpr std::size_t kRunMin = 3;
  const auto layout = [&](std::size_t a, std::vector<std::uint32_t>& sorted, std::vector<std::uint32_t>& out,
                          std::vector<std::uint8_t>& pad) {
    sorted.clear();
    for (std::size_t j = rs[a]; j < rs[a + 1]; ++j)
      if (col[j] > a) sorted.push_back(col[j]);
    std::sort(sorted.begin(), sorted.end());
    out.clear();
    pad.clear();
    std::size_t rest = 0;   // the other columns, moved to the front of `sorted` as they come
    // Columns in the window starting at sorted[i] (0 where it would reach past n).
    const auto members = [&](std::size_t i) {
      std::size_t r = i;
      while (r < sorted.size() && sorted[r] < sorted[i] + 4) ++r;
      return std::size_t(sorted[i]) + 3 < n ? r - i : 0;
    };
    for (std::size_t i = 0; i < sorted.size();) {
      const std::size_t m = members(i);
      // A window one column on that holds more leaves this column to the others.
      if (m < kRunMin || (m < 4 && i + 1 < sorted.size() && members(i + 1) > m)) {
        sorted[rest++] = sorted[i++];
        continue;
      }
      const std::uint32_t c = sorted[i];
      for (const std::uint32_t l : {0u, 2u, 1u, 3u}) {
        out.push_back(c + l);
        pad.push_back(!std::binary_search(sorted.begin() + std::ptrdiff_t(i), sorted.begin() + std::ptrdiff_t(i + m), c + l));
      }
      i += m;
    }
    const std::size_t groups = out.size() / 4;
    for (std::size_t i = 0; i < rest; ++i) {
      out.push_back(sorted[i]);
      pad.push_back(0);
    }
    return groups;
  };
  upper_.row_start.assign(n + 1, 0);
  runs4_.assign(n, 0);
#pragma omp parallel if (n >= kParallelMin)
  {
    std::vector<std::uint32_t> sorted, out;
    std::vector<std::uint8_t> pad;
#pragma omp for schedule(static)
    for (std::size_t a = 0; a < n; ++a) {
      runs4_[a] = static_cast<std::uint32_t>(layout(a, sorted, out, pad));
      upper_.row_start[a + 1] = out.size();
    }
  }
  for (std::size_t a = 0; a < n; ++a) upper_.row_start[a + 1] += upper_.row_start[a];
  // Padded past the end: a row's last vector of four may read up to three entries beyond it.
  upper_.col.assign(upper_.nnz() + 3, 0);
  w_.assign(upper_.nnz() + 3, 0.0f);
  std::size_t reach = 0, stored = 0;   // largest b - a written to; pairs stored (not padding)
#pragma omp parallel reduction(max : reach) reduction(+ : stored) if (n >= kParallelMin)
  {
    std::vector<std::uint32_t> sorted, out;
    std::vector<std::uint8_t> pad;
#pragma omp for schedule(static)
    for (std::size_t a = 0; a < n; ++a) {
      layout(a, sorted, out, pad);
      ConductionGeometry gab = g;
      for (std::size_t i = 0; i < out.size(); ++i) {
        const std::size_t j = upper_.row_start[a] + i;
        const std::uint32_t b = out[i];
        upper_.col[j] = b;
        reach = std::max(reach, std::size_t(b) - a);
        if (pad[i]) continue;
        ++stored;
        if (h) gab.h_m = 0.5 * (h[a] + h[b]);   // the pair's h ("Unequal particles")
        const double dx = box.wrap(0, p.x[a] - p.x[b]), dy = box.wrap(1, p.y[a] - p.y[b]), dz = box.wrap(2, p.z[a] - p.z[b]);
        w_[j] = static_cast<float>(conduction_weight(gab, std::sqrt(dx * dx + dy * dy + dz * dz)) * (V[a] * V[b]));
      }
    }
  }
  stored_pairs_ = stored;
  // Blocks of whole chunks, at least `reach` rows wide: a block adds to its own rows and to at
  // most `reach` rows past its end, i.e. into the next block only, so the even blocks can run
  // at the same time, then the odd ones. Fixed by the pairs alone, not by the thread count.
  const std::size_t R = kChunkRows;
  block_rows_ = std::max<std::size_t>(R, (reach + R - 1) / R * R);
  const std::size_t chunks = (n + R - 1) / R;
  chunk_low_.resize(chunks);
  for (std::size_t c = 0; c < chunks; ++c) chunk_low_[c] = static_cast<std::uint32_t>(c);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t j = upper_.row_start[a]; j < upper_.row_start[a + 1]; ++j) {
      std::uint32_t& low = chunk_low_[upper_.col[j] / R];
      low = std::min(low, static_cast<std::uint32_t>(a / R));
    }
  Tk_.assign(2 * n, 0.0);
  listed_.assign(n, 0);
  lower_.assign(n, 0);
  chunk_listed_.assign(chunks, 0);
  chunk_visit_.assign(chunks, 0);
}

std::vector<float> FrozenConduction::full_weights() const {
  const std::size_t n = pairs_.rows();
  // The stored rows by ascending column, for the look-ups.
  std::vector<std::pair<std::uint32_t, float>> by_col(upper_.nnz());
  for (std::size_t j = 0; j < by_col.size(); ++j) by_col[j] = {upper_.col[j], w_[j]};
  for (std::size_t a = 0; a < n; ++a)
    std::sort(by_col.begin() + std::ptrdiff_t(upper_.row_start[a]), by_col.begin() + std::ptrdiff_t(upper_.row_start[a + 1]));
  const auto stored = [&](std::uint32_t lo, std::uint32_t hi) {
    const auto first = by_col.begin() + std::ptrdiff_t(upper_.row_start[lo]);
    const auto last = by_col.begin() + std::ptrdiff_t(upper_.row_start[lo + 1]);
    const auto it = std::lower_bound(first, last, std::pair<std::uint32_t, float>{hi, -INFINITY});
    return it != last && it->first == hi ? it->second : 0.0f;
  };
  std::vector<float> w(pairs_.nnz(), 0.0f);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t j = pairs_.row_start[a]; j < pairs_.row_start[a + 1]; ++j) {
      const std::uint32_t b = pairs_.col[j];
      w[j] = b > a ? stored(static_cast<std::uint32_t>(a), b) : stored(b, static_cast<std::uint32_t>(a));
    }
  return w;
}

namespace {
// Half-list sweep: each stored pair (a < b) gives the flux f = g_ab kbar_ab (T_b - T_a) once,
// P_a += f and P_b -= f, so a pair costs one column, one weight, one (T_b, k_b) and one division
// where the full rows paid for two of each. The sweep is bound by instructions per non-zero, not
// by the pair stream (docs/thermal-solver.md, "Performance of the frozen step"): every neighbour
// needs T_b and k_b from scattered places, and AVX2 has no gather that beats scalar loads on this
// machine kind. With T and k interleaved in one array (Interleaved) the pair of values is one
// 16-byte load, and two neighbours' pairs make the T and k vectors with one unpack each.
// Separate reads the two arrays directly, in the same lanes and the same order, so both loaders
// give the same bits: which one a sweep uses changes nothing in the result.
struct Separate {
  const double* T;
  const double* k;
  double T_at(std::uint32_t b) const { return T[b]; }
  double k_at(std::uint32_t b) const { return k[b]; }
#ifdef __AVX2__
  // (T, k) of neighbours c[0..3], lanes 0..3.
  void load4(const std::uint32_t* c, __m256d& Tb, __m256d& kb) const {
    Tb = _mm256_set_pd(T[c[3]], T[c[2]], T[c[1]], T[c[0]]);
    kb = _mm256_set_pd(k[c[3]], k[c[2]], k[c[1]], k[c[0]]);
  }
  // (T, k) of c0 .. c0 + 3 in lanes (c0, c0 + 2, c0 + 1, c0 + 3).
  void load_run4(std::uint32_t c0, __m256d& Tb, __m256d& kb) const {
    Tb = _mm256_permute4x64_pd(_mm256_loadu_pd(T + c0), 0xD8);
    kb = _mm256_permute4x64_pd(_mm256_loadu_pd(k + c0), 0xD8);
  }
#endif
};
struct Interleaved {
  const double* Tk;   // T_0, k_0, T_1, k_1, ...
  double T_at(std::uint32_t b) const { return Tk[2 * std::size_t(b)]; }
  double k_at(std::uint32_t b) const { return Tk[2 * std::size_t(b) + 1]; }
#ifdef __AVX2__
  void load4(const std::uint32_t* c, __m256d& Tb, __m256d& kb) const {
    const auto two = [&](std::uint32_t lo, std::uint32_t hi) {
      return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(Tk + 2 * std::size_t(lo))),
                                  _mm_loadu_pd(Tk + 2 * std::size_t(hi)), 1);
    };
    const __m256d v02 = two(c[0], c[2]), v13 = two(c[1], c[3]);   // (T0 k0 T2 k2), (T1 k1 T3 k3)
    Tb = _mm256_unpacklo_pd(v02, v13);
    kb = _mm256_unpackhi_pd(v02, v13);
  }
  void load_run4(std::uint32_t c0, __m256d& Tb, __m256d& kb) const {
    const __m256d v01 = _mm256_loadu_pd(Tk + 2 * std::size_t(c0)), v23 = _mm256_loadu_pd(Tk + 2 * std::size_t(c0) + 4);
    Tb = _mm256_unpacklo_pd(v01, v23);   // T0 T2 T1 T3
    kb = _mm256_unpackhi_pd(v01, v23);
  }
#endif
};

// Row a's stored pairs [j, e), the first `runs` groups of four of them runs of consecutive
// columns: the fluxes into a summed in eight lanes (two accumulators, then the lanes in a fixed
// order) and added to P_a if a is listed; each flux subtracted from P_b of a listed b. A row's
// arithmetic is the same whichever rows are listed (All: every row is, no flags read), and a
// short remainder runs through the same vector code with its empty lanes zeroed, so every flux
// is rounded the same way wherever it lands. A run's four P_b take one vector read-modify-write
// when every row is listed; otherwise they go lane by lane behind the flags, the same values.
template <bool All, class Load>
inline void half_row(const Load& load, std::uint32_t a, double Ta, double ka, const std::uint32_t* col, const float* w,
                     std::size_t j, std::size_t e, std::size_t runs, double* P, const std::uint8_t* listed) {
  const auto to_b = [&](std::uint32_t b, double f) {
    if (All || listed[b]) P[b] -= f;
  };
  double acc = 0.0;
#ifdef __AVX2__
  const __m256d vTa = _mm256_set1_pd(Ta), vka = _mm256_set1_pd(ka);
  const auto flux = [&](__m256d Tb, __m256d kb, __m128 w4) {
    const __m256d kbar = _mm256_div_pd(_mm256_mul_pd(vka, kb), _mm256_add_pd(vka, kb));
    return _mm256_mul_pd(_mm256_mul_pd(_mm256_cvtps_pd(w4), kbar), _mm256_sub_pd(Tb, vTa));
  };
  const auto flux4 = [&](const std::uint32_t* c, __m128 w4) {
    __m256d Tb, kb;
    load.load4(c, Tb, kb);
    return flux(Tb, kb, w4);
  };
  // A group's padding lanes (weight 0) give exactly +0, whatever T and k hold there.
  const auto flux_run = [&](std::size_t at) {
    __m256d Tb, kb;
    load.load_run4(col[at], Tb, kb);
    const __m128 w4 = _mm_loadu_ps(w + at);
    const __m256d keep = _mm256_cmp_pd(_mm256_cvtps_pd(w4), _mm256_setzero_pd(), _CMP_NEQ_UQ);
    return _mm256_and_pd(flux(Tb, kb, w4), keep);
  };
  // The lanes taken out by register moves: a 32-byte store read back as four 8-byte loads
  // stalls store-to-load forwarding.
  const auto scatter = [&](const std::uint32_t* c, __m256d f, std::size_t lanes) {
    const __m128d lo = _mm256_castpd256_pd128(f), hi = _mm256_extractf128_pd(f, 1);
    to_b(c[0], _mm_cvtsd_f64(lo));
    if (lanes > 1) to_b(c[1], _mm_cvtsd_f64(_mm_unpackhi_pd(lo, lo)));
    if (lanes > 2) to_b(c[2], _mm_cvtsd_f64(hi));
    if (lanes > 3) to_b(c[3], _mm_cvtsd_f64(_mm_unpackhi_pd(hi, hi)));
  };
  const auto to_run = [&](std::size_t at, __m256d f) {
    if (All) {
      double* Pb = P + col[at];
      _mm256_storeu_pd(Pb, _mm256_sub_pd(_mm256_loadu_pd(Pb), _mm256_permute4x64_pd(f, 0xD8)));   // lanes back in order
    } else {
      scatter(col + at, f, 4);
    }
  };
  __m256d acc0 = _mm256_setzero_pd(), acc1 = _mm256_setzero_pd();
  std::size_t q = 0;
  for (; q + 2 <= runs; q += 2, j += 8) {
    const __m256d f0 = flux_run(j), f1 = flux_run(j + 4);
    acc0 = _mm256_add_pd(acc0, f0);
    acc1 = _mm256_add_pd(acc1, f1);
    to_run(j, f0);
    to_run(j + 4, f1);
  }
  if (q < runs) {
    const __m256d f = flux_run(j);
    acc0 = _mm256_add_pd(acc0, f);
    to_run(j, f);
    j += 4;
  }
  for (; j + 8 <= e; j += 8) {
    const __m256d f0 = flux4(col + j, _mm_loadu_ps(w + j)), f1 = flux4(col + j + 4, _mm_loadu_ps(w + j + 4));
    acc0 = _mm256_add_pd(acc0, f0);
    acc1 = _mm256_add_pd(acc1, f1);
    scatter(col + j, f0, 4);
    scatter(col + j + 4, f1, 4);
  }
  if (j + 4 <= e) {
    const __m256d f = flux4(col + j, _mm_loadu_ps(w + j));
    acc0 = _mm256_add_pd(acc0, f);
    scatter(col + j, f, 4);
    j += 4;
  }
  if (j < e) {
    // 1-3 pairs left: a whole vector read on into the next row (upper() is padded past its end)
    // with the lanes past e zeroed.
    static constexpr std::int64_t kKeep[4][4] = {{0, 0, 0, 0}, {-1, 0, 0, 0}, {-1, -1, 0, 0}, {-1, -1, -1, 0}};
    const std::size_t m = e - j;
    const __m256d keep = _mm256_castsi256_pd(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(kKeep[m])));
    const __m256d f = _mm256_and_pd(flux4(col + j, _mm_loadu_ps(w + j)), keep);
    acc0 = _mm256_add_pd(acc0, f);
    scatter(col + j, f, m);
  }
  alignas(32) double lane[4];
  _mm256_store_pd(lane, _mm256_add_pd(acc0, acc1));
  acc = (lane[0] + lane[1]) + (lane[2] + lane[3]);
#else
  (void)runs;   // a run is four ordinary pairs to the scalar loop
  for (; j < e; ++j) {
    const std::uint32_t b = col[j];
    const double kb = load.k_at(b);
    const double f = static_cast<double>(w[j]) * (ka * kb / (ka + kb)) * (load.T_at(b) - Ta);
    acc += f;
    to_b(b, f);
  }
#endif
  if (All || listed[a]) P[a] += acc;
}

struct HalfSweep {
  const neighbors::PairList& upper;
  const std::vector<std::uint32_t>& runs;
  const float* w;
  const double* T;
  const double* k;
  double* P;
  const std::uint8_t* listed;
  const std::uint8_t* visit;   // chunks with a listed row or a lower end of a listed row's pair
  const std::uint8_t* lower;   // nullptr, or per row: the lower end of a listed row's pair
  std::size_t block_rows, n;
  // The rows of block `blk` in index order.
  template <bool All, class Load>
  void block(const Load& load, std::size_t blk) const {
    const std::size_t* rs = upper.row_start.data();
    const std::uint32_t* col = upper.col.data();
    const std::uint32_t* runs4 = runs.data();
    const std::size_t R = FrozenConduction::kChunkRows;
    const std::size_t end = std::min(n, (blk + 1) * block_rows);
    for (std::size_t c0 = blk * block_rows; c0 < end; c0 += R) {
      if (!All && !visit[c0 / R]) continue;
      for (std::size_t a = c0; a < std::min(end, c0 + R); ++a)
        if (All || !lower || listed[a] || lower[a])
          half_row<All>(load, static_cast<std::uint32_t>(a), T[a], k[a], col, w, rs[a], rs[a + 1], runs4[a], P, listed);
    }
  }
};
}  // namespace

void FrozenConduction::add_power(const double* T, const double* k, double* P, const std::uint32_t* rows,
                                 std::size_t nrows) const {
  const std::size_t n = pairs_.rows();
  if (n == 0 || nrows == 0) return;
  // The rows are distinct (the active set's list): nrows == n lists every particle.
  const bool all = nrows == n;
  // Interleaving costs a pass over all n particles (16 bytes read, 16 written): worth it when
  // the rows are a fair share of them; a small active set reads T and k where they are.
  const bool interleave = nrows * 8 >= n;
  const std::size_t R = kChunkRows, chunks = chunk_low_.size(), nb = blocks();
  double* Tk = Tk_.data();
  std::uint8_t* listed = listed_.data();
  std::uint8_t* chunk_listed = chunk_listed_.data();
  std::uint8_t* visit = chunk_visit_.data();
  // A small active set (the same rows as T and k read in place) flags the rows it must visit one
  // by one; a large one visits whole chunks. Either visits every row that adds to a listed one,
  // and a visited row adds nothing to an unlisted one: the same bits.
  const bool few = !all && !interleave;
  std::uint8_t* lower = few ? lower_.data() : nullptr;
  // Several listed rows can share a lower neighbour: the flag is written as an atomic byte.
  const auto mark_lower = [&](std::uint32_t a, std::uint8_t v) {
    for (std::size_t j = pairs_.row_start[a]; j < pairs_.row_start[a + 1]; ++j)
      if (pairs_.col[j] < a) std::atomic_ref<std::uint8_t>(lower[pairs_.col[j]]).store(v, std::memory_order_relaxed);
  };
  const HalfSweep sweep{upper_, runs4_, w_.data(), T, k, P, listed, visit, lower, block_rows_, n};
  const Interleaved inter{Tk};
  const Separate sep{T, k};
#pragma omp parallel if (nrows >= kParallelMin)
  {
    if (interleave) {
#pragma omp for schedule(static)
      for (std::size_t b = 0; b < n; ++b) {
        Tk[2 * b] = T[b];
        Tk[2 * b + 1] = k[b];
      }
    }
    if (!all) {
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < nrows; ++i) listed[rows[i]] = 1;
      if (few) {
        // The lower ends of the listed rows' pairs, from their full rows: a small active set
        // visits those rows only, not every row between them.
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < nrows; ++i) mark_lower(rows[i], 1);
      }
#pragma omp for schedule(static)
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t lo = c * R, hi = std::min(n, (c + 1) * R);
        chunk_listed[c] = std::any_of(listed + lo, listed + hi, [](std::uint8_t f) { return f != 0; });
        if (few) visit[c] = chunk_listed[c] || std::any_of(lower + lo, lower + hi, [](std::uint8_t f) { return f != 0; });
      }
      if (!few) {
#pragma omp single
        {
          // A chunk is visited if it holds a listed row or the lower end of a pair whose upper
          // end lies in a listed chunk further on (chunk_low_).
          std::size_t reach = chunks;
          for (std::size_t c = chunks; c-- > 0;) {
            visit[c] = chunk_listed[c] || reach <= c;
            if (chunk_listed[c]) reach = std::min<std::size_t>(reach, chunk_low_[c]);
          }
        }
      }
    }
    for (std::size_t colour = 0; colour < 2; ++colour) {
#pragma omp for schedule(dynamic, 1)
      for (std::size_t blk = colour; blk < nb; blk += 2) {
        if (all) {
          if (interleave) sweep.block<true>(inter, blk);
          else sweep.block<true>(sep, blk);
        } else {
          if (interleave) sweep.block<false>(inter, blk);
          else sweep.block<false>(sep, blk);
        }
      }
    }
    if (!all) {
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < nrows; ++i) {
        listed[rows[i]] = 0;
        if (few) mark_lower(rows[i], 0);
      }
    }
  }
}

bool MovingConduction::update(const Positions& p, const Box& box, const std::int32_t* grain_id) {
  // The list keeps every pair within the support whatever the grains: a particle that melts
  // (core::kLiquidGrain) conducts with all of them at once, without a rebuild; the sweep applies
  // the contact distance to pairs of two different solid bodies.
  (void)grain_id;
  return list_.update(p, box);
}

namespace {
struct WeightCache {
  float* w;
  const std::uint32_t* moved_at;
  std::uint32_t* swept_at;
  std::uint32_t sweep;
};
struct SweepCount {
  std::size_t visited = 0, recomputed = 0;
};

template <class Kernel, bool Periodic, bool Groups>
SweepCount moving_sweep(const ConductionGeometry& g, const neighbors::PairList& pl, const Positions& p,
                         const Box& box, const ThermalFields& f, const std::int32_t* grain, WeightCache cache,
                         double* P, const std::uint32_t* rows, std::size_t nrows) {
  const double h = g.h_m, inv_h = 1.0 / h, eta2 = g.eta2_m2();
  // w = -4 scale r dW/dr / (r^2 + eta^2) with dW/dr = norm / h^4 dw/dq(r / h).
  const double c = -4.0 * g.weight_scale * Kernel::norm / (h * h * h * h);
  const double S2 = g.support_m() * g.support_m();
  const double contact = g.contact_m > 0.0 ? g.contact_m : g.support_m();
  const double C2 = contact * contact;
  const double Lx = box.length(0), Ly = box.length(1);
  const double* x = p.x;
  const double* y = p.y;
  const double* z = p.z;
  const double* T = f.T_K;
  const double* k = f.k_W_per_mK;
  const double* V = f.volume_m3;
  const std::size_t* rs = pl.row_start.data();
  const std::size_t* re = pl.ends();
  const std::uint32_t* col = pl.col.data();
  float* W = cache.w;
  const std::uint32_t* moved_at = cache.moved_at;
  std::size_t recomputed = 0, visited = 0;
#pragma omp parallel for schedule(static, 256) reduction(+ : recomputed, visited) if (nrows >= kParallelMin)
  for (std::size_t i = 0; i < nrows; ++i) {
    const std::uint32_t a = rows[i];
    const double xa = x[a], ya = y[a], za = z[a], Ta = T[a], ka = k[a];
    const std::int32_t ga = Groups ? grain[a] : 0;
    const std::uint32_t since = cache.swept_at[a];
    const bool a_still = moved_at[a] <= since;
    double acc = 0.0;
    for (std::size_t j = rs[a]; j < re[a]; ++j) {
      const std::uint32_t b = col[j];
      float w = W[j];
      if (!(a_still && moved_at[b] <= since && w == w)) {
        double dx = xa - x[b], dy = ya - y[b];
        const double dz = za - z[b];
        if constexpr (Periodic) {
          dx -= Lx * std::round(dx / Lx);
          dy -= Ly * std::round(dy / Ly);
        }
        const double r2 = dx * dx + dy * dy + dz * dz;
        const double r = std::sqrt(r2);
        w = r2 < S2 ? static_cast<float>(c * r * Kernel::dw_dq(r * inv_h) / (r2 + eta2)) : 0.0f;
        if (Groups && r2 > C2) w = -w;
        W[j] = w;
        ++recomputed;
      }
      bool inside = true;
      // Melt parked outside the domain (core::kDepartedGrain) conducts with nothing: such
      // particles lie wherever they left, two of them can rest far closer than p, and the
      // explicit step, bounded for lattice neighbours, then drove one to -2000 K.
      if constexpr (Groups)
        inside = (grain[b] == ga || w >= 0.0f || ga == core::kLiquidGrain || grain[b] == core::kLiquidGrain) &&
                 ga != core::kDepartedGrain && grain[b] != core::kDepartedGrain;
      const double kb = k[b];
      const double term = static_cast<double>(std::fabs(w)) * (ka * kb / (ka + kb)) * V[b] * (T[b] - Ta);
      acc += inside ? term : 0.0;
    }
    P[a] += V[a] * acc;
    cache.swept_at[a] = cache.sweep;
    visited += re[a] - rs[a];
  }
  return {visited, recomputed};
}

template <class Kernel>
SweepCount moving_dispatch(bool periodic, bool groups, const ConductionGeometry& g, const neighbors::PairList& pl,
                            const Positions& p, const Box& box, const ThermalFields& f, const std::int32_t* grain,
                            WeightCache cache, double* P, const std::uint32_t* rows, std::size_t nrows) {
  if (periodic) {
    if (groups) return moving_sweep<Kernel, true, true>(g, pl, p, box, f, grain, cache, P, rows, nrows);
    return moving_sweep<Kernel, true, false>(g, pl, p, box, f, grain, cache, P, rows, nrows);
  }
  if (groups) return moving_sweep<Kernel, false, true>(g, pl, p, box, f, grain, cache, P, rows, nrows);
  return moving_sweep<Kernel, false, false>(g, pl, p, box, f, grain, cache, P, rows, nrows);
}
}  // namespace

void MovingConduction::note_moved(const Positions& p) {
  ++sweep_;
  if (x_seen_.size() != p.n) {
    // First sweep (or a new particle count): every weight is stale (NaN) anyway.
    x_seen_.assign(p.x, p.x + p.n);
    y_seen_.assign(p.y, p.y + p.n);
    z_seen_.assign(p.z, p.z + p.n);
    moved_at_.assign(p.n, sweep_);
    swept_at_.assign(p.n, 0);
    return;
  }
  const std::uint32_t now = sweep_;
#pragma omp parallel for schedule(static) if (p.n >= kParallelMin)
  for (std::size_t i = 0; i < p.n; ++i) {
    if (p.x[i] != x_seen_[i] || p.y[i] != y_seen_[i] || p.z[i] != z_seen_[i]) {
      moved_at_[i] = now;
      x_seen_[i] = p.x[i];
      y_seen_[i] = p.y[i];
      z_seen_[i] = p.z[i];
    }
  }
}

void MovingConduction::add_power(const Positions& p, const Box& box, const ThermalFields& f,
                                 const std::int32_t* grain, double* P, const std::uint32_t* rows,
                                 std::size_t nrows) {
  note_moved(p);
  const bool periodic = box.periodic[0] || box.periodic[1];
  // Periodic wrap by rounding assumes both lateral axes periodic; a single periodic axis uses
  // an infinite length on the other so the correction vanishes there.
  Box b = box;
  if (periodic) {
    if (!b.periodic[0]) b.hi[0] = b.lo[0] + 1e300;
    if (!b.periodic[1]) b.hi[1] = b.lo[1] + 1e300;
  }
  const bool groups = grain != nullptr;
  const WeightCache cache{w_.data(), moved_at_.data(), swept_at_.data(), sweep_};
  const SweepCount n = g_.kernel == KernelKind::wendland_c2
                           ? moving_dispatch<WendlandC2>(periodic, groups, g_, list_.pairs(), p, b, f, grain, cache, P, rows, nrows)
                           : moving_dispatch<CubicSpline>(periodic, groups, g_, list_.pairs(), p, b, f, grain, cache, P, rows, nrows);
  visited_ += n.visited;
  recomputed_ += n.recomputed;
}

}  // namespace lpbf::sph
