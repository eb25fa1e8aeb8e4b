#include "macrocal/dataset.h"

#include <memory>
#include <utility>

#include "macrocal/csv_reader.h"
#include "macrocal/event_observation_io.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal {
namespace {

Result<Dataset> DatasetFromReader(const ModelInstance& model, CsvReader& reader,
                                  const DatasetOptions& options) {
  Dataset data;
  data.table =
      InputRows(reader.name(), reader.header(), std::string(reader.RawHeader()),
                options.keep_raw_rows);
  reader.RecordRows(&data.table);
  reader.ReportTo(options.progress);
  ReportProgress(options.progress, "reading", 0.0);
  data.kind = model.kind();
  if (data.kind == ObservationKind::kPairs) {
    PairColumns columns = model.pair->columns();
    if (options.ignore_truth) {
      columns.reference.clear();
      columns.weight.clear();
    }
    PairReadOptions read;
    read.require_reference = options.require_truth && !options.ignore_truth;
    read.allow_missing_reference = options.allow_missing_truth;
    Result<PairObservations> pairs =
        ReadPairObservations(reader, columns, read);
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
        ReadEventObservations(reader, columns, read);
    if (!events.ok()) return events.status();
    data.events = std::move(events).value();
  }
  reader.RecordRows(nullptr);
  reader.ReportTo(nullptr);
  return data;
}

}  // namespace

Result<Dataset> ReadDataset(const ModelInstance& model, const std::string& path,
                            const DatasetOptions& options) {
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(path);
  if (!reader.ok()) return reader.status();
  return DatasetFromReader(model, **reader, options);
}

Result<Dataset> DatasetFromTable(const ModelInstance& model, CsvTable table,
                                 const DatasetOptions& options) {
  Result<std::unique_ptr<CsvReader>> reader =
      CsvReader::FromText(table.text(), table.name());
  if (!reader.ok()) return reader.status();
  DatasetOptions keep = options;
  keep.keep_raw_rows = true;
  return DatasetFromReader(model, **reader, keep);
}

}  // namespace macrocal
