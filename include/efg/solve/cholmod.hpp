#pragma once
/// @file
/// CholmodSolver: supernodal sparse Cholesky by CHOLMOD (component efg::cholmod), with the
/// workflow and failure reports of SparseSPDSolver; details in the header's own comment.
// CholmodSolver: supernodal sparse Cholesky through Eigen's CholmodSupport (component
// efg::cholmod; this is the only efg header that includes CHOLMOD).
//
// Same workflow and failure reporting as SparseSPDSolver (efg/solve/linear.hpp): analyze(A)
// once per pattern, factorize(A) when only the values change (the symbolic analysis — ordering,
// supernodes — is reused), compute(A) re-analyses only for a new pattern. info() is
// NumericalIssue and report() names the column when CHOLMOD stops at a non-positive pivot
// (the matrix is not positive definite) or when a pivot L_kk^2 is below singular_tolerance
// times its diagonal entry A_kk (singular to working precision). Misuse throws efg::Error.
// Only the lower triangle of A is read. The ordering defaults to METIS nested dissection
// (CholmodOptions::ordering): CHOLMOD's own default tries several orderings and, on a 200k-DOF
// EFG matrix, spends longer in the analysis than in the factorisation. The dense kernels run in the BLAS CHOLMOD was built
// with (OpenBLAS on Debian), whose thread count is set by that library's own means; on busy
// cores its spinning threads make small factorisations tens of times slower (measured:
// docs/elasticity.md), so set OPENBLAS_NUM_THREADS=1 there.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/CholmodSupport>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// Fill-reducing ordering of CHOLMOD's symbolic analysis.
enum class CholmodOrdering {
  automatic,  ///< CHOLMOD's default: tries AMD and METIS (when built with it) and keeps the best; slowest analysis
  amd,        ///< approximate minimum degree
  metis,      ///< METIS nested dissection: least fill on 2D meshfree matrices, cheap analysis
};

struct CholmodOptions {
  SPDSolverOptions pivots{};
  CholmodOrdering ordering = CholmodOrdering::metis;
  /// Order the graph of b x b blocks (nodes) instead of the scalar graph (DOFs), b^2 times
  /// fewer edges for the same ordering quality on matrices with b unknowns per node. 0: b = 2
  /// when every column pair (2j, 2j+1) has one pattern (EFG and FEM elasticity), else 1.
  int block_size = 0;
  /// Relaxed supernodal amalgamation (CHOLMOD's nrelax / zrelax): two adjacent supernodes of ns
  /// columns in all, z the fraction of explicit zeros once merged, are merged when ns <=
  /// relax_columns[0], or ns <= relax_columns[1] and z < relax_zeros[0], or ns <=
  /// relax_columns[2] and z < relax_zeros[1], or z < relax_zeros[2]. Larger values: fewer,
  /// larger supernodes (denser BLAS calls) and more stored zeros. Defaults: CHOLMOD's.
  int relax_columns[3] = {4, 16, 48};
  double relax_zeros[3] = {0.8, 0.1, 0.05};
};

namespace detail {

// Gives access to CHOLMOD's factor (diagonal of L, permutation) for pivot reporting.
class InspectableSupernodalLLT : public Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> {
public:
  InspectableSupernodalLLT() {
    cholmod().print = 0;  // failures are reported through FactorReport, not printed by CHOLMOD
  }
  void set_relaxation(const int (&columns)[3], const double (&zeros)[3]) {
    cholmod_common& c = cholmod();
    for (int k = 0; k < 3; ++k) {
      c.nrelax[k] = static_cast<std::size_t>(columns[k]);
      c.zrelax[k] = zeros[k];
    }
  }
  void set_ordering(CholmodOrdering o) {
    cholmod_common& c = cholmod();
    if (o == CholmodOrdering::automatic) {
      c.nmethods = 0;
      return;
    }
    c.nmethods = 1;
    c.method[0].ordering = o == CholmodOrdering::amd ? CHOLMOD_AMD : CHOLMOD_METIS;
    c.postorder = 1;
  }
  const cholmod_factor* factor() const { return m_cholmodFactor; }

