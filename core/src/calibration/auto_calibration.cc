#include "calibration/auto_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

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
// A device-local direction whose curvature in the data terms is below this
// share of the device's largest is reported as one the data do not see.
constexpr double kInvisible = 1e-3;

// A linear form Σ x_u · coefficient + constant over the program's unknowns.
struct Form {
  std::vector<std::pair<int32_t, double>> terms;
  double constant = 0;

  void Add(const Form& other, double factor) {
    for (const auto& [u, c] : other.terms) terms.emplace_back(u, factor * c);
    constant += factor * other.constant;
  }
  // Merges repeated unknowns and drops zero coefficients.
  void Normalise() {
    std::sort(terms.begin(), terms.end());
    size_t out = 0;
    for (size_t i = 0; i < terms.size();) {
      double c = 0;
      const int32_t u = terms[i].first;
      for (; i < terms.size() && terms[i].first == u; ++i) c += terms[i].second;
      if (c != 0) terms[out++] = {u, c};
    }
    terms.resize(out);
  }
};

// Unknowns of the program: one per free (device, slot) key, with the
// model's tied and shared slots joined; −1 for keys held at their value.
struct Unknowns {
  std::vector<int32_t> of_key;
  int32_t count = 0;
};

Unknowns MapUnknowns(const Model& model, const UserConstraints& user,
                     int32_t num_devices) {
  const int slots = static_cast<int>(model.parameters().size());
  const ParameterConstraints pc = model.constraints();
  std::vector<int> tie(slots);
  std::iota(tie.begin(), tie.end(), 0);
  for (const auto& group : pc.tied_slots) {
    for (int s : group) tie[s] = group[0];
  }
  std::vector<uint8_t> fixed(slots, 0), shared(slots, 0);
  for (int s : pc.fixed_slots) fixed[s] = 1;
  for (int s : pc.shared_slots) shared[tie[s]] = 1;
  Unknowns u;
  u.of_key.assign(static_cast<size_t>(num_devices) * slots, -1);
  std::vector<int32_t> shared_unknown(slots, -1);
  for (int32_t d = 0; d < num_devices; ++d) {
    const size_t base = static_cast<size_t>(d) * slots;
    // A tied group with a held or fixed member is held as a whole.
    std::vector<uint8_t> held(slots, 0);
    for (int s = 0; s < slots; ++s) {
      if (fixed[s] || (!user.held.empty() && user.held[base + s])) {
        held[tie[s]] = 1;
      }
    }
    for (int s = 0; s < slots; ++s) {
      const int r = tie[s];
      if (held[r]) continue;
      if (shared[r]) {
        if (shared_unknown[r] < 0) shared_unknown[r] = u.count++;
        u.of_key[base + s] = shared_unknown[r];
      } else if (r == s) {
        u.of_key[base + s] = u.count++;
      }
    }
    for (int s = 0; s < slots; ++s) {
      if (tie[s] != s && !held[tie[s]] && !shared[tie[s]]) {
        u.of_key[base + s] = u.of_key[base + tie[s]];
      }
    }
  }
  return u;
}

