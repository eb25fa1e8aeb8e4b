// Internal to the sparse solver: the normal matrix N = Bᵀ B and the vector
// Bᵀ c of a sparse system B z ≈ c given row by row (at most `width`
// coefficients a row, column −1 = empty slot), in compressed rows, both
// triangles, the diagonal first in every row (the layout hypre's ParCSR
// matrices use).
//
// Built in two passes (sizes, then values; Gustavson's row-by-row product
// with a dense accumulator), in parallel over blocks of rows of N, so that N
// is held once, in the caller's arrays, and no per-entry allocation or
// sort is made.
#ifndef MACROCAL_SOLVER_NORMAL_MATRIX_H_
#define MACROCAL_SOLVER_NORMAL_MATRIX_H_

#include <cstdint>
#include <vector>

namespace macrocal::solver_internal {

struct RowSystem {
  int64_t num_rows = 0;
  int32_t num_columns = 0;
  int width = 0;
  const int32_t* column = nullptr;  // num_rows × width
  const double* value = nullptr;    // num_rows × width (weights applied)
  const double* rhs = nullptr;      // num_rows (weights applied)
};

class NormalMatrixBuilder {
 public:
  // Indexes the rows of every column (the transpose of the pattern).
  NormalMatrixBuilder(const RowSystem& system, int threads);

  // Entries of each row of N (diagonal included); their sum is nnz(N).
  std::vector<int64_t> RowSizes() const;
  // Fills row r of N at [row_start[r], row_start[r + 1]) of column/value.
  void Fill(const int64_t* row_start, int32_t* column, double* value) const;
  // Bᵀ c.
  std::vector<double> Rhs() const;

 private:
  template <typename Visit>
  void ForColumnBlocks(Visit visit) const;

  RowSystem s_;
  int threads_;
  std::vector<int64_t> start_;  // num_columns + 1
  std::vector<int64_t> slot_;   // slots (row · width + k) of each column
};

}  // namespace macrocal::solver_internal

#endif  // MACROCAL_SOLVER_NORMAL_MATRIX_H_
