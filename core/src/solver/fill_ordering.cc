// The fill-reducing ordering of the direct solver. AMD for small problems,
// where it is cheap and good; nested dissection on the compressed column
// graph for large ones (on geometric networks its factor is far smaller,
// and one ordering instead of CHOLMOD trying several halves the analysis);
// or the caller's ranks (an earlier solve's order). The analysis sees only
// the pattern (a view of mt without values), so the copies CHOLMOD makes of
// it carry no values either.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "solver/cholmod_support.h"

namespace macrocal::solver_internal {

cholmod_factor* AnalyseWithOrdering(const cholmod_sparse& mt, Index columns,
                                    const LeastSquaresOptions& options,
                                    cholmod_common* cc,
                                    std::string* ordering_name) {
  const Index n = static_cast<Index>(mt.nrow);
  cholmod_sparse pattern = mt;
  pattern.ncol = static_cast<size_t>(columns);
  pattern.xtype = CHOLMOD_PATTERN;
  pattern.x = nullptr;
  ordering_name->clear();
  if (n >= options.nested_dissection_min_columns &&
      options.column_rank != nullptr &&
      options.column_rank->size() == static_cast<size_t>(n)) {
    std::vector<Index> perm(static_cast<size_t>(n));
    std::iota(perm.begin(), perm.end(), Index{0});
    const std::vector<int64_t>& rank = *options.column_rank;
    std::stable_sort(perm.begin(), perm.end(),
                     [&rank](Index a, Index b) { return rank[a] < rank[b]; });
    cc->nmethods = 1;
    cc->method[0].ordering = CHOLMOD_GIVEN;
    *ordering_name = "given (" + std::to_string(n) + " ranked columns)";
    return cholmod_l_analyze_p(&pattern, perm.data(), nullptr, 0, cc);
  }
  if (n >= options.nested_dissection_min_columns) {
    std::vector<Index> perm;
    Index groups = 0;
    if (CompressedNestedDissection(pattern, &perm, &groups)) {
      cc->nmethods = 1;
      cc->method[0].ordering = CHOLMOD_GIVEN;
      *ordering_name = "METIS on " + std::to_string(groups) + " column groups";
      return cholmod_l_analyze_p(&pattern, perm.data(), nullptr, 0, cc);
    }
    cc->nmethods = 2;
    cc->method[0].ordering = CHOLMOD_AMD;
    cc->method[1].ordering = CHOLMOD_METIS;
    return cholmod_l_analyze(&pattern, cc);
  }
  cc->nmethods = 1;
  cc->method[0].ordering = CHOLMOD_AMD;
  return cholmod_l_analyze(&pattern, cc);
}

}  // namespace macrocal::solver_internal
