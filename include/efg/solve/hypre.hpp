#pragma once
/// @file
/// HypreSolver: A x = b for A symmetric positive definite by conjugate gradients preconditioned
/// with one BoomerAMG V-cycle (hypre, component efg::hypre); details in the header's own comment.
// HypreSolver: conjugate gradients with an algebraic-multigrid preconditioner, through hypre's
// BoomerAMG and ParCSR PCG (component efg::hypre; the only efg header that includes hypre or MPI).
//
// Why: a sparse Cholesky factor of a 2D EFG stiffness grows as n^1.3 in time and fills memory
// (1M DOFs: 9 GB); AMG-preconditioned CG needs a number of iterations that does not grow with n
// (27 at 80k and at 1M DOFs on the cantilever), so its cost stays proportional to the matrix and
// its memory to a few copies of it. See docs/convergence.md, "The 1M-DOF cantilever".
//
// Same workflow as CholmodSolver (solve_with, compute, analyze / factorize / solve, info,
// report): analyze(A) records the pattern and the unknowns per node; factorize(A) copies A into
// hypre and builds the multigrid hierarchy (the setup, what a factorisation is to a direct
// solver); solve(b) runs PCG from x = 0 to |b - A x|_2 <= tolerance |b|_2. A solve that stops
// short returns its last iterate with info() = NoConvergence and report() naming the residual
// reached and the iterations (a matrix that is not positive definite usually shows up here: CG
// has no pivots to inspect). A diagonal entry <= 0 is reported by factorize() as not positive
// definite, with its column. Misuse and bad input throw efg::Error.
//
// A is read in full: a symmetric matrix stored in both triangles is handed over as it is (its
// compressed columns are its compressed rows), one stored as its lower triangle is completed
// first. The solver is serial: one process holds the whole matrix on MPI_COMM_SELF, so it also
// works inside a program launched by mpirun (each rank solving its own system). MPI is
// initialised on the first HypreSolver constructed, unless the program did it before, and
// finalised at exit if efg initialised it; a program that uses MPI itself should initialise it
// first. hypre keeps global state: use HypreSolver from one thread at a time.
//
// Memory: Debian's libHYPRE loads SuperLU_DIST, whose load-time constructors set glibc's malloc
// options for the whole program (mallopt: M_MMAP_MAX 0, M_TRIM_THRESHOLD -1), so large blocks
// come from the heap and freed ones stay resident: at 1M DOFs that raised the peak memory of a
// CHOLMOD solve in the same program from 8958 to 10084 MB. A program that includes this header
// gets glibc's defaults back at start-up (define EFG_HYPRE_KEEP_MALLOC_OPTIONS to keep
// SuperLU_DIST's); neither hypre nor SuperLU needs them for correctness.

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <HYPRE.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <HYPRE_krylov.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/solve/linear.hpp"

