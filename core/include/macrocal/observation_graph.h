// ObservationGraph: the devices as vertices, observed pairs as edges.
//
// A Boost.Graph view built from a set of observations (or any list of device
// pairs): which devices are linked through the data (connected components, the
// unit of gauge freedom), and how often each device appears in each role.
#ifndef MACROCAL_OBSERVATION_GRAPH_H_
#define MACROCAL_OBSERVATION_GRAPH_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "macrocal/observations.h"

namespace macrocal {

class ObservationGraph {
 public:
  // Edges between source and target of every row with mask[row] != 0 (all
  // rows when the mask is empty), plus the extra edges given (used to join
  // devices whose parameters are tied together).
  ObservationGraph(const PairObservations& observations,
                   const std::vector<uint8_t>& mask = {},
                   const std::vector<std::pair<int32_t, int32_t>>& extra = {});

  int32_t num_devices() const { return num_devices_; }
  // Component index of every device; devices in no edge get a component of
  // their own. Components are numbered in order of their first device.
  const std::vector<int32_t>& component() const { return component_; }
  int32_t num_components() const { return num_components_; }
  // Observations of each device in each role (0: source, 1: target).
  int64_t degree(int32_t device, int role) const {
    return degree_[role][device];
  }
  // Number of distinct partners of each device in each role.
  int64_t partners(int32_t device, int role) const {
    return partners_[role][device];
  }
  // Devices of each component, in index order.
  std::vector<std::vector<int32_t>> Components() const;

 private:
  int32_t num_devices_ = 0;
  int32_t num_components_ = 0;
  std::vector<int32_t> component_;
  std::vector<int64_t> degree_[2];
  std::vector<int64_t> partners_[2];
};

}  // namespace macrocal

#endif  // MACROCAL_OBSERVATION_GRAPH_H_
