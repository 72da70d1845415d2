#pragma once
/// @file
/// Lane arithmetic for the MLS batch kernel (an implementation detail of efg/approx/mls.hpp).
///
/// detail::Lanes<W> holds W doubles, one per evaluation point, and applies every operation to
/// all of them: the dependent chains of one point (moment sums, the LDL^T factor, the solves)
/// then run in W independent lanes. It is built on GCC/Clang vector extensions of two doubles
/// (the SSE2 / NEON width every x86-64 / AArch64 target has), W / 2 of them side by side, so
/// consumers need no -march flag; other compilers get a plain array of W doubles. Each lane
/// performs the same IEEE operations, in the same order, as the scalar code on double, which is
/// why the generic factor below serves both the scalar kernel (T = double) and the batch kernel.

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "efg/approx/weight.hpp"

#if defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__))
#include <emmintrin.h>
#endif

namespace efg::detail {

// The vector types a Lanes is made of. Raw vectors never cross a function boundary by value
// (only inside a Lanes struct), so a 32-byte vector in a translation unit without AVX raises no
// ABI question; its code is meant to run only inlined into a target("avx2") function.
#if defined(__GNUC__) || defined(__clang__)
/// Two doubles: SSE2 on x86-64, NEON on AArch64, generic code elsewhere.
struct BaselineChunks {
  typedef double Chunk __attribute__((vector_size(16)));
  static constexpr int width = 2;
};
/// Four doubles, for code compiled with target("avx2") (see EFG_MLS_AVX2).
struct WideChunks {
  typedef double Chunk __attribute__((vector_size(32)));
  static constexpr int width = 4;
};
#else
/// Without vector extensions: one double per chunk (the compiler may still vectorise the loops).
struct BaselineChunks {
  typedef double Chunk;
  static constexpr int width = 1;
};
#endif

/// Lane-wise comparison result of Lanes<W, Kind>.
template <int W, class Kind>
struct alignas(sizeof(typename Kind::Chunk)) LaneMask {
  using Chunk = typename Kind::Chunk;
  using ChunkMask = decltype(Chunk{} < Chunk{});
  static constexpr int chunks = W / Kind::width;
  ChunkMask m[chunks];

  bool holds(int lane) const {
    if constexpr (Kind::width == 1) {
      return m[lane];
    } else {
      return m[lane / Kind::width][lane % Kind::width] != 0;
    }
  }
};

/// W doubles, one per point of a batch, with element-wise arithmetic.
// alignas: without AVX enabled, GCC aligns a 32-byte vector type to 16 bytes only, while code
// compiled for AVX2 expects 32 (aligned loads).
template <int W, class Kind = BaselineChunks>
struct alignas(sizeof(typename Kind::Chunk)) Lanes {
  static_assert(W % Kind::width == 0, "Lanes: W must be a multiple of the vector width");
  using Chunk = typename Kind::Chunk;
  using Mask = LaneMask<W, Kind>;
  static constexpr int width = W;
  static constexpr int chunks = W / Kind::width;
  Chunk v[chunks];