namespace efg {

/// The iteration and the multigrid hierarchy of HypreSolver. The defaults are the settings
/// measured best on 2D EFG elasticity (docs/convergence.md): HMIS coarsening, extended+i
/// interpolation, l1-scaled symmetric Gauss-Seidel smoothing, one V-cycle per CG step.
struct HypreOptions {
  double tolerance = 1e-8;  ///< relative residual |b - A x|_2 / |b|_2 to reach, 0 < tolerance < 1
  int max_iterations = 500;  ///< CG iterations before the solve is reported as not converged
  /// Unknowns per node, numbered node by node (BoomerAMG's systems approach: coarsening sees
  /// only couplings between like unknowns). 0: 2 when every column pair (2j, 2j+1) has one
  /// pattern (EFG and FEM elasticity), else 1.
  int unknowns_per_node = 0;
  /// A coupling is strong when it is at least this fraction of the row's largest: higher keeps
  /// fewer couplings, so coarser levels are sparser and the iteration count grows. 0 < t < 1.
  double strong_threshold = 0.5;
  /// Levels coarsened aggressively (fewer coarse points, lower setup and memory, a few more
  /// iterations); 0 .. 10.
  int aggressive_levels = 1;
  /// Interpolation weights kept per row (truncation of the prolongator); 0 keeps all.
  int interpolation_entries = 4;
};

namespace detail {

#if defined(__GLIBC__) && !defined(EFG_HYPRE_KEEP_MALLOC_OPTIONS)
// Runs after the shared libraries' constructors, so it undoes SuperLU_DIST's (file comment).
inline bool restore_glibc_malloc_defaults() {
  mallopt(M_MMAP_MAX, 65536);             // glibc's default
  mallopt(M_TRIM_THRESHOLD, 128 * 1024);  // glibc's default
  return true;
}
inline const bool glibc_malloc_defaults_restored = restore_glibc_malloc_defaults();
#endif

// MPI and hypre started once per process, stopped at exit only if efg started them.
class HypreSession {
public:
  static void ensure() { static const HypreSession session; }
  HypreSession(const HypreSession&) = delete;
  HypreSession& operator=(const HypreSession&) = delete;

private:
  HypreSession() {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) {
      int provided = 0;
      EFG_REQUIRE(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) == MPI_SUCCESS,
                  "HypreSolver: MPI_Init_thread failed; expected a working MPI library (Debian: libopenmpi3)");
      owns_mpi_ = true;
    }
    HYPRE_Init();
  }
  ~HypreSession() {
    HYPRE_Finalize();
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (owns_mpi_ && !finalised) MPI_Finalize();
  }
  bool owns_mpi_ = false;
};

}  // namespace detail

/// A symmetric positive definite solver (an SPDSolver, see efg/solve/near_symmetric.hpp) that
/// iterates instead of factoring; solve() also sets iterations() and residual().
class HypreSolver : public detail::DirectSolverBase<HypreSolver> {
public:
  static constexpr const char* name = "HypreSolver";

  /// @param options tolerance, iteration limit and hierarchy settings (checked).
  explicit HypreSolver(HypreOptions options = {}) : options_(options) {
    EFG_REQUIRE(options.tolerance > 0 && options.tolerance < 1, "HypreSolver: tolerance = ", options.tolerance,
                ", expected 0 < tolerance < 1");
    EFG_REQUIRE(options.max_iterations >= 1, "HypreSolver: max_iterations = ", options.max_iterations,
                ", expected >= 1");
    EFG_REQUIRE(options.unknowns_per_node >= 0 && options.unknowns_per_node <= 16, "HypreSolver: unknowns_per_node = ",
                options.unknowns_per_node, ", expected 0 (automatic) .. 16");
    EFG_REQUIRE(options.strong_threshold > 0 && options.strong_threshold < 1, "HypreSolver: strong_threshold = ",
                options.strong_threshold, ", expected 0 < strong_threshold < 1");
    EFG_REQUIRE(options.aggressive_levels >= 0 && options.aggressive_levels <= 10, "HypreSolver: aggressive_levels = ",
                options.aggressive_levels, ", expected 0 .. 10");
    EFG_REQUIRE(options.interpolation_entries >= 0, "HypreSolver: interpolation_entries = ",
                options.interpolation_entries, ", expected >= 0 (0: keep all)");
    detail::HypreSession::ensure();
  }
  /// As HypreSolver(options), then compute(A).
  /// @param A square, symmetric positive definite.
  /// @param options as for HypreSolver(options).
  explicit HypreSolver(const SparseMatrix& A, HypreOptions options = {}) : HypreSolver(options) { compute(A); }
  HypreSolver(const HypreSolver&) = delete;
  HypreSolver& operator=(const HypreSolver&) = delete;
  ~HypreSolver() { release(); }