  /// Symbolic analysis with the fill-reducing ordering computed on the b x b block graph.
  /// Returns false when CHOLMOD fails (out of memory).
  bool analyze_blocked(const SparseMatrix& A, int block, CholmodOrdering ordering) {
    cholmod_common& c = cholmod();
    const Index n = A.rows(), m = n / block;
    // Block graph: column J holds the distinct row blocks of column block * J (full pattern).
    std::vector<int> p(static_cast<std::size_t>(m + 1), 0), rows;
    rows.reserve(static_cast<std::size_t>(A.nonZeros() / (block * block) + m));
    for (Index J = 0; J < m; ++J) {
      int last = -1;
      for (SparseMatrix::InnerIterator it(A, block * J); it; ++it) {
        const int I = static_cast<int>(it.row() / block);
        if (I != last) rows.push_back(I);
        last = I;
      }
      p[static_cast<std::size_t>(J + 1)] = static_cast<int>(rows.size());
    }
    cholmod_sparse G{};
    G.nrow = G.ncol = static_cast<std::size_t>(m);
    G.nzmax = rows.size();
    G.p = p.data();
    G.i = rows.data();
    G.stype = -1;  // symmetric, lower part read
    G.itype = CHOLMOD_INT;
    G.xtype = CHOLMOD_PATTERN;
    G.dtype = CHOLMOD_DOUBLE;
    G.sorted = 1;
    G.packed = 1;
    std::vector<int> node_perm(static_cast<std::size_t>(m)), perm(static_cast<std::size_t>(n));
    const int ok = ordering == CholmodOrdering::amd ? cholmod_amd(&G, nullptr, 0, node_perm.data(), &c)
                                                    : cholmod_metis(&G, nullptr, 0, 1, node_perm.data(), &c);
    if (!ok) return false;
    for (Index k = 0; k < m; ++k)
      for (int b = 0; b < block; ++b) perm[static_cast<std::size_t>(block * k + b)] = block * node_perm[static_cast<std::size_t>(k)] + b;
    if (m_cholmodFactor) {
      cholmod_free_factor(&m_cholmodFactor, &c);
      m_cholmodFactor = nullptr;
    }
    cholmod_sparse view = Eigen::viewAsCholmod(A.selfadjointView<Eigen::Lower>());
    const int saved_nmethods = c.nmethods, saved_ordering = c.method[0].ordering;
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_GIVEN;
    m_cholmodFactor = cholmod_analyze_p(&view, perm.data(), nullptr, 0, &c);
    c.nmethods = saved_nmethods;
    c.method[0].ordering = saved_ordering;
    this->m_isInitialized = true;
    this->m_info = m_cholmodFactor ? Eigen::Success : Eigen::NumericalIssue;
    m_analysisIsOk = m_cholmodFactor != nullptr;
    m_factorizationIsOk = false;
    return m_cholmodFactor != nullptr;
  }

  /// Squared diagonal of L in elimination order (entries 0 .. n-1).
  Eigen::VectorXd pivots() const {
    const cholmod_factor* L = m_cholmodFactor;
    const Index n = static_cast<Index>(L->n);
    Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
    const double* x = static_cast<const double*>(L->x);
    if (L->is_super) {
      const int* super = static_cast<const int*>(L->super);
      const int* pi = static_cast<const int*>(L->pi);
      const int* px = static_cast<const int*>(L->px);
      for (std::size_t s = 0; s < L->nsuper; ++s) {
        const int ncols = super[s + 1] - super[s], nrows = pi[s + 1] - pi[s];
        // Supernode s is a dense column-major nrows x ncols block starting at x + px[s].
        for (int j = 0; j < ncols; ++j) d[super[s] + j] = x[px[s] + j * (nrows + 1)];
      }
    } else {
      const int* p = static_cast<const int*>(L->p);
      for (Index k = 0; k < n; ++k) d[k] = x[p[k]];
    }
    if (L->is_ll) d = d.array().square();
    return d;
  }
  Index original_column(Index k) const {
    const int* perm = static_cast<const int*>(m_cholmodFactor->Perm);
    return perm ? perm[k] : k;
  }
};

}  // namespace detail

/// A symmetric positive definite solver (an SPDSolver, see efg/solve/near_symmetric.hpp).
class CholmodSolver : public detail::DirectSolverBase<CholmodSolver> {
public:
  static constexpr const char* name = "CholmodSolver";

  /// @param options pivot tolerances, ordering, block size 0 (detect) .. 16.
  explicit CholmodSolver(CholmodOptions options = {}) : options_(options.pivots), cholmod_options_(options) {
    check_options();
    EFG_REQUIRE(options.block_size >= 0 && options.block_size <= 16, "CholmodSolver: block_size = ", options.block_size,
                ", expected 0 (automatic) .. 16");
    for (int k = 0; k < 3; ++k) {
      EFG_REQUIRE(options.relax_columns[k] >= 0 && (k == 0 || options.relax_columns[k] >= options.relax_columns[k - 1]),
                  "CholmodSolver: relax_columns[", k, "] = ", options.relax_columns[k],
                  ", expected >= 0 and not below relax_columns[", k > 0 ? k - 1 : 0, "]");
      EFG_REQUIRE(options.relax_zeros[k] >= 0 && options.relax_zeros[k] <= 1, "CholmodSolver: relax_zeros[", k,
                  "] = ", options.relax_zeros[k], ", expected 0 <= relax_zeros <= 1");
    }
    llt_.set_relaxation(options.relax_columns, options.relax_zeros);
    llt_.set_ordering(options.ordering);
  }
  explicit CholmodSolver(const SparseMatrix& A, CholmodOptions options = {}) : CholmodSolver(options) { compute(A); }
  /// Pivot settings only (the interface shared with SparseSPDSolver).
  /// @param pivots the tolerances of the pivot classification.
  explicit CholmodSolver(SPDSolverOptions pivots) : CholmodSolver(CholmodOptions{pivots}) {}
  CholmodSolver(const SparseMatrix& A, SPDSolverOptions pivots) : CholmodSolver(CholmodOptions{pivots}) { compute(A); }
  CholmodSolver(const CholmodSolver&) = delete;
  CholmodSolver& operator=(const CholmodSolver&) = delete;