  static Lanes fill(double a) {
    Lanes r;
    for (int c = 0; c < chunks; ++c) r.v[c] = a - Chunk{};
    return r;
  }
  /// @param a W doubles, typically held in registers: built element by element, which avoids
  ///          the store-forwarding stall of a vector load right after scalar stores.
  static Lanes gather(const double (&a)[W]) {
    Lanes r;
    for (int c = 0; c < chunks; ++c) {
      if constexpr (Kind::width == 1) {
        r.v[c] = a[c];
      } else {
        for (int i = 0; i < Kind::width; ++i) r.v[c][i] = a[c * Kind::width + i];
      }
    }
    return r;
  }
  /// @param a W doubles (any alignment).
  static Lanes load(const double* a) {
    Lanes r;
    std::memcpy(r.v, a, sizeof r.v);
    return r;
  }
  /// @param[out] a W doubles (any alignment).
  void store(double* a) const { std::memcpy(a, v, sizeof v); }
  double operator[](int lane) const {
    double a[W];
    std::memcpy(a, v, sizeof a);
    return a[lane];
  }
  void set(int lane, double value) {
    double a[W];
    std::memcpy(a, v, sizeof a);
    a[lane] = value;
    std::memcpy(v, a, sizeof a);
  }
  Lanes& operator+=(const Lanes& b) {
    for (int c = 0; c < chunks; ++c) v[c] += b.v[c];
    return *this;
  }
  Lanes& operator-=(const Lanes& b) {
    for (int c = 0; c < chunks; ++c) v[c] -= b.v[c];
    return *this;
  }
};

#define EFG_LANES_BINARY(op)                                                                \
  template <int W, class K>                                                                 \
  inline Lanes<W, K> operator op(const Lanes<W, K>& a, const Lanes<W, K>& b) {              \
    Lanes<W, K> r;                                                                          \
    for (int c = 0; c < Lanes<W, K>::chunks; ++c) r.v[c] = a.v[c] op b.v[c];                \
    return r;                                                                               \
  }                                                                                         \
  template <int W, class K>                                                                 \
  inline Lanes<W, K> operator op(double a, const Lanes<W, K>& b) {                          \
    return Lanes<W, K>::fill(a) op b;                                                       \
  }                                                                                         \
  template <int W, class K>                                                                 \
  inline Lanes<W, K> operator op(const Lanes<W, K>& a, double b) {                          \
    return a op Lanes<W, K>::fill(b);                                                       \
  }
EFG_LANES_BINARY(+)
EFG_LANES_BINARY(-)
EFG_LANES_BINARY(*)
EFG_LANES_BINARY(/)
#undef EFG_LANES_BINARY

#define EFG_LANES_COMPARE(name, op)                                                         \
  template <int W, class K>                                                                 \
  inline LaneMask<W, K> name(const Lanes<W, K>& a, const Lanes<W, K>& b) {                  \
    LaneMask<W, K> r;                                                                       \
    for (int c = 0; c < Lanes<W, K>::chunks; ++c) r.m[c] = a.v[c] op b.v[c];                \
    return r;                                                                               \
  }                                                                                         \
  inline bool name(double a, double b) { return a op b; }
EFG_LANES_COMPARE(lane_less, <)
EFG_LANES_COMPARE(lane_greater, >)
EFG_LANES_COMPARE(lane_greater_equal, >=)
#undef EFG_LANES_COMPARE

template <int W, class K>
inline Lanes<W, K> operator-(const Lanes<W, K>& a) {
  Lanes<W, K> r;
  for (int c = 0; c < Lanes<W, K>::chunks; ++c) r.v[c] = -a.v[c];
  return r;
}

/// True when the comparison holds in every lane (false for a NaN, like the scalar test).
template <int W, class K>
inline bool lane_all(const LaneMask<W, K>& mask) {
  for (int l = 0; l < W; ++l)
    if (!mask.holds(l)) return false;
  return true;
}
inline bool lane_all(bool holds) { return holds; }

template <int W, class K>
inline Lanes<W, K> lane_select(const LaneMask<W, K>& mask, const Lanes<W, K>& a, const Lanes<W, K>& b) {
  Lanes<W, K> r;
  for (int c = 0; c < Lanes<W, K>::chunks; ++c) {
    if constexpr (K::width == 1) {
      r.v[c] = mask.m[c] ? a.v[c] : b.v[c];
    } else {
      using Bits = typename LaneMask<W, K>::ChunkMask;
      Bits a_bits, b_bits;
      std::memcpy(&a_bits, &a.v[c], sizeof a_bits);
      std::memcpy(&b_bits, &b.v[c], sizeof b_bits);
      const Bits bits = (mask.m[c] & a_bits) | (~mask.m[c] & b_bits);
      std::memcpy(&r.v[c], &bits, sizeof bits);
    }
  }
  return r;
}
inline double lane_select(bool mask, double a, double b) { return mask ? a : b; }

template <int W, class K>
inline Lanes<W, K> lane_sqrt(const Lanes<W, K>& a) {
  Lanes<W, K> r;
  for (int c = 0; c < Lanes<W, K>::chunks; ++c) {
    if constexpr (K::width == 1) {
      r.v[c] = std::sqrt(a.v[c]);
    } else {
#if defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__))
      if constexpr (K::width == 2) {
        r.v[c] = _mm_sqrt_pd(a.v[c]);
        continue;
      }
#endif
#if defined(__SSE2__) && defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
      if constexpr (K::width == 4) {
        // Two SSE2 halves, split and joined in registers: std::sqrt per element (and halves
        // joined through memory) stored scalars that the next vector load could not forward.
        const __m128d low = _mm_sqrt_pd(__builtin_shufflevector(a.v[c], a.v[c], 0, 1));
        const __m128d high = _mm_sqrt_pd(__builtin_shufflevector(a.v[c], a.v[c], 2, 3));
        r.v[c] = __builtin_shufflevector(low, high, 0, 1, 2, 3);
        continue;
      }
#endif
#endif
      for (int i = 0; i < K::width; ++i) r.v[c][i] = std::sqrt(a.v[c][i]);
    }
  }
  return r;
}
inline double lane_sqrt(double a) { return std::sqrt(a); }

template <int W, class K>
inline Lanes<W, K> lane_abs(const Lanes<W, K>& a) {
  return lane_select(lane_less(a, Lanes<W, K>::fill(0.0)), -a, a);
}
inline double lane_abs(double a) { return std::abs(a); }

// As std::min / std::max (b when b < a, resp. a < b), lane by lane.
template <class T>
inline T lane_min(const T& a, const T& b) {
  return lane_select(lane_less(b, a), b, a);
}
template <class T>
inline T lane_max(const T& a, const T& b) {
  return lane_select(lane_less(a, b), b, a);
}

template <class T>
inline T lane_fill(double a) {
  if constexpr (std::is_same<T, double>::value)
    return a;
  else
    return T::fill(a);
}

/// Root-free Cholesky (L D L^T) factor of the Jacobi-equilibrated M x M moment matrix, for a
/// scalar T = double or for Lanes (one matrix per lane), fully unrolled by the compiler (Eigen's
/// LLT runs generic blocked loops, slow at this size). Without square roots, the chain of
/// dependent operations per column is one division.
template <int M, class T>
struct EquilibratedLdlt {
  T L[M][M];       // strictly lower triangle of the unit lower factor
  T inv_pivot[M];  // 1 / pivot; pivot_j = (Cholesky diagonal)_j^2
  T D[M];          // equilibration: S = D A D has a unit diagonal
  T min_pivot, max_pivot;