  /// Records A's pattern and its unknowns per node (HypreOptions::unknowns_per_node).
  /// @param A square and compressed (else efg::Error).
  /// @return this solver.
  HypreSolver& analyze(const SparseMatrix& A) {
    detail::check_square(A, "HypreSolver::analyze");
    EFG_REQUIRE(A.isCompressed(), "HypreSolver::analyze: the matrix is not compressed; call makeCompressed()");
    functions_ = options_.unknowns_per_node > 0 ? options_.unknowns_per_node : detail::node_block_size(A);
    EFG_REQUIRE(A.rows() % functions_ == 0, "HypreSolver::analyze: ", A.rows(), " rows are not a multiple of ",
                functions_, " unknowns per node");
    release();
    record_analysis(A);
    return *this;
  }

  /// Copies A into hypre and builds the multigrid hierarchy. A diagonal entry that is not
  /// positive is reported in info() / report() (not thrown).
  /// @param A symmetric (within SPDSolverOptions' symmetry tolerance), the analysed pattern.
  /// @return this solver.
  HypreSolver& factorize(const SparseMatrix& A) {
    check_factorizable(A);
    detail::check_symmetric(A, SPDSolverOptions{}.symmetry_tolerance, "HypreSolver::factorize");
    release();
    report_ = FactorReport{};
    const Eigen::VectorXd diag = A.diagonal();
    for (Index k = 0; k < diag.size(); ++k)
      if (!(diag[k] > 0)) {
        report_.status = FactorStatus::not_positive_definite;
        report_.column = k;
        report_.pivot = diag[k];
        report_.message = detail::concat("HypreSolver: the matrix is not positive definite: diagonal entry ", diag[k],
                                         " at column ", k, "; expected a symmetric positive definite matrix (check the "
                                         "essential boundary conditions, the penalty factor or the Nitsche parameter)");
        finish_factorization();
        return *this;
      }
    if (stored_lower_only(A)) {
      const SparseMatrix full = A.selfadjointView<Eigen::Lower>();
      copy_into_hypre(full);
    } else {
      copy_into_hypre(A);
    }
    setup_hierarchy();
    report_.relative_pivot = 1;  // no pivots: CG's failures show in solve()
    report_.status = FactorStatus::success;
    finish_factorization();
    return *this;
  }

  /// @return Success after a successful setup and (if any) a converged last solve;
  ///         NumericalIssue from factorize(); NoConvergence after a solve that stopped short.
  Eigen::ComputationInfo info() const {
    if (report_.status == FactorStatus::not_converged) return Eigen::NoConvergence;
    return report_.status == FactorStatus::success ? Eigen::Success : Eigen::NumericalIssue;
  }

  /// @param b right-hand side, rows() entries, finite.
  /// @return x with |b - A x|_2 <= tolerance |b|_2, or after a solve that stopped short the last
  ///         iterate, with info() = NoConvergence and report() saying how far it got.
  /// @throws efg::Error without a successful factorize(), or for a bad right-hand side.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) {
    if (report_.status == FactorStatus::not_converged) report_ = setup_report_;  // a new solve, a new verdict
    check_solvable(b);
    const Index n = rows();
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    if (b.squaredNorm() == 0) {
      iterations_ = 0;
      residual_ = 0;
      return x;
    }
    HYPRE_IJVectorSetValues(rhs_, static_cast<HYPRE_Int>(n), indices_.data(), b.data());
    HYPRE_IJVectorSetValues(solution_, static_cast<HYPRE_Int>(n), indices_.data(), x.data());
    HYPRE_ParVector rhs = nullptr, solution = nullptr;
    HYPRE_IJVectorGetObject(rhs_, reinterpret_cast<void**>(&rhs));
    HYPRE_IJVectorGetObject(solution_, reinterpret_cast<void**>(&solution));
    HYPRE_ParCSRPCGSolve(pcg_, matrix_, rhs, solution);
    HYPRE_ClearAllErrors();  // a non-converged solve sets HYPRE_ERROR_CONV; it is judged below
    HYPRE_Int iterations = 0;
    HYPRE_PCGGetNumIterations(pcg_, &iterations);
    iterations_ = static_cast<int>(iterations);
    HYPRE_IJVectorGetValues(solution_, static_cast<HYPRE_Int>(n), indices_.data(), x.data());
    // The residual measured here, not hypre's recurrence: it is what the caller gets.
    residual_ = std::numeric_limits<double>::infinity();
    if (x.allFinite()) {
      HYPRE_ParVector product = nullptr;
      HYPRE_IJVectorGetObject(product_, reinterpret_cast<void**>(&product));
      HYPRE_ParCSRMatrixMatvec(1.0, matrix_, solution, 0.0, product);
      Eigen::VectorXd Ax(n);
      HYPRE_IJVectorGetValues(product_, static_cast<HYPRE_Int>(n), indices_.data(), Ax.data());
      residual_ = (b - Ax).norm() / b.norm();
    }
    if (!(residual_ <= 10 * options_.tolerance)) {
      setup_report_ = report_;
      report_.status = FactorStatus::not_converged;
      report_.message = detail::concat(
          "HypreSolver::solve: CG + BoomerAMG stopped at a relative residual of ", residual_, " after ", iterations_,
          " iteration(s) (max_iterations ", options_.max_iterations, "), expected <= ", options_.tolerance,
          "; raise max_iterations, or the matrix is not positive definite or too ill-conditioned for the "
          "tolerance (nu near 0.5, a huge penalty factor: use CholmodSolver)");
      if (!x.allFinite()) x.setZero();
    }
    return x;
  }

  /// @return the CG iterations of the last solve.
  int iterations() const { return iterations_; }
  /// @return the relative residual |b - A x|_2 / |b|_2 of the last solve.
  double residual() const { return residual_; }
  /// @return the unknowns per node the hierarchy was built with (after analyze()).
  int unknowns_per_node() const { return functions_; }

