// Dataset: the observations a model reads from one input file, of the
// model's kind (pairs or events), with what outputs need of the table they
// came from (its header, the line of each row and, when asked for, each
// row's raw text, so that outputs can carry every input column through
// unchanged). The file is read as a stream (csv_reader.h).
#ifndef MACROCAL_DATASET_H_
#define MACROCAL_DATASET_H_

#include <string>
#include <vector>

#include "macrocal/csv_table.h"
#include "macrocal/event_observations.h"
#include "macrocal/input_rows.h"
#include "macrocal/model_instance.h"
#include "macrocal/observations.h"
#include "macrocal/progress.h"
#include "macrocal/row_filter.h"
#include "macrocal/status.h"

namespace macrocal {

struct DatasetOptions {
  bool require_truth = false;  // the known-answer column must be there
  bool ignore_truth = false;   // do not read it (nor weights): apply
  // Pair models: an empty truth field means "not known" (NaN), for the
  // auto-calibration; otherwise it is an error.
  bool allow_missing_truth = false;
  // Keep every row's raw text (InputRows::RawRow): outputs that carry the
  // input columns through (apply, fit residuals).
  bool keep_raw_rows = false;
  ProgressSink* progress = nullptr;  // told of the reading; may be null
  // Only the rows where every condition holds are read (row_filter.h).
  std::vector<RowCondition> where;
};

struct Dataset {
  InputRows table;
  ObservationKind kind = ObservationKind::kPairs;
  PairObservations pairs;    // kind pairs
  EventObservations events;  // kind events
  // DatasetOptions::where, and the rows it left out.
  std::vector<RowCondition> where;
  int64_t skipped_rows = 0;
  // Pair models: per PairColumns::diagnostics, the column's value on every
  // row read (NaN where not a number); empty when the file lacks it.
  std::vector<std::vector<double>> diagnostics;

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
// The same from a table already read (raw rows always kept).
Result<Dataset> DatasetFromTable(const ModelInstance& model, CsvTable table,
                                 const DatasetOptions& options = {});

}  // namespace macrocal

#endif  // MACROCAL_DATASET_H_
