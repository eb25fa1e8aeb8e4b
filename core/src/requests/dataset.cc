#include "macrocal/dataset.h"

#include <memory>
#include <string>
#include <utility>

#include "macrocal/csv_reader.h"
#include "macrocal/event_observation_io.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal {
namespace {

// A read that failed because --where kept no row of a well-formed file: say
// so rather than what an empty file lacks. Any other failure (a missing
// column, a malformed line before the first row kept) is reported as is.
Status NothingSelected(const CsvReader& reader, const DatasetOptions& options,
                       Status failed) {
  if (options.where.empty() || reader.row() >= 0 || !reader.finished()) {
    return failed;
  }
  return InvalidInput(reader.name() + ": no row has " +
                      RowConditionsText(options.where) + " (" +
                      std::to_string(reader.skipped()) + " rows read)");
}

Result<Dataset> DatasetFromReader(const ModelInstance& model, CsvReader& reader,
                                  const DatasetOptions& options) {
  Dataset data;
  data.table =
      InputRows(reader.name(), reader.header(), std::string(reader.RawHeader()),
                options.keep_raw_rows);
  if (Status s = reader.Where(options.where); !s.ok()) return s;
  data.where = options.where;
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
    // Diagnostic columns the file has: captured row by row.
    const std::vector<DiagnosticColumn>& diagnostics = columns.diagnostics;
    data.diagnostics.resize(diagnostics.size());
    for (size_t k = 0; k < diagnostics.size(); ++k) {
      const int column = reader.ColumnIndex(diagnostics[k].name);
      if (column >= 0) reader.Capture(column, &data.diagnostics[k]);
    }
    PairReadOptions read;
    read.require_reference = options.require_truth && !options.ignore_truth;
    read.allow_missing_reference = options.allow_missing_truth;
    Result<PairObservations> pairs =
        ReadPairObservations(reader, columns, read);
    if (!pairs.ok()) return NothingSelected(reader, options, pairs.status());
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
    if (!events.ok()) {
      return NothingSelected(reader, options, events.status());
    }
    data.events = std::move(events).value();
  }
  data.skipped_rows = reader.skipped();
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