  /// Factors S = D A D from the lower triangle of A.
  /// @return false when a diagonal entry or a pivot is not positive (in some lane).
  bool factor(const T (&A)[M][M]) {
    for (int a = 0; a < M; ++a) {
      if (!lane_all(lane_greater(A[a][a], lane_fill<T>(0.0)))) return false;
      D[a] = 1.0 / lane_sqrt(A[a][a]);
    }
    min_pivot = lane_fill<T>(std::numeric_limits<double>::infinity());
    max_pivot = lane_fill<T>(0.0);
    T scaled[M][M];  // row j: L_jk * pivot_k, k < j
    for (int j = 0; j < M; ++j) {
      T pivot = A[j][j] * D[j] * D[j];
      for (int k = 0; k < j; ++k) pivot -= L[j][k] * scaled[j][k];
      if (!lane_all(lane_greater(pivot, lane_fill<T>(0.0)))) return false;
      inv_pivot[j] = 1.0 / pivot;
      min_pivot = lane_min(min_pivot, pivot);
      max_pivot = lane_max(max_pivot, pivot);
      for (int i = j + 1; i < M; ++i) {
        T v = A[i][j] * D[i] * D[j];
        for (int k = 0; k < j; ++k) v -= L[i][k] * scaled[j][k];
        scaled[i][j] = v;
        L[i][j] = v * inv_pivot[j];
      }
    }
    return true;
  }

  /// @param rhs right-hand side; @param[out] u S^{-1} rhs.
  void solve_equilibrated(const T (&rhs)[M], T (&u)[M]) const {
    T z[M];
    for (int i = 0; i < M; ++i) {
      T v = rhs[i];
      for (int k = 0; k < i; ++k) v -= L[i][k] * z[k];
      z[i] = v;
    }
    for (int i = M - 1; i >= 0; --i) {
      T v = z[i] * inv_pivot[i];
      for (int k = i + 1; k < M; ++k) v -= L[k][i] * u[k];
      u[i] = v;
    }
  }

  /// @param rhs right-hand side; @param[out] u A^{-1} rhs = D S^{-1} D rhs.
  void solve(const T (&rhs)[M], T (&u)[M]) const {
    T scaled[M], v[M];
    for (int i = 0; i < M; ++i) scaled[i] = D[i] * rhs[i];
    solve_equilibrated(scaled, v);
    for (int i = 0; i < M; ++i) u[i] = D[i] * v[i];
  }

  /// |S|_1 from the lower triangle of A.
  T norm1(const T (&A)[M][M]) const {
    T norm = lane_fill<T>(0.0);
    for (int j = 0; j < M; ++j) {
      T column = lane_fill<T>(0.0);
      for (int i = 0; i < M; ++i) column += lane_abs((i >= j ? A[i][j] : A[j][i]) * D[i] * D[j]);
      norm = lane_max(norm, column);
    }
    return norm;
  }