private:
  static bool stored_lower_only(const SparseMatrix& A) {
    for (Index k = 0; k < A.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(A, k); it; ++it)
        if (it.row() < it.col()) return false;
    return true;
  }

  // A's compressed columns, read as rows (A is symmetric), copied into hypre's ParCSR storage.
  void copy_into_hypre(const SparseMatrix& A) {
    const Index n = A.rows();
    const HYPRE_BigInt last = static_cast<HYPRE_BigInt>(n - 1);
    HYPRE_IJMatrixCreate(MPI_COMM_SELF, 0, last, 0, last, &ij_matrix_);
    HYPRE_IJMatrixSetObjectType(ij_matrix_, HYPRE_PARCSR);
    std::vector<HYPRE_Int> row_sizes(static_cast<std::size_t>(n));
    for (Index r = 0; r < n; ++r)
      row_sizes[static_cast<std::size_t>(r)] = static_cast<HYPRE_Int>(A.outerIndexPtr()[r + 1] - A.outerIndexPtr()[r]);
    HYPRE_IJMatrixSetRowSizes(ij_matrix_, row_sizes.data());
    HYPRE_IJMatrixInitialize(ij_matrix_);
    indices_.resize(static_cast<std::size_t>(n));
    for (Index r = 0; r < n; ++r) indices_[static_cast<std::size_t>(r)] = static_cast<HYPRE_BigInt>(r);
    using StorageIndex = SparseMatrix::StorageIndex;
    if constexpr (std::is_same_v<StorageIndex, HYPRE_BigInt>) {
      HYPRE_IJMatrixSetValues(ij_matrix_, static_cast<HYPRE_Int>(n), row_sizes.data(), indices_.data(),
                              A.innerIndexPtr(), A.valuePtr());
    } else {
      const std::vector<HYPRE_BigInt> columns(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
      HYPRE_IJMatrixSetValues(ij_matrix_, static_cast<HYPRE_Int>(n), row_sizes.data(), indices_.data(), columns.data(),
                              A.valuePtr());
    }
    check_hypre(HYPRE_IJMatrixAssemble(ij_matrix_), "assembling the matrix");
    HYPRE_IJMatrixGetObject(ij_matrix_, reinterpret_cast<void**>(&matrix_));
    for (HYPRE_IJVector* v : {&rhs_, &solution_, &product_}) {
      HYPRE_IJVectorCreate(MPI_COMM_SELF, 0, last, v);
      HYPRE_IJVectorSetObjectType(*v, HYPRE_PARCSR);
      HYPRE_IJVectorInitialize(*v);
      HYPRE_IJVectorAssemble(*v);
    }
  }

  void setup_hierarchy() {
    HYPRE_BoomerAMGCreate(&amg_);
    HYPRE_BoomerAMGSetNumFunctions(amg_, functions_);
    HYPRE_BoomerAMGSetStrongThreshold(amg_, options_.strong_threshold);
    HYPRE_BoomerAMGSetCoarsenType(amg_, 10);  // HMIS
    HYPRE_BoomerAMGSetInterpType(amg_, 6);    // extended+i
    HYPRE_BoomerAMGSetPMaxElmts(amg_, options_.interpolation_entries);
    HYPRE_BoomerAMGSetAggNumLevels(amg_, options_.aggressive_levels);
    HYPRE_BoomerAMGSetRelaxType(amg_, 8);  // l1-scaled symmetric Gauss-Seidel: keeps the V-cycle symmetric
    HYPRE_BoomerAMGSetMaxIter(amg_, 1);    // one V-cycle per CG step
    HYPRE_BoomerAMGSetTol(amg_, 0.0);
    HYPRE_BoomerAMGSetPrintLevel(amg_, 0);
    HYPRE_ParCSRPCGCreate(MPI_COMM_SELF, &pcg_);
    HYPRE_PCGSetTol(pcg_, options_.tolerance);
    HYPRE_PCGSetMaxIter(pcg_, options_.max_iterations);
    HYPRE_PCGSetTwoNorm(pcg_, 1);
    HYPRE_PCGSetPrintLevel(pcg_, 0);
    HYPRE_PCGSetPrecond(pcg_, reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSolve),
                        reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSetup), amg_);
    HYPRE_ParVector rhs = nullptr, solution = nullptr;
    HYPRE_IJVectorGetObject(rhs_, reinterpret_cast<void**>(&rhs));
    HYPRE_IJVectorGetObject(solution_, reinterpret_cast<void**>(&solution));
    check_hypre(HYPRE_ParCSRPCGSetup(pcg_, matrix_, rhs, solution), "building the multigrid hierarchy");
  }

  void check_hypre(HYPRE_Int code, const char* what) {
    if (code == 0) return;
    char description[256] = {};
    HYPRE_DescribeError(code, description);
    HYPRE_ClearAllErrors();
    release();
    report_ = FactorReport{};  // no hierarchy: solve() refuses until the next factorize()
    report_.message = detail::concat("HypreSolver: hypre failed ", what, " (error ", code, ": ", description, ")");
    finish_factorization();
    EFG_REQUIRE(false, report_.message);
  }

  void release() {
    if (pcg_) HYPRE_ParCSRPCGDestroy(pcg_);
    if (amg_) HYPRE_BoomerAMGDestroy(amg_);
    if (rhs_) HYPRE_IJVectorDestroy(rhs_);
    if (solution_) HYPRE_IJVectorDestroy(solution_);
    if (product_) HYPRE_IJVectorDestroy(product_);
    if (ij_matrix_) HYPRE_IJMatrixDestroy(ij_matrix_);
    pcg_ = amg_ = nullptr;
    rhs_ = solution_ = product_ = nullptr;
    ij_matrix_ = nullptr;
    matrix_ = nullptr;
  }

  HypreOptions options_;
  int functions_ = 1;
  HYPRE_IJMatrix ij_matrix_ = nullptr;
  HYPRE_ParCSRMatrix matrix_ = nullptr;
  HYPRE_IJVector rhs_ = nullptr, solution_ = nullptr, product_ = nullptr;  // b, x, A x
  HYPRE_Solver amg_ = nullptr, pcg_ = nullptr;
  std::vector<HYPRE_BigInt> indices_;
  FactorReport setup_report_;
  int iterations_ = 0;
  double residual_ = 0;
};

}  // namespace efg
