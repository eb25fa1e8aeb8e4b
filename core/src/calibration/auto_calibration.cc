#include "calibration/auto_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "calibration/auto_program.h"
#include "macrocal/number_format.h"
#include "macrocal/triangles.h"
#include "solver/quadratic_program.h"

namespace macrocal::calibration_internal {
namespace {

using solver_internal::QuadraticProgram;
using solver_internal::SparseLinearRows;

// More constraints than this make the program too large for one Ipopt
// solve on one machine (each has up to 3 × 2 × terms entries).
constexpr int64_t kMaxConstraints = 5'000'000;

}  // namespace

Status CalibrateAuto(const Model& model, const PairObservations& obs,
                     const DesignRows& rows, const UserConstraints& user,
                     CalibrationResult* result) {
  if (model.nonlinear() || !model.metric_predictions()) {
    return InvalidArgument(
        "method 'auto' needs a model whose predictions are distances, linear "
        "in its parameters (symmetric pairs and the triangle inequality "
        "apply to them); model '" +
        model.name() + "' is not one");
  }
  const std::vector<ParameterSpec>& specs = model.parameters();
  const int slots = static_cast<int>(specs.size());
  const int32_t num_devices = obs.devices.size();
  const int width = rows.num_terms();
  const bool truth = !rows.target.empty();
  ParameterValues& values = result->values;
  const Unknowns unknowns = MapUnknowns(model, user, num_devices);
  const int32_t n = unknowns.count;
  if (n == 0) return InvalidArgument("method 'auto': every parameter is held");

  // The calibrated distance of row i as a form over the unknowns.
  const auto row_form = [&](int64_t i, Form* f) {
    f->terms.clear();
    f->constant = rows.offset[i];
    for (int k = 0; k < width; ++k) {
      const Term& term = rows.terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      const size_t key = static_cast<size_t>(d) * slots + term.slot;
      const double c = rows.coefficients[i * width + k];
      if (unknowns.of_key[key] >= 0) {
        f->terms.emplace_back(unknowns.of_key[key], c);
      } else {
        f->constant += c * values.value(d, term.slot);
      }
    }
  };

  // Rows with a known distance, and the known distance of each pair (the
  // weighted mean of its known rows, either direction).
  std::vector<uint8_t> known(obs.size(), 0);
  int64_t known_rows = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    known[i] = truth && !std::isnan(rows.target[i]);
    known_rows += known[i];
  }
  const bool all_known = known_rows == obs.size();
  const bool any_known = known_rows > 0;
  const auto pair_key = [](int32_t a, int32_t b) {
    return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b);
  };
  std::unordered_map<uint64_t, std::pair<double, double>> known_sum;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!known[i]) continue;
    const int32_t a = std::min(obs.source[i], obs.target[i]);
    const int32_t b = std::max(obs.source[i], obs.target[i]);
    auto& [sum, weight] = known_sum[pair_key(a, b)];
    sum += obs.weight_of(i) * rows.target[i];
    weight += obs.weight_of(i);
  }
  // NaN when the pair {a, b} has no known distance.
  const auto known_distance = [&](int32_t a, int32_t b) {
    const auto it = known_sum.find(pair_key(std::min(a, b), std::max(a, b)));
    return it == known_sum.end() ? std::numeric_limits<double>::quiet_NaN()
                                 : it->second.first / it->second.second;
  };

  // Directed pairs: the weighted mean of the forms of their rows without a
  // known distance.
  std::unordered_map<uint64_t, int32_t> pair_index;
  std::vector<std::pair<int32_t, int32_t>> pair_devices;
  std::vector<Form> pair_form;
  std::vector<double> pair_weight;
  std::vector<int32_t> row_pair(obs.size(), -1);
  Form f;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (known[i]) continue;
    auto [it, inserted] =
        pair_index.emplace(pair_key(obs.source[i], obs.target[i]),
                           static_cast<int32_t>(pair_form.size()));
    if (inserted) {
      pair_devices.emplace_back(obs.source[i], obs.target[i]);
      pair_form.emplace_back();
      pair_weight.push_back(0);
    }
    const int32_t p = it->second;
    row_pair[i] = p;
    row_form(i, &f);
    pair_form[p].Add(f, obs.weight_of(i));
    pair_weight[p] += obs.weight_of(i);
  }
  const auto reverse_of = [&](int32_t p) {
    const auto [a, b] = pair_devices[p];
    const auto it = pair_index.find(pair_key(b, a));
    return it == pair_index.end() ? -1 : it->second;
  };
  for (size_t p = 0; p < pair_form.size(); ++p) {
    Form& pf = pair_form[p];
    for (auto& t : pf.terms) t.second /= pair_weight[p];
    pf.constant /= pair_weight[p];
    pf.Normalise();
  }

  // The objective: each known distance row by row; each direction without
  // one against its pair's known distance (the known distance replaces the
  // estimate, §9), or else against the other direction.
  QuadraticProgram program;
  program.num_columns = n;
  int64_t symmetric_pairs = 0, against_known = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!known[i]) continue;
    row_form(i, &f);
    f.Normalise();
    program.objective.Add(f.terms, rows.target[i] - f.constant,
                          obs.weight_of(i));
  }
  for (size_t p = 0; p < pair_form.size(); ++p) {
    const auto [a, b] = pair_devices[p];
    const double k = known_distance(a, b);
    if (!std::isnan(k)) {
      program.objective.Add(pair_form[p].terms, k - pair_form[p].constant);
      ++against_known;
      continue;
    }
    const int32_t q = reverse_of(static_cast<int32_t>(p));
    if (q < 0 || a > b) continue;
    Form diff = pair_form[p];
    diff.Add(pair_form[q], -1);
    diff.Normalise();
    program.objective.Add(diff.terms, -diff.constant);
    ++symmetric_pairs;
  }

  // Devices with a row without a known distance get the model's pulls.
  std::vector<uint8_t> pulled(num_devices, 0);
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (known[i]) continue;
    pulled[obs.source[i]] = pulled[obs.target[i]] = 1;
  }

  // Pulls toward the defaults (or the user's priors), and the data terms'
  // curvature per unknown.
  std::vector<double> curvature(n, 0.0);
  const SparseLinearRows& a = program.objective;
  for (int64_t r = 0; r < a.size(); ++r) {
    const double w = a.weight.empty() ? 1.0 : a.weight[r];
    for (int64_t e = a.start[r]; e < a.start[r + 1]; ++e) {
      curvature[a.column[e]] += w * a.value[e] * a.value[e];
    }
  }
  program.pull_weight.assign(n, 0.0);
  program.pull_mean.assign(n, 0.0);
  program.start.assign(n, 0.0);
  std::vector<double> pulled_sum(n, 0.0), start_sum(n, 0.0);
  std::vector<int> members(n, 0);
  for (int32_t d = 0; d < num_devices; ++d) {
    for (int s = 0; s < slots; ++s) {
      const size_t key = static_cast<size_t>(d) * slots + s;
      const int32_t u = unknowns.of_key[key];
      if (u < 0) continue;
      ++members[u];
      start_sum[u] += values.value(d, s);
      double weight = 0, mean = specs[s].default_value;
      if (!user.prior_mean.empty() && !std::isnan(user.prior_mean[key])) {
        weight = user.prior_weight[key];
        mean = user.prior_mean[key];
      } else if (pulled[d] && specs[s].auto_pull_sigma > 0) {
        weight = 1 / (specs[s].auto_pull_sigma * specs[s].auto_pull_sigma);
      }
      program.pull_weight[u] += weight;
      pulled_sum[u] += weight * mean;
    }
  }
  // Among equally good points (directions no term sees), the one nearest
  // the start: a pull of 1e-12 times each unknown's own curvature (of the
  // mean curvature where it has none), which moves no determined value
  // beyond that share.
  double mean_curvature = 0;
  for (int32_t u = 0; u < n; ++u) {
    mean_curvature += curvature[u] + program.pull_weight[u];
  }
  mean_curvature = std::max(mean_curvature / n, 1e-300);
  for (int32_t u = 0; u < n; ++u) {
    const double own = curvature[u] + program.pull_weight[u];
    const double tiny = 1e-12 * (own > 0 ? own : mean_curvature);
    program.start[u] = start_sum[u] / members[u];
    pulled_sum[u] += tiny * program.start[u];
    program.pull_weight[u] += tiny;
    program.pull_mean[u] = pulled_sum[u] / program.pull_weight[u];
  }

  // Unknowns in no data term are no part of the program: they are held at
  // their start in the constraints below and reported unidentified.
  const auto freeze = [&](Form* form) {
    size_t out = 0;
    for (const auto& t : form->terms) {
      if (curvature[t.first] > 0) {
        form->terms[out++] = t;
      } else {
        form->constant += t.second * program.start[t.first];
      }
    }
    form->terms.resize(out);
  };

  // Without any known distance, nothing sees the network's scale:
  // multiplying every parameter by λ multiplies every consistency term by
  // λ², so the pulls alone would let the gains collapse toward 0 (every
  // distance then equal). The mean over the devices of each parameter the
  // model marks (ParameterSpec::auto_mean_at_default) is held at its
  // default instead: on average the devices are as uncalibrated ones read.
  // A --prior on the parameter replaces this.
  std::vector<std::string> held_means;
  if (!any_known) {
    const ParameterConstraints pc = model.constraints();
    std::vector<uint8_t> representative(slots, 1);
    for (const auto& group : pc.tied_slots) {
      for (size_t g = 1; g < group.size(); ++g) representative[group[g]] = 0;
    }
    std::vector<int> tie(slots);
    std::iota(tie.begin(), tie.end(), 0);
    for (const auto& group : pc.tied_slots) {
      for (int g : group) tie[g] = group[0];
    }
    // A device with a prior on the slot (or a slot tied to it) is left out
    // of the mean: its prior says where its value lies.
    const auto has_prior = [&](int32_t d, int s) {
      if (user.prior_mean.empty()) return false;
      for (int t = 0; t < slots; ++t) {
        if (tie[t] == tie[s] &&
            !std::isnan(user.prior_mean[static_cast<size_t>(d) * slots + t])) {
          return true;
        }
      }
      return false;
    };
    for (int s = 0; s < slots; ++s) {
      if (!representative[s] || !specs[s].auto_mean_at_default) continue;
      Form mean;
      for (int32_t d = 0; d < num_devices; ++d) {
        const int32_t u = unknowns.of_key[static_cast<size_t>(d) * slots + s];
        if (has_prior(d, s) || u < 0 || curvature[u] <= 0) continue;
        mean.terms.emplace_back(u, 1.0);
      }
      mean.Normalise();
      if (mean.terms.empty()) continue;
      // Σ over the devices in it (a shared unknown counts once per device).
      double devices_in_mean = 0;
      for (const auto& t : mean.terms) devices_in_mean += t.second;
      program.equalities.Add(mean.terms,
                             devices_in_mean * specs[s].default_value);
      held_means.push_back(specs[s].name + " = " +
                           FormatShortest(specs[s].default_value));
    }
  }

  // The triangle inequality on the calibrated distances D of the pairs: the
  // known distance, or the mean of the directions without one.
  std::map<std::pair<int32_t, int32_t>, Form> distance;
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (int64_t i = 0; i < obs.size(); ++i) {
    edges.emplace_back(std::min(obs.source[i], obs.target[i]),
                       std::max(obs.source[i], obs.target[i]));
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& [x, y] : edges) {
    Form dist;
    const double k = known_distance(x, y);
    if (!std::isnan(k)) {
      dist.constant = k;
    } else {
      int count = 0;
      for (const uint64_t key : {pair_key(x, y), pair_key(y, x)}) {
        const auto it = pair_index.find(key);
        if (it == pair_index.end()) continue;
        dist.Add(pair_form[it->second], 1);
        ++count;
      }
      for (auto& t : dist.terms) t.second /= count;
      dist.constant /= count;
      dist.Normalise();
      freeze(&dist);
    }
    distance[{x, y}] = std::move(dist);
  }
  const std::vector<std::array<int32_t, 3>> triangles =
      Triangles(num_devices, edges, kMaxConstraints / 3);
  if (static_cast<int64_t>(triangles.size()) * 3 > kMaxConstraints) {
    return InvalidArgument(
        "method 'auto': the observed pairs form more than " +
        std::to_string(kMaxConstraints / 3) +
        " triangles, more triangle constraints than one quadratic program "
        "here takes (" +
        std::to_string(kMaxConstraints) +
        "); calibrate a part of the network, or give known distances");
  }
  for (const auto& [i, j, k] : triangles) {
    const Form* side[3] = {&distance.at({i, j}), &distance.at({j, k}),
                           &distance.at({i, k})};
    for (int longest = 0; longest < 3; ++longest) {
      Form c;
      for (int e = 0; e < 3; ++e) c.Add(*side[e], e == longest ? -1 : 1);
      c.Normalise();
      if (c.terms.empty()) continue;  // three known distances: no unknown
      program.constraints.Add(c.terms, -c.constant);
    }
  }

  Result<solver_internal::QuadraticProgramSolution> solved =
      solver_internal::SolveQuadraticProgram(program, 1e-10, 3000);
  if (!solved.ok()) return solved.status();

  // Values; devices no data term touches keep their defaults, unidentified.
  std::vector<uint8_t> seen(n, 0);
  for (int32_t u = 0; u < n; ++u) seen[u] = curvature[u] > 0;
  int64_t unseen_parameters = 0;  // of devices in some data term
  int64_t unseen_devices = 0;
  std::vector<std::string> unseen_ids;
  for (int32_t d = 0; d < num_devices; ++d) {
    bool any = false, all_unseen = true;
    for (int s = 0; s < slots; ++s) {
      const int32_t u = unknowns.of_key[static_cast<size_t>(d) * slots + s];
      if (u < 0) continue;
      any = true;
      all_unseen &= !seen[u];
    }
    if (any && all_unseen) {
      ++unseen_devices;
      if (unseen_ids.size() < 5) unseen_ids.push_back(obs.devices.name(d));
    }
    for (int s = 0; s < slots; ++s) {
      const int32_t u = unknowns.of_key[static_cast<size_t>(d) * slots + s];
      if (u < 0) continue;
      if (!seen[u]) {
        values.set_status(d, s, ParameterStatus::kUnidentified);
        unseen_parameters += !(any && all_unseen);
      } else {
        values.value(d, s) = solved->x[u];
        values.set_status(d, s, ParameterStatus::kEstimated);
      }
    }
  }

  // What the data terms cannot see, device by device.
  std::map<std::string, int64_t> invisible;
  if (!all_known)
    invisible = InvisibleDirections(specs, unknowns, num_devices, a);

  // Residuals: each row's calibrated distance against its known distance,
  // its pair's, or the mean of the other direction's.
  if (all_known) {
    FinishResiduals(obs, rows, result);
  } else {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    result->residual.assign(obs.size(), nan);
    result->robust_weight.assign(obs.size(), nan);
    const std::vector<double>& x = solved->x;
    const auto evaluate = [&](const Form& form) {
      double s = form.constant;
      for (const auto& [u, c] : form.terms) s += c * x[u];
      return s;
    };
    double sum = 0;
    int64_t count = 0;
    for (int64_t i = 0; i < obs.size(); ++i) {
      double against = nan;
      if (known[i]) {
        against = rows.target[i];
      } else if (const double k = known_distance(obs.source[i], obs.target[i]);
                 !std::isnan(k)) {
        against = k;
      } else if (const int32_t q = reverse_of(row_pair[i]); q >= 0) {
        against = evaluate(pair_form[q]);
      } else {
        continue;
      }
      row_form(i, &f);
      const double r = evaluate(f) - against;
      result->residual[i] = r;
      result->robust_weight[i] = 1;
      sum += r * r;
      ++count;
    }
    result->statistics.rms_residual =
        count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0;
  }

  FitStatistics& st = result->statistics;
  st.observations = obs.size();
  st.unknowns = n;
  st.degrees_of_freedom = std::max<int64_t>(0, a.size() - n);
  st.backend = "Ipopt interior point (MUMPS), " +
               std::to_string(solved->iterations) + " iterations in " +
               std::to_string(solved->rounds) +
               " rounds of constraint generation (" +
               std::to_string(solved->working_set) +
               " constraints in the last working set), " + solved->status;
  st.backend_reason =
      "auto-calibration: a quadratic program with inequality constraints";
  st.termination = solved->status == "optimal" ? Termination::kConverged
                                               : Termination::kIterationLimit;
  if (st.termination != Termination::kConverged) {
    result->notes.push_back("auto: Ipopt stopped at a point that is " +
                            solved->status +
                            "; the values are its last iterate");
  }
  result->uncertainty.skipped_because =
      "auto-calibration computes no standard errors (the triangle "
      "constraints make the estimate a constrained optimum)";

  const std::string unit = model.calibrated_unit();
  std::string stage = "auto: ";
  if (all_known) {
    stage +=
        "a known distance on every row: the program is the joint "
        "least-squares fit (no pull, no triangle constraint)";
  } else {
    if (any_known) {
      stage += std::to_string(known_rows) + " rows with a known distance, " +
               std::to_string(against_known) +
               " directions without one against their pair's, ";
    }
    stage += "consistency of " + std::to_string(symmetric_pairs) +
             " pairs seen both ways, the triangle inequality on " +
             std::to_string(triangles.size()) +
             " triangles of observed pairs (" +
             std::to_string(program.constraints.size()) + " constraints, " +
             std::to_string(solved->active) +
             " active at the optimum), and a pull of every parameter toward "
             "its default";
  }
  result->stages.push_back(stage);
  if (!all_known) {
    std::string pulls;
    for (const ParameterSpec& s : specs) {
      if (s.auto_pull_sigma <= 0) continue;
      pulls += (pulls.empty() ? "" : ", ") + s.name + " toward " +
               FormatShortest(s.default_value) + " with sigma " +
               FormatShortest(s.auto_pull_sigma) +
               (s.unit == "1" ? "" : " " + s.unit);
    }
    if (!held_means.empty()) {
      std::string means;
      for (const std::string& m : held_means) {
        means += (means.empty() ? "" : ", ") + m;
      }
      result->notes.push_back(
          "auto: no distance is known, so the scale of the calibrated "
          "distances is not observable (symmetric pairs and the triangle "
          "inequality are unchanged when all distances are scaled "
          "together): the mean over the devices is held at the default for " +
          means);
    }
    if (!pulls.empty()) {
      result->notes.push_back(
          "auto: the pulls toward the defaults are " + pulls +
          ", against squared differences of distances in " + unit +
          "; a --prior on a parameter replaces its pull");
    }
    for (const auto& [direction, devices] : invisible) {
      result->notes.push_back(
          "auto: the data do not see " + direction + " on " +
          std::to_string(devices) + " of " + std::to_string(num_devices) +
          " devices: there it is set by the pull toward the defaults and "
          "bounded by the triangle inequality, not measured");
    }
    // Only a violation beyond the interior point's own margin.
    double typical = 0;
    for (double v : obs.value) typical += std::abs(v);
    typical = std::max(1.0, typical / static_cast<double>(obs.size()));
    if (solved->worst_violation > 1e-6 * typical) {
      result->notes.push_back(
          "auto: the largest violation of a triangle inequality at the "
          "optimum is " +
          FormatSignificant(solved->worst_violation, 3) + " " + unit);
    }
  }
  if (unseen_parameters > 0) {
    result->notes.push_back(
        "auto: " + std::to_string(unseen_parameters) +
        " parameters of devices in the data are in no data term (a device "
        "seen in one role only, or only in pairs seen one way): they are "
        "unidentified");
  }
  if (unseen_devices > 0) {
    std::string ids;
    for (const std::string& id : unseen_ids)
      ids += (ids.empty() ? "" : ", ") + id;
    result->notes.push_back(
        "auto: " + std::to_string(unseen_devices) +
        " devices are in no pair seen both ways and have no known distance (" +
        ids + (unseen_devices > 5 ? ", ..." : "") +
        "): their parameters are unidentified");
  }
  return Status::Ok();
}

}  // namespace macrocal::calibration_internal
