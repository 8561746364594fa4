// Bunch–Kaufman LDLᵀ (dense_ldlt.hpp).
#include "dense_ldlt.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

namespace pivot::internal {
namespace {

constexpr double kAlpha = 0.64038820320220756;  // (1 + √17) / 8: bounds the growth of |L|
constexpr double kZeroPivot = 64 * std::numeric_limits<double>::epsilon();

double& at(const LdltView& v, int i, int j) { return v.a[static_cast<std::size_t>(j) * v.n + i]; }

// Symmetric interchange of rows and columns i and j, with their bookkeeping.
void interchange(const LdltView& v, int i, int j) {
  if (i == j) return;
  for (int c = 0; c < v.n; ++c) std::swap(at(v, i, c), at(v, j, c));
  for (int r = 0; r < v.n; ++r) std::swap(at(v, r, i), at(v, r, j));
  std::swap(v.perm[i], v.perm[j]);
  std::swap(v.row_scale[i], v.row_scale[j]);
}

// Rows below `first` where column k (or k2, if given) is nonzero; their count.
int nonzero_rows(const LdltView& v, int first, int k, int k2) {
  int count = 0;
  for (int i = first; i < v.n; ++i)
    if (at(v, i, k) != 0.0 || (k2 >= 0 && at(v, i, k2) != 0.0)) v.scratch[count++] = i;
  return count;
}

// The pivot choice at column k: the size of the block and the row to bring to k (1 × 1) or k + 1.
std::pair<int, int> choose_pivot(const LdltView& v, int k) {
  double colmax = 0.0;
  int r = k;
  for (int i = k + 1; i < v.n; ++i)
    if (std::abs(at(v, i, k)) > colmax) {
      colmax = std::abs(at(v, i, k));
      r = i;
    }
  const double akk = std::abs(at(v, k, k));
  if (akk >= kAlpha * colmax) return {1, k};
  // Largest off-diagonal entry of row r in the trailing block (the matrix is kept symmetric).
  double rowmax = 0.0;
  for (int j = k; j < v.n; ++j)
    if (j != r) rowmax = std::max(rowmax, std::abs(at(v, j, r)));
  if (akk * rowmax >= kAlpha * colmax * colmax) return {1, k};
  if (std::abs(at(v, r, r)) >= kAlpha * rowmax) return {1, r};
  return {2, r};
}

// Eliminates the 1 × 1 pivot at k; false if it is zero.
bool eliminate_1x1(const LdltView& v, int k, LdltInertia& inertia) {
  const double d = at(v, k, k);
  v.block[k] = 1;
  if (std::abs(d) <= kZeroPivot * v.row_scale[k]) {
    ++inertia.zero;
    at(v, k, k) = 0.0;
    for (int i = k + 1; i < v.n; ++i) at(v, i, k) = 0.0;
    return false;
  }
  (d > 0 ? inertia.positive : inertia.negative)++;
  const int m = nonzero_rows(v, k + 1, k, -1);
  // Trailing block −= d l lᵀ with l = column / d: the columns where l is nonzero, each over the
  // contiguous rows from l's first nonzero to its last (a zero entry subtracts exactly 0, and the
  // contiguous loop vectorizes).
  const int lo = m > 0 ? v.scratch[0] : 0, hi = m > 0 ? v.scratch[m - 1] + 1 : 0;
  const double* col_k = &at(v, 0, k);
  for (int jj = 0; jj < m; ++jj) {
    const int j = v.scratch[jj];
    const double l_j = col_k[j] / d;
    double* col_j = &at(v, 0, j);
    for (int i = lo; i < hi; ++i) col_j[i] -= col_k[i] * l_j;
  }
  for (int ii = 0; ii < m; ++ii) at(v, v.scratch[ii], k) /= d;
  return true;
}

// Eliminates the 2 × 2 pivot at (k, k + 1); false if it is singular.
bool eliminate_2x2(const LdltView& v, int k, LdltInertia& inertia) {
  const double d11 = at(v, k, k), d21 = at(v, k + 1, k), d22 = at(v, k + 1, k + 1);
  const double det = d11 * d22 - d21 * d21;
  v.block[k] = 2;
  v.block[k + 1] = -2;
  if (std::abs(det) <= kZeroPivot * std::max(std::abs(d11 * d22), d21 * d21)) {
    ++inertia.zero;
    (d11 + d22 > 0 ? inertia.positive : inertia.negative)++;
    for (int i = k + 2; i < v.n; ++i) at(v, i, k) = at(v, i, k + 1) = 0.0;
    return false;
  }
  if (det < 0) {
    ++inertia.positive;
    ++inertia.negative;
  } else if (d11 + d22 > 0) {
    inertia.positive += 2;
  } else {
    inertia.negative += 2;
  }
  const int m = nonzero_rows(v, k + 2, k, k + 1);
  // Trailing block −= W D⁻¹ Wᵀ, W the two columns below the block; L = W D⁻¹ (over contiguous
  // rows, as for a 1 × 1 pivot).
  const int lo = m > 0 ? v.scratch[0] : 0, hi = m > 0 ? v.scratch[m - 1] + 1 : 0;
  const double *w1_col = &at(v, 0, k), *w2_col = &at(v, 0, k + 1);
  for (int jj = 0; jj < m; ++jj) {
    const int j = v.scratch[jj];
    const double w1 = w1_col[j], w2 = w2_col[j];
    const double l1 = (d22 * w1 - d21 * w2) / det, l2 = (d11 * w2 - d21 * w1) / det;
    double* col_j = &at(v, 0, j);
    for (int i = lo; i < hi; ++i) col_j[i] -= w1_col[i] * l1 + w2_col[i] * l2;
  }
  for (int jj = 0; jj < m; ++jj) {
    const int j = v.scratch[jj];
    const double w1 = at(v, j, k), w2 = at(v, j, k + 1);
    at(v, j, k) = (d22 * w1 - d21 * w2) / det;
    at(v, j, k + 1) = (d11 * w2 - d21 * w1) / det;
  }
  return true;
}

// The rows where each column of L can be nonzero, for the solves.
void record_extents(const LdltView& v) {
  for (int k = 0; k < v.n; ++k) {
    const int first = v.block[k] == 2 ? k + 2 : k + 1;
    int lo = v.n, hi = first;
    for (int i = first; i < v.n; ++i)
      if (at(v, i, k) != 0.0) {
        lo = i;
        break;
      }
    for (int i = v.n - 1; i >= lo; --i)
      if (at(v, i, k) != 0.0) {
        hi = i + 1;
        break;
      }
    v.extent[2 * k] = lo;
    v.extent[2 * k + 1] = std::max(lo, hi);
  }
}

}  // namespace

// Ruiz equilibration: S ← S / √(row maxima of S A S), a few sweeps; A is scaled in place.
void ldlt_equilibrate(const LdltView& v) {
  constexpr int kSweeps = 3;
  for (int i = 0; i < v.n; ++i) v.scale[i] = 1.0;
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    for (int i = 0; i < v.n; ++i) {
      double largest = 0.0;
      for (int j = 0; j < v.n; ++j) largest = std::max(largest, std::abs(at(v, j, i)));
      v.row_scale[i] = largest > 0.0 ? 1.0 / std::sqrt(largest) : 1.0;
    }
    for (int j = 0; j < v.n; ++j)
      for (int i = 0; i < v.n; ++i) at(v, i, j) *= v.row_scale[i] * v.row_scale[j];
    for (int i = 0; i < v.n; ++i) v.scale[i] *= v.row_scale[i];
  }
}