  /// The exact reciprocal 1-norm condition number 1 / (|S|_1 |S^{-1}|_1), with S^{-1} formed
  /// column by column (M solves). @param column0 S^{-1} e_0, already solved.
  T exact_rcond(const T (&A)[M][M], const T (&column0)[M]) const {
    T norm_inv = lane_fill<T>(0.0);
    for (int j = 0; j < M; ++j) {
      T column[M];
      if (j == 0) {
        for (int i = 0; i < M; ++i) column[i] = column0[i];
      } else {
        T e[M];
        for (int i = 0; i < M; ++i) e[i] = lane_fill<T>(i == j ? 1.0 : 0.0);
        solve_equilibrated(e, column);
      }
      T sum = lane_fill<T>(0.0);
      for (int i = 0; i < M; ++i) sum += lane_abs(column[i]);
      norm_inv = lane_max(norm_inv, sum);
    }
    return 1.0 / (norm1(A) * norm_inv);
  }

  /// An estimate of the same rcond from two solves instead of M: |S^{-1}|_1 is bounded below
  /// by |S^{-1} b|_1 / M for the b of +-1 entries that the forward substitution picks, one
  /// entry at a time, to grow the solution (LINPACK's strategy), and by |S^{-1} sign(S^{-1} b)|_inf
  /// (one step of Hager's method; S^{-1} is symmetric, so its 1- and inf-norms agree). The
  /// estimate is therefore never below the exact rcond; it is usually within a small factor.
  T estimated_rcond(const T (&A)[M][M]) const {
    T z[M];
    for (int i = 0; i < M; ++i) {
      T v = lane_fill<T>(0.0);
      for (int k = 0; k < i; ++k) v -= L[i][k] * z[k];
      z[i] = v + lane_select(lane_less(v, lane_fill<T>(0.0)), lane_fill<T>(-1.0), lane_fill<T>(1.0));
    }
    T u[M];
    for (int i = M - 1; i >= 0; --i) {
      T v = z[i] * inv_pivot[i];
      for (int k = i + 1; k < M; ++k) v -= L[k][i] * u[k];
      u[i] = v;
    }
    T growth = lane_fill<T>(0.0), sign[M];
    for (int i = 0; i < M; ++i) {
      growth += lane_abs(u[i]);
      sign[i] = lane_select(lane_less(u[i], lane_fill<T>(0.0)), lane_fill<T>(-1.0), lane_fill<T>(1.0));
    }
    T w[M];
    solve_equilibrated(sign, w);
    T norm_inv = growth * (1.0 / M);
    for (int i = 0; i < M; ++i) norm_inv = lane_max(norm_inv, lane_abs(w[i]));
    return 1.0 / (norm1(A) * norm_inv);
  }
};

/// w(r) and dw/dr in every lane, for any WeightFunction: its scalar operator() lane by lane.
template <class Weight, int W, class K>
inline void weight_lanes(const Weight& weight, const Lanes<W, K>& r, Lanes<W, K>& w, Lanes<W, K>& dw) {
  double rs[W], ws[W], dws[W];
  r.store(rs);
  for (int l = 0; l < W; ++l) {
    const WeightDerivatives d = weight(rs[l]);
    ws[l] = d.w;
    dws[l] = d.dw;
  }
  w = Lanes<W, K>::load(ws);
  dw = Lanes<W, K>::load(dws);
}

/// The cubic spline without branches (an unpredictable branch per node in the scalar code):
/// both pieces in every lane, then selected; the same operations as CubicSpline::operator().
template <int W, class K>
inline void weight_lanes(const CubicSpline&, const Lanes<W, K>& r_given, Lanes<W, K>& w, Lanes<W, K>& dw) {
  using L = Lanes<W, K>;
  // r >= 1 becomes r = 1, where the outer piece is exactly 0 (dw = -0, which adds nothing).
  const L r = lane_min(r_given, L::fill(1.0));
  const L s = 1.0 - r;
  const LaneMask<W, K> inner = lane_greater_equal(L::fill(0.5), r);
  w = lane_select(inner, 2.0 / 3.0 - 4.0 * r * r + 4.0 * r * r * r, 4.0 / 3.0 * s * s * s);
  dw = lane_select(inner, -8.0 * r + 12.0 * r * r, -4.0 * s * s);
}

}  // namespace efg::detail
