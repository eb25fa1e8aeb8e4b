// ProgressSink: how a long library call tells its caller how far it got.
//
// Stages call Update(stage, fraction) with a short lowercase stage name
// ("reading", "assembling", "solving", ...) and the fraction of that stage
// done, in [0, 1]; within one stage the fractions never decrease, and a
// stage that knows no fraction reports 0 when it starts. Calls come from the
// thread that made the request, often (every few thousand records): a sink
// throttles its own output. A null sink is allowed everywhere and costs one
// test.
#ifndef MACROCAL_PROGRESS_H_
#define MACROCAL_PROGRESS_H_

#include <string_view>

namespace macrocal {

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void Update(std::string_view stage, double fraction) = 0;
};

// sink->Update(stage, fraction) when there is a sink.
inline void ReportProgress(ProgressSink* sink, std::string_view stage,
                           double fraction) {
  if (sink != nullptr) sink->Update(stage, fraction);
}

}  // namespace macrocal

#endif  // MACROCAL_PROGRESS_H_