LdltInertia ldlt_factor(const LdltView& v) {
  LdltInertia inertia;
  for (int i = 0; i < v.n; ++i) {
    v.perm[i] = i;
    double largest = 0.0;
    for (int j = 0; j < v.n; ++j) largest = std::max(largest, std::abs(at(v, j, i)));
    v.row_scale[i] = largest;
  }
  int k = 0;
  while (k < v.n) {
    const auto [size, row] = choose_pivot(v, k);
    if (size == 1) {
      interchange(v, k, row);
      eliminate_1x1(v, k, inertia);
      k += 1;
    } else {
      interchange(v, k + 1, row);
      eliminate_2x2(v, k, inertia);
      k += 2;
    }
  }
  record_extents(v);
  return inertia;
}

void ldlt_solve(const LdltView& v, double* rhs, double* work) {
  const int n = v.n;
  // A x = b ⇔ (S A S)(S⁻¹ x) = S b.
  for (int k = 0; k < n; ++k)
    work[k] = v.scale ? v.scale[v.perm[k]] * rhs[v.perm[k]] : rhs[v.perm[k]];
  // L y = P b: L is unit lower triangular, with no entry inside a 2 × 2 block.
  for (int k = 0; k < n; ++k) {
    if (work[k] != 0.0)
      for (int i = v.extent[2 * k]; i < v.extent[2 * k + 1]; ++i) work[i] -= at(v, i, k) * work[k];
  }
  // D z = y, block by block (a zero pivot gives 0).
  for (int k = 0; k < n;) {
    if (v.block[k] == 2) {
      const double d11 = at(v, k, k), d21 = at(v, k + 1, k), d22 = at(v, k + 1, k + 1);
      const double det = d11 * d22 - d21 * d21;
      const double y1 = work[k], y2 = work[k + 1];
      work[k] = det != 0.0 ? (d22 * y1 - d21 * y2) / det : 0.0;
      work[k + 1] = det != 0.0 ? (d11 * y2 - d21 * y1) / det : 0.0;
      k += 2;
    } else {
      work[k] = at(v, k, k) != 0.0 ? work[k] / at(v, k, k) : 0.0;
      k += 1;
    }
  }
  // Lᵀ x' = z, from the last row up.
  for (int k = n - 1; k >= 0; --k) {
    double sum = 0.0;
    for (int i = v.extent[2 * k]; i < v.extent[2 * k + 1]; ++i) sum += at(v, i, k) * work[i];
    work[k] -= sum;
  }
  for (int k = 0; k < n; ++k) rhs[v.perm[k]] = v.scale ? v.scale[v.perm[k]] * work[k] : work[k];
}

}  // namespace pivot::internal
