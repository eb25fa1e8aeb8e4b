#include "macrocal/dataset.h"

#include "macrocal/event_observation_io.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal {

Result<Dataset> ReadDataset(const ModelInstance& model, const std::string& path,
                            const DatasetOptions& options) {
  Result<CsvTable> table = CsvTable::ReadFile(path);
  if (!table.ok()) return table.status();
  return DatasetFromTable(model, std::move(table).value(), options);
}

Result<Dataset> DatasetFromTable(const ModelInstance& model, CsvTable table,
                                 const DatasetOptions& options) {
  Dataset data;
  data.kind = model.kind();
  if (data.kind == ObservationKind::kPairs) {
    PairColumns columns = model.pair->columns();
    if (options.ignore_truth) {
      columns.reference.clear();
      columns.weight.clear();
    }
    PairReadOptions read;
    read.require_reference = options.require_truth && !options.ignore_truth;
    Result<PairObservations> pairs = ReadPairObservations(table, columns, read);
    if (!pairs.ok()) return pairs.status();
    data.pairs = std::move(pairs).value();
  } else {
    EventColumns columns = model.event->columns();
    if (options.ignore_truth) {
      columns.truth.clear();
      columns.weight.clear();
    }
    EventReadOptions read;
    read.require_truth = options.require_truth && !options.ignore_truth;
    read.require_shared_event = !options.ignore_truth;
    Result<EventObservations> events =
        ReadEventObservations(table, columns, read);
    if (!events.ok()) return events.status();
    data.events = std::move(events).value();
  }
  data.table = std::move(table);
  return data;
}

}  // namespace macrocal
