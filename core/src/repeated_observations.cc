#include "macrocal/repeated_observations.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <tuple>
#include <unordered_map>

#include "macrocal/name_table.h"

namespace macrocal {

namespace {

constexpr NameTable<Aggregation, 3> kAggregationNames{
    {{Aggregation::kNone, "none"},
     {Aggregation::kMean, "mean"},
     {Aggregation::kMedian, "median"}},
    "aggregation"};

}  // namespace

const char* ToString(Aggregation aggregation) {
  return kAggregationNames.Name(aggregation);
}

Result<Aggregation> ParseAggregation(std::string_view name) {
  return kAggregationNames.Parse(name);
}

namespace {

struct Key {
  int32_t source, target;
  uint64_t reference_bits;
  bool operator==(const Key& o) const {
    return source == o.source && target == o.target &&
           reference_bits == o.reference_bits;
  }
};
struct KeyHash {
  size_t operator()(const Key& k) const {
    uint64_t h =
        (static_cast<uint64_t>(static_cast<uint32_t>(k.source)) << 32) ^
        static_cast<uint32_t>(k.target);
    h ^= k.reference_bits + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    return static_cast<size_t>(h * 0xff51afd7ed558ccdULL);
  }
};

}  // namespace

AggregatedObservations AggregateRepeatedObservations(
    const PairObservations& obs, Aggregation how) {
  AggregatedObservations out;
  PairObservations& agg = out.observations;
  agg.devices = obs.devices;
  if (how == Aggregation::kNone) {
    agg = obs;
    out.count.assign(static_cast<size_t>(obs.size()), 1);
    out.within_sd.assign(static_cast<size_t>(obs.size()), 0.0);
    return out;
  }
  std::unordered_map<Key, int64_t, KeyHash> group_of;
  std::vector<std::vector<int64_t>> members;
  for (int64_t i = 0; i < obs.size(); ++i) {
    Key key{obs.source[i], obs.target[i], 0};
    if (obs.has_reference()) {
      std::memcpy(&key.reference_bits, &obs.reference[i], sizeof(double));
    }
    auto [it, inserted] =
        group_of.emplace(key, static_cast<int64_t>(members.size()));
    if (inserted) members.emplace_back();
    members[it->second].push_back(i);
  }
  const bool weighted = !obs.weight.empty();
  std::vector<double> values;
  for (const auto& rows : members) {
    const int64_t first = rows.front();
    values.clear();
    double sum = 0, weight_sum = 0;
    for (int64_t i : rows) {
      values.push_back(obs.value[i]);
      sum += obs.value[i];
      weight_sum += obs.weight_of(i);
    }
    const double n = static_cast<double>(rows.size());
    const double mean = sum / n;
    double ss = 0;
    for (double v : values) ss += (v - mean) * (v - mean);
    double centre = mean;
    if (how == Aggregation::kMedian) {
      const size_t mid = values.size() / 2;
      std::nth_element(values.begin(), values.begin() + mid, values.end());
      centre = values[mid];
      if (values.size() % 2 == 0) {
        centre =
            (centre + *std::max_element(values.begin(), values.begin() + mid)) /
            2;
      }
    }
    agg.source.push_back(obs.source[first]);
    agg.target.push_back(obs.target[first]);
    agg.value.push_back(centre);
    if (obs.has_reference()) agg.reference.push_back(obs.reference[first]);
    if (weighted) agg.weight.push_back(weight_sum / n);
    agg.input_row.push_back(obs.input_row[first]);
    out.count.push_back(static_cast<int64_t>(rows.size()));
    out.within_sd.push_back(rows.size() > 1 ? std::sqrt(ss / (n - 1)) : 0.0);
  }
  return out;
}

}  // namespace macrocal
