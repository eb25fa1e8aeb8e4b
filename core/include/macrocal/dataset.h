// Dataset: the observations a model reads from one input file, of the
// model's kind (pairs or events), with the table they came from (so that
// outputs can carry every input column through unchanged).
#ifndef MACROCAL_DATASET_H_
#define MACROCAL_DATASET_H_

#include <string>

#include "macrocal/csv_table.h"
#include "macrocal/event_observations.h"
#include "macrocal/model_instance.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal {

struct DatasetOptions {
  bool require_truth = false;  // the known-answer column must be there
  bool ignore_truth = false;   // do not read it (nor weights): apply
};

struct Dataset {
  CsvTable table;
  ObservationKind kind = ObservationKind::kPairs;
  PairObservations pairs;    // kind pairs
  EventObservations events;  // kind events

  int64_t size() const {
    return kind == ObservationKind::kPairs ? pairs.size() : events.size();
  }
  const DeviceRegistry& devices() const {
    return kind == ObservationKind::kPairs ? pairs.devices : events.devices;
  }
  // The table row of observation i.
  int64_t input_row(int64_t i) const {
    return kind == ObservationKind::kPairs ? pairs.input_row[i]
                                           : events.input_row[i];
  }
};

// Reads `path` ("-": standard input) with the model's columns.
Result<Dataset> ReadDataset(const ModelInstance& model, const std::string& path,
                            const DatasetOptions& options = {});
// The same from a table already read.
Result<Dataset> DatasetFromTable(const ModelInstance& model, CsvTable table,
                                 const DatasetOptions& options = {});

}  // namespace macrocal

#endif  // MACROCAL_DATASET_H_