  /// Symbolic analysis (ordering, supernodes) of A's pattern.
  /// @param A square and compressed (else efg::Error).
  /// @return this solver.
  CholmodSolver& analyze(const SparseMatrix& A) {
    detail::check_square(A, "CholmodSolver::analyze");
    EFG_REQUIRE(A.isCompressed(), "CholmodSolver::analyze: the matrix is not compressed; call makeCompressed()");
    int block = cholmod_options_.block_size;
    if (block == 0) block = detail::node_block_size(A);
    if (cholmod_options_.ordering != CholmodOrdering::automatic && block > 1 && A.rows() % block == 0) {
      EFG_REQUIRE(llt_.analyze_blocked(A, block, cholmod_options_.ordering), "CholmodSolver::analyze: CHOLMOD's "
                  "symbolic analysis failed (status ", llt_.cholmod().status, ", e.g. out of memory)");
    } else {
      llt_.analyzePattern(A);
      EFG_REQUIRE(llt_.info() == Eigen::Success && llt_.factor() != nullptr, "CholmodSolver::analyze: CHOLMOD's "
                  "symbolic analysis failed (status ", llt_.cholmod().status, ", e.g. out of memory)");
    }
    record_analysis(A);
    return *this;
  }

  /// Numeric factorisation of A, with the pattern of the last analyze(). A matrix that is not
  /// positive definite is reported in info() / report() (the column), not thrown.
  /// @param A symmetric (within the symmetry tolerance), the analysed pattern.
  /// @return this solver.
  CholmodSolver& factorize(const SparseMatrix& A) {
    check_factorizable(A);
    detail::check_symmetric(A, options_.symmetry_tolerance, "CholmodSolver::factorize");
    llt_.factorize(A);
    const Eigen::VectorXd diag = A.diagonal();
    const cholmod_factor* L = llt_.factor();
    const Index minor = static_cast<Index>(L->minor);
    if (minor < rows()) {
      report_ = FactorReport{};
      report_.status = FactorStatus::not_positive_definite;
      report_.column = llt_.original_column(minor);
      report_.message = detail::concat("CholmodSolver: the matrix is not positive definite: CHOLMOD met a "
                                       "non-positive pivot at column ", report_.column, " (diagonal entry ",
                                       diag[report_.column], "); expected a symmetric positive definite matrix "
                                       "(check the essential boundary conditions, the penalty factor or the Nitsche parameter)");
    } else {
      const Eigen::VectorXd d = llt_.pivots();
      Eigen::VectorXd permuted(rows());
      for (Index k = 0; k < rows(); ++k) permuted[k] = diag[llt_.original_column(k)];
      detail::classify_pivots(
          d, permuted, [&](Index k) { return llt_.original_column(k); }, options_.singular_tolerance, "CholmodSolver",
          report_);
    }
    finish_factorization();
    return *this;
  }

  /// Nonzeros of L and floating-point operations of one factorisation, as CHOLMOD's analysis
  /// estimated them (0 before analyze()).
  /// @return the nonzeros of L.
  double factor_nonzeros() const { return analysed() ? llt_.cholmod().lnz : 0.0; }
  double factor_flops() const { return analysed() ? llt_.cholmod().fl : 0.0; }
  /// Entries L's storage holds: factor_nonzeros() plus the explicit zeros of the relaxed
  /// supernodes (CholmodOptions::relax_columns / relax_zeros); 0 before analyze().
  /// @return the stored entries of L (8 bytes each).
  double factor_stored_entries() const {
    if (!analysed() || !llt_.factor()) return 0.0;
    const cholmod_factor* L = llt_.factor();
    return static_cast<double>(L->is_super ? L->xsize : L->nzmax);
  }

  /// @param b right-hand side(s), rows() rows.
  /// @return A^-1 b.
  /// @throws efg::Error without a successful factorisation, or when CHOLMOD's solve fails.
  template <class Rhs>
  Eigen::Matrix<double, Eigen::Dynamic, Rhs::ColsAtCompileTime> solve(const Eigen::MatrixBase<Rhs>& b) const {
    check_solvable(b);
    Eigen::Matrix<double, Eigen::Dynamic, Rhs::ColsAtCompileTime> x = llt_.solve(b.derived());
    EFG_REQUIRE(llt_.info() == Eigen::Success, "CholmodSolver::solve: CHOLMOD's triangular solve failed");
    return x;
  }

private:
  void check_options() const {
    EFG_REQUIRE(options_.singular_tolerance >= 0 && options_.singular_tolerance < 1,
                "CholmodSolver: singular_tolerance = ", options_.singular_tolerance, ", expected 0 <= tolerance < 1");
  }

  SPDSolverOptions options_;
  CholmodOptions cholmod_options_;
  mutable detail::InspectableSupernodalLLT llt_;
};

}  // namespace efg
