#pragma once
/// @file
/// Complete monomial bases p(y) of total degree <= Order in Dim variables.
///
/// Basis concept (what MLSApproximant requires of its Basis parameter):
/// ~~~
///   static constexpr int dim, order, size          space dimension, degree, number of terms m
///   static void eval(const Point& y, Vector& p)    p(y) for Point = Eigen::Matrix<double, dim, 1>,
///                                                  Vector = Eigen::Matrix<double, size, 1>
///   static constexpr int linear_term(int i)        index of the term y_i
///   static constexpr int quadratic_term(int i, int j)  index of y_i y_j (order >= 2), else -1
/// ~~~
/// The space must be a complete polynomial space: MLS evaluates it in coordinates shifted to the
/// evaluation point (which leaves the approximant unchanged only for such spaces), so its
/// derivatives at the origin are all that the derivative formulas need.
///
/// Terms are ordered by degree, then by decreasing power of y_0: {1, x, y, x^2, xy, y^2, ...}
/// as in the seed's eqs. 11-12.

#include <array>

#include <Eigen/Core>

namespace efg {

namespace detail {

constexpr int binomial(int n, int k) {
  int result = 1;
  for (int i = 1; i <= k; ++i) result = result * (n - k + i) / i;
  return result;
}

template <int Dim, int Order>
struct MonomialTable {
  static constexpr int size = binomial(Dim + Order, Dim);
  using Exponents = std::array<std::array<int, Dim>, size>;

  static constexpr Exponents make() {
    Exponents table{};
    int k = 0;
    for (int degree = 0; degree <= Order; ++degree) {
      // Enumerate exponent vectors of this degree in decreasing lexicographic order.
      std::array<int, Dim> e{};
      e[0] = degree;
      while (true) {
        table[k++] = e;
        // Next composition in decreasing-lex order: find the rightmost position < Dim-1 with a
        // nonzero entry, move one unit right and gather the tail behind it.
        int pos = Dim - 2;
        while (pos >= 0 && e[pos] == 0) --pos;
        if (pos < 0) break;
        int tail = e[Dim - 1];
        e[Dim - 1] = 0;
        e[pos] -= 1;
        e[pos + 1] = tail + 1;
      }
    }
    return table;
  }
  static constexpr Exponents exponents = make();

  static constexpr int find(const std::array<int, Dim>& target) {
    for (int k = 0; k < size; ++k) {
      bool same = true;
      for (int d = 0; d < Dim; ++d) same = same && exponents[k][d] == target[d];
      if (same) return k;
    }
    return -1;
  }
};

}  // namespace detail

/// The complete monomial basis of total degree <= Order in Dim variables (a Basis, see the file
/// comment); LinearBasis, QuadraticBasis and CubicBasis name its orders 1-3.
template <int Dim, int Order>
struct Monomial {
  static_assert(Dim >= 1 && Dim <= 3, "Monomial: Dim must be 1, 2 or 3");
  static_assert(Order >= 1 && Order <= 3, "Monomial: Order must be 1, 2 or 3");
  static constexpr int dim = Dim;
  static constexpr int order = Order;
  static constexpr int size = detail::MonomialTable<Dim, Order>::size;
  using Point = Eigen::Matrix<double, Dim, 1>;
  using Vector = Eigen::Matrix<double, size, 1>;
  using Exponents = typename detail::MonomialTable<Dim, Order>::Exponents;

  static constexpr const Exponents& exponents() { return detail::MonomialTable<Dim, Order>::exponents; }

  /// @param i coordinate, 0 <= i < Dim.
  /// @return the index of the term y_i in p.
  static constexpr int linear_term(int i) {
    std::array<int, Dim> e{};
    e[i] = 1;
    return detail::MonomialTable<Dim, Order>::find(e);
  }
  /// @param i, j coordinates, 0 <= i, j < Dim (either order).
  /// @return the index of the term y_i y_j in p, or -1 when Order < 2.
  static constexpr int quadratic_term(int i, int j) {
    if (Order < 2) return -1;
    std::array<int, Dim> e{};
    e[i] += 1;
    e[j] += 1;
    return detail::MonomialTable<Dim, Order>::find(e);
  }

  /// @param y point, in the shifted and scaled coordinates MLS uses (|y| <= 1 there).
  /// @param[out] p the basis values p(y), in the term order of the file comment.
  static void eval(const Point& y, Vector& p) {
    double powers[Dim][Order + 1];
    for (int d = 0; d < Dim; ++d) {
      powers[d][0] = 1.0;
      for (int e = 1; e <= Order; ++e) powers[d][e] = powers[d][e - 1] * y[d];
    }
    for (int k = 0; k < size; ++k) {
      double term = powers[0][exponents()[k][0]];
      for (int d = 1; d < Dim; ++d) term *= powers[d][exponents()[k][d]];
      p[k] = term;
    }
  }

  /// dp/dy_i at y, one column per i (used by tests and by users with their own fits).
  /// @param y point.
  /// @param[out] g the size x Dim matrix of derivatives, g(k, i) = dp_k/dy_i.
  static void eval_gradient(const Point& y, Eigen::Matrix<double, size, Dim>& g) {
    for (int i = 0; i < Dim; ++i)
      for (int k = 0; k < size; ++k) {
        const auto& e = exponents()[k];
        if (e[i] == 0) {
          g(k, i) = 0.0;
          continue;
        }
        double term = e[i];
        for (int d = 0; d < Dim; ++d) term *= ipow(y[d], d == i ? e[d] - 1 : e[d]);
        g(k, i) = term;
      }
  }

private:
  static double ipow(double x, int n) {
    double r = 1.0;
    for (int i = 0; i < n; ++i) r *= x;
    return r;
  }
};

template <int Dim>
using LinearBasis = Monomial<Dim, 1>;
template <int Dim>
using QuadraticBasis = Monomial<Dim, 2>;
template <int Dim>
using CubicBasis = Monomial<Dim, 3>;

}  // namespace efg