// "tx_bias + rx_bias", "tx_gain − 0.98·rx_gain": a direction over the
// slots of one device, its largest coefficient scaled to 1.
std::string DescribeDirection(const std::vector<ParameterSpec>& specs,
                              const std::vector<int>& slots,
                              const Eigen::VectorXd& v) {
  const double largest = v.cwiseAbs().maxCoeff();
  std::string out;
  double sign = 0;
  for (int i = 0; i < v.size() && sign == 0; ++i) {
    if (std::abs(v[i]) > 0.05 * largest) sign = v[i] > 0 ? 1 : -1;
  }
  for (int i = 0; i < v.size(); ++i) {
    const double c = sign * v[i] / largest;
    if (std::abs(c) < 0.05) continue;
    const double rounded = std::round(std::abs(c) * 100) / 100;
    out += out.empty() ? (c < 0 ? "−" : "") : (c < 0 ? " − " : " + ");
    if (rounded != 1) out += FormatSignificant(rounded, 2) + "·";
    out += specs[slots[i]].name;
  }
  return out;
}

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

  // Directed pairs: the weighted mean of their rows' forms.
  std::unordered_map<uint64_t, int32_t> pair_index;
  std::vector<std::pair<int32_t, int32_t>> pair_devices;
  std::vector<Form> pair_form;
  std::vector<double> pair_weight;
  std::vector<int32_t> row_pair(obs.size());
  Form f;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const uint64_t key = (static_cast<uint64_t>(obs.source[i]) << 32) |
                         static_cast<uint32_t>(obs.target[i]);
    auto [it, inserted] =
        pair_index.emplace(key, static_cast<int32_t>(pair_form.size()));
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
    const auto it = pair_index.find((static_cast<uint64_t>(b) << 32) |
                                    static_cast<uint32_t>(a));
    return it == pair_index.end() ? -1 : it->second;
  };
  for (size_t p = 0; p < pair_form.size(); ++p) {
    Form& pf = pair_form[p];
    for (auto& t : pf.terms) t.second /= pair_weight[p];
    pf.constant /= pair_weight[p];
    pf.Normalise();
  }

  // The objective: known distances row by row, or the consistency of the
  // two directions of every pair seen both ways.
  QuadraticProgram program;
  program.num_columns = n;
  int64_t symmetric_pairs = 0;
  if (truth) {
    for (int64_t i = 0; i < obs.size(); ++i) {
      row_form(i, &f);
      f.Normalise();
      program.objective.Add(f.terms, rows.target[i] - f.constant,
                            obs.weight_of(i));
    }
  } else {
    for (size_t p = 0; p < pair_form.size(); ++p) {
      const int32_t q = reverse_of(static_cast<int32_t>(p));
      if (q < 0 || pair_devices[p].first > pair_devices[p].second) continue;
      Form diff = pair_form[p];
      diff.Add(pair_form[q], -1);
      diff.Normalise();
      program.objective.Add(diff.terms, -diff.constant);
      ++symmetric_pairs;
    }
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
      } else if (!truth && specs[s].auto_pull_sigma > 0) {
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

  // Without any known distance, nothing sees the network's scale:
  // multiplying every parameter by λ multiplies every consistency term by
  // λ², so the pulls alone would let the gains collapse toward 0 (every
  // distance then equal). The mean over the devices of each parameter the
  // model marks (ParameterSpec::auto_mean_at_default) is held at its
  // default instead: on average the devices are as uncalibrated ones read.
  // A --prior on the parameter replaces this.
  std::vector<std::string> held_means;
  if (!truth) {
    const ParameterConstraints pc = model.constraints();
    std::vector<uint8_t> representative(slots, 1);
    for (const auto& group : pc.tied_slots) {
      for (size_t g = 1; g < group.size(); ++g) representative[group[g]] = 0;
    }
    std::vector<uint8_t> user_prior(slots, 0);
    if (!user.prior_mean.empty()) {
      for (int32_t d = 0; d < num_devices; ++d) {
        for (int s = 0; s < slots; ++s) {
          user_prior[s] |=
              !std::isnan(user.prior_mean[static_cast<size_t>(d) * slots + s]);
        }
      }
    }
    for (int s = 0; s < slots; ++s) {
      if (!representative[s] || user_prior[s] ||
          !specs[s].auto_mean_at_default) {
        continue;
      }
      Form mean;
      for (int32_t d = 0; d < num_devices; ++d) {
        const int32_t u = unknowns.of_key[static_cast<size_t>(d) * slots + s];
        if (u >= 0) {
          mean.terms.emplace_back(u, 1.0);
        } else {
          mean.constant += values.value(d, s);
        }
      }
      mean.Normalise();
      if (mean.terms.empty()) continue;
      program.equalities.Add(
          mean.terms, num_devices * specs[s].default_value - mean.constant);
      held_means.push_back(specs[s].name + " = " +
                           FormatShortest(specs[s].default_value));
    }
  }

  // The triangle inequality on the calibrated distances of unknown pairs.
  std::map<std::pair<int32_t, int32_t>, Form> distance;
  std::vector<std::pair<int32_t, int32_t>> edges;
  if (!truth) {
    for (size_t p = 0; p < pair_form.size(); ++p) {
      auto [x, y] = pair_devices[p];
      const int32_t q = reverse_of(static_cast<int32_t>(p));
      if (q >= 0 && x > y) continue;
      Form dist = pair_form[p];
      if (q >= 0) {
        dist.Add(pair_form[q], 1);
        for (auto& t : dist.terms) t.second /= 2;
        dist.constant /= 2;
        dist.Normalise();
      }
      if (x > y) std::swap(x, y);
      distance[{x, y}] = std::move(dist);
      edges.emplace_back(x, y);
    }
  }
  const std::vector<std::array<int32_t, 3>> triangles =
      Triangles(num_devices, edges);
  if (static_cast<int64_t>(triangles.size()) * 3 > kMaxConstraints) {
    return InvalidArgument(
        "method 'auto': the " + std::to_string(triangles.size()) +
        " triangles of observed pairs make " +
        std::to_string(triangles.size() * 3) +
        " triangle constraints, more than one quadratic program here takes (" +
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
      program.constraints.Add(c.terms, -c.constant);
    }
  }

  Result<solver_internal::QuadraticProgramSolution> solved =
      solver_internal::SolveQuadraticProgram(program, 1e-10, 3000);
  if (!solved.ok()) return solved.status();

  // Values; devices no data term touches keep their defaults, unidentified.
  std::vector<uint8_t> seen(n, 0);
  for (int32_t u = 0; u < n; ++u) seen[u] = curvature[u] > 0;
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
      if (any && all_unseen) {
        values.set_status(d, s, ParameterStatus::kUnidentified);
      } else {
        values.value(d, s) = solved->x[u];
        values.set_status(d, s, ParameterStatus::kEstimated);
      }
    }
  }

  // What the data terms cannot see, device by device: the null space of the
  // device's own block of the data curvature (a direction on one device's
  // parameters changes no data term iff its curvature there is zero).
  std::map<std::string, int64_t> invisible;
  if (!truth) {
    std::vector<int32_t> device_of(n, -1);
    std::vector<int> position(n, -1);
    std::vector<std::vector<int>> device_slots(num_devices);
    for (int32_t d = 0; d < num_devices; ++d) {
      for (int s = 0; s < slots; ++s) {
        const int32_t u = unknowns.of_key[static_cast<size_t>(d) * slots + s];
        if (u < 0 || device_of[u] >= 0) continue;
        device_of[u] = d;  // a shared unknown belongs to its first device
        position[u] = static_cast<int>(device_slots[d].size());
        device_slots[d].push_back(s);
      }
    }
    std::vector<Eigen::MatrixXd> block(num_devices);
    for (int32_t d = 0; d < num_devices; ++d) {
      const int m = static_cast<int>(device_slots[d].size());
      block[d] = Eigen::MatrixXd::Zero(m, m);
    }
    for (int64_t r = 0; r < a.size(); ++r) {
      const double w = a.weight.empty() ? 1.0 : a.weight[r];
      for (int64_t e = a.start[r]; e < a.start[r + 1]; ++e) {
        for (int64_t g = a.start[r]; g < a.start[r + 1]; ++g) {
          const int32_t u = a.column[e], v = a.column[g];
          if (device_of[u] != device_of[v] || device_of[u] < 0) continue;
          block[device_of[u]](position[u], position[v]) +=
              w * a.value[e] * a.value[g];
        }
      }
    }
    for (int32_t d = 0; d < num_devices; ++d) {
      const Eigen::MatrixXd& h = block[d];
      if (h.size() == 0 || h.diagonal().maxCoeff() <= 0) continue;
      // Unit-free: scaled to unit diagonal where the diagonal is nonzero.
      Eigen::VectorXd scale = h.diagonal().cwiseSqrt();
      for (int i = 0; i < scale.size(); ++i) {
        if (scale[i] <= 0) scale[i] = 1;
      }
      const Eigen::MatrixXd hs = scale.cwiseInverse().asDiagonal() * h *
                                 scale.cwiseInverse().asDiagonal();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(hs);
      const double top = eig.eigenvalues().maxCoeff();
      for (int i = 0; i < eig.eigenvalues().size(); ++i) {
        if (eig.eigenvalues()[i] > kInvisible * top) continue;
        const Eigen::VectorXd v =
            scale.cwiseInverse().asDiagonal() * eig.eigenvectors().col(i);
        ++invisible[DescribeDirection(specs, device_slots[d], v)];
      }
    }
  }

  // Residuals: against the known distances, or each row's calibrated
  // distance against the mean of the other direction's.
  if (truth) {
    FinishResiduals(obs, rows, result);
  } else {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    result->residual.assign(obs.size(), nan);
    result->robust_weight.assign(obs.size(), nan);
    std::vector<double> x = solved->x;
    const auto evaluate = [&](const Form& form) {
      double s = form.constant;
      for (const auto& [u, c] : form.terms) s += c * x[u];
      return s;
    };
    double sum = 0;
    int64_t count = 0;
    for (int64_t i = 0; i < obs.size(); ++i) {
      const int32_t q = reverse_of(row_pair[i]);
      if (q < 0) continue;
      row_form(i, &f);
      const double r = evaluate(f) - evaluate(pair_form[q]);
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
  st.termination = Termination::kConverged;
  result->uncertainty.skipped_because =
      "auto-calibration computes no standard errors (the triangle "
      "constraints make the estimate a constrained optimum)";

  const std::string unit = model.calibrated_unit();
  std::string stage = "auto: ";
  if (truth) {
    stage +=
        "a known distance on every row: the program is the joint "
        "least-squares fit (no pull, no triangle constraint)";
  } else {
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
  if (!truth) {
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
