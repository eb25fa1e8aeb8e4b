#include "macrocal/robust_loss.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "macrocal/name_table.h"

namespace macrocal {

namespace {

constexpr NameTable<Loss, 4> kLossNames{{{Loss::kSquared, "squared"},
                                         {Loss::kHuber, "huber"},
                                         {Loss::kCauchy, "cauchy"},
                                         {Loss::kTukey, "tukey"}},
                                        "loss"};

}  // namespace

const char* ToString(Loss loss) { return kLossNames.Name(loss); }

Result<Loss> ParseLoss(std::string_view name) { return kLossNames.Parse(name); }

double DefaultTuning(Loss loss) {
  switch (loss) {
    case Loss::kSquared:
      return 0.0;
    case Loss::kHuber:
      return 1.345;
    case Loss::kCauchy:
      return 2.385;
    case Loss::kTukey:
      return 4.685;
  }
  return 0.0;
}

double RobustWeight(Loss loss, double u, double c) {
  const double a = std::abs(u);
  switch (loss) {
    case Loss::kSquared:
      return 1.0;
    case Loss::kHuber:
      return a <= c ? 1.0 : c / a;
    case Loss::kCauchy:
      return 1.0 / (1.0 + (u / c) * (u / c));
    case Loss::kTukey: {
      if (a >= c) return 0.0;
      const double t = 1.0 - (u / c) * (u / c);
      return t * t;
    }
  }
  return 1.0;
}

double RobustScale(const std::vector<double>& residuals) {
  std::vector<double> v;
  v.reserve(residuals.size());
  for (double r : residuals) {
    if (std::isfinite(r)) v.push_back(r);
  }
  if (v.empty()) return 0.0;
  auto median = [](std::vector<double>& x) {
    const size_t h = x.size() / 2;
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(h),
                     x.end());
    double m = x[h];
    if (x.size() % 2 == 0) {
      m = 0.5 *
          (m + *std::max_element(x.begin(),
                                 x.begin() + static_cast<std::ptrdiff_t>(h)));
    }
    return m;
  };
  const double center = median(v);
  for (double& r : v) r = std::abs(r - center);
  return median(v) / 0.6745;
}

}  // namespace macrocal
