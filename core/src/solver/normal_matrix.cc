#include "solver/normal_matrix.h"

#include <algorithm>
#include <thread>

namespace macrocal::solver_internal {

NormalMatrixBuilder::NormalMatrixBuilder(const RowSystem& system, int threads)
    : s_(system), threads_(std::max(1, threads)) {
  const int64_t slots = s_.num_rows * s_.width;
  start_.assign(static_cast<size_t>(s_.num_columns) + 1, 0);
  for (int64_t p = 0; p < slots; ++p) {
    if (s_.column[p] >= 0) ++start_[s_.column[p] + 1];
  }
  for (int32_t c = 0; c < s_.num_columns; ++c) start_[c + 1] += start_[c];
  slot_.resize(start_.back());
  std::vector<int64_t> at(start_.begin(), start_.end() - 1);
  for (int64_t p = 0; p < slots; ++p) {
    if (s_.column[p] >= 0) slot_[at[s_.column[p]]++] = p;
  }
}

template <typename Visit>
void NormalMatrixBuilder::ForColumnBlocks(Visit visit) const {
  // Blocks of about equal work (slots), one per thread.
  const int32_t n = s_.num_columns;
  std::vector<int32_t> bound{0};
  const int64_t total = start_.back();
  for (int t = 1; t < threads_; ++t) {
    const int64_t target = total * t / threads_;
    const int32_t c = static_cast<int32_t>(
        std::lower_bound(start_.begin(), start_.end(), target) -
        start_.begin());
    bound.push_back(std::clamp(c, bound.back(), n));
  }
  bound.push_back(n);
  std::vector<std::thread> workers;
  for (size_t b = 1; b + 1 < bound.size(); ++b) {
    workers.emplace_back(visit, bound[b], bound[b + 1]);
  }
  visit(bound[0], bound[1]);
  for (std::thread& w : workers) w.join();
}

std::vector<int64_t> NormalMatrixBuilder::RowSizes() const {
  std::vector<int64_t> size(s_.num_columns, 0);
  const int width = s_.width;
  ForColumnBlocks([&](int32_t begin, int32_t end) {
    std::vector<int32_t> mark(s_.num_columns, -1);
    for (int32_t c = begin; c < end; ++c) {
      int64_t count = 0;
      for (int64_t e = start_[c]; e < start_[c + 1]; ++e) {
        const int64_t base = slot_[e] / width * width;
        for (int k = 0; k < width; ++k) {
          const int32_t d = s_.column[base + k];
          if (d >= 0 && mark[d] != c) {
            mark[d] = c;
            ++count;
          }
        }
      }
      size[c] = count;
    }
  });
  return size;
}

void NormalMatrixBuilder::Fill(const int64_t* row_start, int32_t* column,
                               double* value) const {
  const int width = s_.width;
  ForColumnBlocks([&](int32_t begin, int32_t end) {
    std::vector<double> sum(s_.num_columns, 0.0);
    std::vector<uint8_t> touched(s_.num_columns, 0);
    std::vector<int32_t> list;
    for (int32_t c = begin; c < end; ++c) {
      list.clear();
      list.push_back(c);  // the diagonal first
      touched[c] = 1;
      for (int64_t e = start_[c]; e < start_[c + 1]; ++e) {
        const int64_t p = slot_[e];
        const double v = s_.value[p];
        const int64_t base = p / width * width;
        for (int k = 0; k < width; ++k) {
          const int32_t d = s_.column[base + k];
          if (d < 0) continue;
          if (!touched[d]) {
            touched[d] = 1;
            list.push_back(d);
          }
          sum[d] += v * s_.value[base + k];
        }
      }
      int64_t at = row_start[c];
      for (int32_t d : list) {
        column[at] = d;
        value[at] = sum[d];
        ++at;
        sum[d] = 0;
        touched[d] = 0;
      }
    }
  });
}

std::vector<double> NormalMatrixBuilder::Rhs() const {
  std::vector<double> g(s_.num_columns, 0.0);
  for (int32_t c = 0; c < s_.num_columns; ++c) {
    double sum = 0;
    for (int64_t e = start_[c]; e < start_[c + 1]; ++e) {
      sum += s_.value[slot_[e]] * s_.rhs[slot_[e] / s_.width];
    }
    g[c] = sum;
  }
  return g;
}

}  // namespace macrocal::solver_internal
