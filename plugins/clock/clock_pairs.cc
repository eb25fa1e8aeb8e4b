#include "clock/clock_pairs.h"

namespace macrocal::clock {

ClockPairs ReceptionsToPairs(const Receptions& r,
                             const std::vector<int64_t>& centres,
                             const std::vector<uint8_t>& event_mask) {
  ClockPairs out;
  PairObservations& p = out.pairs;
  p.devices = r.receivers;
  const auto by_event = r.ByEvent();
  for (int32_t e = 0; e < r.num_events(); ++e) {
    if (!event_mask.empty() && !event_mask[e]) continue;
    const auto& rows = by_event[e];
    if (rows.size() < 2) continue;
    double total = 0;
    for (int64_t i : rows) total += r.weight_of(i);
    for (size_t x = 0; x < rows.size(); ++x) {
      for (size_t y = x + 1; y < rows.size(); ++y) {
        const int64_t i = rows[x], j = rows[y];
        p.source.push_back(r.receiver[i]);
        p.target.push_back(r.receiver[j]);
        p.value.push_back(r.time[j].Minus(centres[r.receiver[j]]));
        p.reference.push_back(r.time[i].Minus(centres[r.receiver[i]]));
        p.weight.push_back(r.weight_of(i) * r.weight_of(j) / total);
        p.input_row.push_back(r.input_row[j]);
        out.event.push_back(e);
      }
    }
  }
  return out;
}

}  // namespace macrocal::clock
