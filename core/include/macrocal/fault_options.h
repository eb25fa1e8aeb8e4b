// The settings of fault detection (faults.h): one false-alarm rate for every
// family of tests, and the limits of exclusion. Apart from faults.h so that
// a fit request (fit_request.h) can ask for fault exclusion.
#ifndef MACROCAL_FAULT_OPTIONS_H_
#define MACROCAL_FAULT_OPTIONS_H_

namespace macrocal {

struct FaultOptions {
  double alpha = 0.01;  // family-wise false-alarm rate of each family
  int max_rounds = 50;  // exclusions at most
  double min_redundancy = 0.01;
  int min_readings_for_device = 3;  // excluded readings that flag a device
};

}  // namespace macrocal

#endif  // MACROCAL_FAULT_OPTIONS_H_
