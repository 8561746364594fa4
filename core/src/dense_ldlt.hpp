// A dense symmetric indefinite factorization, Pᵀ A P = L D Lᵀ with Bunch–Kaufman pivoting (1 × 1
// and 2 × 2 blocks in D), for the small KKT systems of Ipopt's interior-point steps on pivot's QPs
// (tens to a few hundred rows). It reports the inertia Ipopt needs (how many eigenvalues are
// negative) and flags numerically singular matrices. Columns that are zero below a pivot are
// skipped in the update, so the sparse structure of a KKT matrix (diagonal slack rows, few
// couplings) costs little. All storage is the caller's: the functions allocate nothing.
#pragma once

namespace pivot::internal {

struct LdltInertia {
  int positive = 0;
  int negative = 0;
  int zero = 0;  // pivots that lost every digit to cancellation: the matrix is singular
};

// Caller-owned storage for one n × n factorization.
struct LdltView {
  int n = 0;
  double* a = nullptr;   // n × n column-major, the full symmetric matrix in; L and D out
  int* perm = nullptr;   // n, out: row k of the factor is row perm[k] of A
  int* block = nullptr;  // n: 1 for a 1 × 1 pivot, 2 / −2 for the first / second row of a 2 × 2
  int* scratch = nullptr;       // n ints, used during the factorization only
  double* row_scale = nullptr;  // n doubles, used during the factorization only
  int* extent = nullptr;        // 2n ints, out: column k of L is zero outside rows
                                // [extent[2k], extent[2k + 1]) (the solves skip the rest)
  double* scale = nullptr;      // n doubles or null: the symmetric scaling S the matrix in `a`
                                // carries (a holds S A S; the solve then returns x of A x = b)
};

// Scales the matrix in `v.a` to S A S in place (Ruiz: a few sweeps that bring every row's largest
// entry near 1, since an interior point's KKT matrix mixes barrier terms of 10⁻¹⁰ and 10¹⁰) and
// writes S to `v.scale`. Congruent: the inertia of S A S is that of A.
void ldlt_equilibrate(const LdltView& v);

// Factors the matrix in `v.a` in place. A pivot is zero when its magnitude is at most 64 ε times
// the largest entry of its row (the matrix is singular to working precision); its column is then
// left out of the elimination, and the inertia counts it as zero.
LdltInertia ldlt_factor(const LdltView& v);

// Solves A x = b with the factor of `v` (ldlt_factor must have found no zero pivot);
// `rhs` holds b in and x out; `work` is n doubles.
void ldlt_solve(const LdltView& v, double* rhs, double* work);

}  // namespace pivot::internal
