#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "macrocal/csv_table.h"
#include "macrocal/exact_number.h"
#include "macrocal/fault_injection.h"
#include "macrocal/number_format.h"

namespace macrocal {
namespace {

using Type = OptionSpec::Type;

struct Row {
  ExactNumber value;
  double order = 0;  // relative to the earliest, in the order column's unit
  double sd = 0;
};

// Median of a copy.
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The change of every reading of one device (indices `rows` into `data`),
// in the reading's unit; NaN: set to `data[rows[0]].value` (stuck).
std::vector<double> Changes(const FaultInjection& f,
                            const std::vector<Row>& data,
                            const std::vector<int64_t>& rows,
                            std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> change(rows.size(), 0.0);
  const ExactNumber& first = data[rows[0]].value;
  std::vector<double> rel(rows.size()), orders(rows.size());
  double mean_sd = 0;
  for (size_t k = 0; k < rows.size(); ++k) {
    rel[k] = data[rows[k]].value.Minus(first);
    orders[k] = data[rows[k]].order;
    mean_sd += data[rows[k]].sd / static_cast<double>(rows.size());
  }
  // Steps and drift start at a random time in the middle half of the
  // device's span (so that several faulty devices do not change at once).
  std::vector<double> sorted = orders;
  std::sort(sorted.begin(), sorted.end());
  const double t_mid = sorted[static_cast<size_t>(
      (0.25 + 0.5 * unit(rng)) * static_cast<double>(sorted.size() - 1))];
  const double t_end = *std::max_element(orders.begin(), orders.end());
  for (size_t k = 0; k < rows.size(); ++k) {
    const double sd = data[rows[k]].sd;
    if (f.kind == "bias") {
      change[k] = f.size * sd;
    } else if (f.kind == "noise") {
      change[k] = sd * std::sqrt(f.size * f.size - 1) * normal(rng);
    } else if (f.kind == "stuck") {
      change[k] = -rel[k];
    } else if (f.kind == "step") {
      change[k] = orders[k] >= t_mid ? f.size * sd : 0.0;
    } else if (f.kind == "drift") {
      change[k] = orders[k] > t_mid && t_end > t_mid
                      ? f.size * sd * (orders[k] - t_mid) / (t_end - t_mid)
                      : 0.0;
    } else if (f.kind == "nlos") {
      const double u = unit(rng), v = unit(rng);
      change[k] = u < f.fraction ? f.size * sd * (1 + v) : 0.0;
    }
  }
  if (f.kind == "gain") {
    const double m = Median(rel);
    double ss = 0;
    for (double r : rel) ss += (r - m) * (r - m);
    const double spread =
        std::sqrt(ss / static_cast<double>(std::max<size_t>(rel.size(), 1)));
    const double g = spread > 0 ? f.size * mean_sd / spread : 0.0;
    for (size_t k = 0; k < rows.size(); ++k) change[k] = (rel[k] - m) * g;
  }
  return change;
}

}  // namespace

const std::vector<std::string>& FaultKinds() {
  static const std::vector<std::string> kinds = {
      "bias", "gain", "noise", "stuck", "step", "drift", "nlos"};
  return kinds;
}

const std::vector<OptionSpec>& FaultInjectionOptions() {
  static const std::vector<OptionSpec> specs = [] {
    std::vector<std::string> choices = {"none"};
    for (const std::string& k : FaultKinds()) choices.push_back(k);
    return std::vector<OptionSpec>{
        {"fault", Type::kString, "none",
         "inject faults of this kind (docs/faults.md): none, bias, gain, "
         "noise, stuck, step, drift, nlos; adds a column fault (0/1)",
         choices, false},
        {"fault_size",
         Type::kNumber,
         5.0,
         "fault size in standard deviations of the readings' noise (noise: "
         "the device's noise is this many times larger)",
         {},
         false},
        {"fault_count", Type::kInteger, 1, "faulty devices", {}, false},
        {"fault_role",
         Type::kString,
         nlohmann::json(),
         "the role the faulty devices fail in (e.g. transmitter, receiver); "
         "default: the layout's first role",
         {},
         false},
        {"fault_fraction",
         Type::kNumber,
         0.4,
         "nlos: the share of a faulty device's readings that are delayed",
         {},
         false},
        {"fault_seed",
         Type::kInteger,
         nlohmann::json(),
         "random seed of the injection; default: the layout's seed",
         {},
         false}};
  }();
  return specs;
}

Result<FaultInjection> FaultInjectionFromJson(
    const nlohmann::json& o, const nlohmann::json& layout_options) {
  FaultInjection f;
  f.kind = o.value("fault", std::string("none"));
  if (f.kind == "none") f.kind.clear();
  f.size = o.value("fault_size", 5.0);
  f.count = o.value("fault_count", int64_t{1});
  if (o.contains("fault_role") && o["fault_role"].is_string()) {
    f.role = o["fault_role"].get<std::string>();
  }
  f.fraction = o.value("fault_fraction", 0.4);
  if (o.contains("fault_seed") && o["fault_seed"].is_number_integer()) {
    f.seed = o["fault_seed"].get<uint64_t>();
  } else if (layout_options.contains("seed") &&
             layout_options["seed"].is_number_integer()) {
    f.seed = layout_options["seed"].get<uint64_t>();
  }
  if (!std::isfinite(f.size) || f.size <= 0) {
    return InvalidArgument("--fault-size must be a positive number");
  }
  if (f.kind == "noise" && f.size < 1) {
    return InvalidArgument(
        "--fault-size of a noise fault is the factor on the noise and must "
        "be at least 1");
  }
  if (f.count < 1) return InvalidArgument("--fault-count must be at least 1");
  if (!(f.fraction > 0 && f.fraction <= 1)) {
    return InvalidArgument("--fault-fraction must be in (0, 1]");
  }
  return f;
}

Status InjectFaults(const FaultInjection& f, Simulated* sim) {
  if (f.kind.empty()) return Status::Ok();
  if (std::find(FaultKinds().begin(), FaultKinds().end(), f.kind) ==
      FaultKinds().end()) {
    return InvalidArgument("unknown fault kind '" + f.kind + "'");
  }
  const FaultTargets& t = sim->targets;
  if (t.roles.empty() || t.value_column.empty()) {
    return InvalidArgument("this layout does not support fault injection");
  }
  std::string role = f.role.empty() ? t.roles.front().first : f.role;
  std::string device_column, roles_known;
  for (const auto& [r, column] : t.roles) {
    roles_known += (roles_known.empty() ? "" : ", ") + r;
    if (r == role) device_column = column;
  }
  if (device_column.empty()) {
    return InvalidArgument("unknown fault role '" + role +
                           "' (this layout has: " + roles_known + ")");
  }
  if ((f.kind == "step" || f.kind == "drift") && t.order_column.empty()) {
    return InvalidArgument(
        "a " + f.kind +
        " needs readings ordered in time, and this layout has no time or "
        "order column");
  }
  Result<CsvTable> table = CsvTable::Parse(std::move(sim->csv), "simulation");
  if (!table.ok()) return table.status();
  const int value_col = table->ColumnIndex(t.value_column);
  const int device_col = table->ColumnIndex(device_column);
  const int order_col =
      t.order_column.empty() ? -1 : table->ColumnIndex(t.order_column);
  if (value_col < 0 || device_col < 0 ||
      (!t.order_column.empty() && order_col < 0) ||
      static_cast<int64_t>(t.noise_sd.size()) != table->num_rows()) {
    return InvalidArgument(
        "this layout's fault targets do not match its CSV (a simulator "
        "defect)");
  }
  const int64_t n = table->num_rows();
  std::vector<Row> data(n);
  std::map<std::string, std::vector<int64_t>> by_device;
  ExactNumber order0;
  for (int64_t i = 0; i < n; ++i) {
    Result<ExactNumber> v = ParseExactNumber(
        table->Field(i, value_col), table->Where(i, value_col), "a reading");
    if (!v.ok()) return v.status();
    data[i].value = *v;
    if (order_col >= 0) {
      Result<ExactNumber> o = ParseExactNumber(
          table->Field(i, order_col), table->Where(i, order_col), "a time");
      if (!o.ok()) return o.status();
      if (i == 0) order0 = *o;
      data[i].order = o->Minus(order0);
    }
    data[i].sd = t.noise_sd[i];
    by_device[std::string(table->Field(i, device_col))].push_back(i);
  }
  if (f.kind != "stuck") {
    for (double sd : t.noise_sd) {
      if (!(sd > 0) || !std::isfinite(sd)) {
        return InvalidArgument(
            "fault sizes are in standard deviations of the readings' noise, "
            "and this simulation has readings without noise");
      }
    }
  }
  if (f.count > static_cast<int64_t>(by_device.size())) {
    return InvalidArgument(
        "--fault-count " + std::to_string(f.count) + " is more than the " +
        std::to_string(by_device.size()) + " devices of role " + role);
  }
  // Devices by name (a std::map: the order does not depend on hashing).
  std::vector<std::string> names;
  for (const auto& entry : by_device) names.push_back(entry.first);
  std::mt19937_64 rng(f.seed ^ 0x6661756c7473ULL);
  std::vector<std::string> chosen;
  std::sample(names.begin(), names.end(), std::back_inserter(chosen), f.count,
              rng);
  std::vector<uint8_t> faulty(n, 0);
  std::vector<std::string> text(n);
  std::vector<int64_t> lines;
  for (const std::string& name : chosen) {
    const std::vector<int64_t>& rows = by_device[name];
    const std::vector<double> change = Changes(f, data, rows, rng);
    for (size_t k = 0; k < rows.size(); ++k) {
      const int64_t i = rows[k];
      if (f.kind == "stuck") {
        text[i] = FormatExactNumber(data[rows[0]].value);
        faulty[i] = k > 0 && !(data[i].value == data[rows[0]].value);
      } else if (change[k] != 0) {
        text[i] = FormatExactNumber(data[i].value.Plus(change[k]));
        faulty[i] = 1;
      }
    }
  }
  std::string out(table->RawHeader());
  out += ",fault\n";
  for (int64_t i = 0; i < n; ++i) {
    if (text[i].empty()) {
      out += table->RawRow(i);
    } else {
      for (int c = 0; c < table->num_columns(); ++c) {
        if (c) out += ',';
        out += c == value_col ? std::string_view(text[i]) : table->Field(i, c);
      }
    }
    out += faulty[i] ? ",1\n" : ",0\n";
    if (faulty[i]) lines.push_back(table->LineNumber(i));
  }
  sim->csv = std::move(out);
  std::sort(chosen.begin(), chosen.end());
  sim->truth["injected_faults"] = {{"kind", f.kind},          {"size", f.size},
                                   {"size_unit", "noise sd"}, {"role", role},
                                   {"devices", chosen},       {"lines", lines}};
  if (f.kind == "nlos") sim->truth["injected_faults"]["fraction"] = f.fraction;
  return Status::Ok();
}

}  // namespace macrocal
