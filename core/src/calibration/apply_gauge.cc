#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calibration/stage_solver.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal::calibration_internal {

Status StageSolver::ApplyGauge(std::vector<ComponentGauge>* gauge) {
  const int32_t n = mapping_.num_unknowns();
  const std::vector<GaugeDirection> declared = model_.declared_gauge();
  // A shared unknown joins its devices into one component only if a declared
  // direction moves it: a shared slot no direction touches (a network-wide
  // constant) leaves each piece of the network its own gauge.
  std::vector<uint8_t> slot_in_gauge(num_slots_, 0);
  for (const GaugeDirection& g : declared) {
    for (int s = 0; s < num_slots_; ++s)
      slot_in_gauge[s] |= g.coefficients[s] != 0.0;
  }
  std::vector<std::pair<int32_t, int32_t>> extra;
  for (int32_t u = 0; u < n; ++u) {
    if (mapping_.owner(u) >= 0) continue;
    bool moved = false;
    for (const int64_t* k = mapping_.members_begin(u);
         k != mapping_.members_end(u); ++k) {
      moved |= slot_in_gauge[*k % num_slots_] != 0;
    }
    if (!moved) continue;
    const int32_t first =
        static_cast<int32_t>(*mapping_.members_begin(u) / num_slots_);
    for (const int64_t* k = mapping_.members_begin(u);
         k != mapping_.members_end(u); ++k) {
      const int32_t d = static_cast<int32_t>(*k / num_slots_);
      if (d != first) extra.emplace_back(first, d);
    }
  }
  std::sort(extra.begin(), extra.end());
  extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
  const ObservationGraph graph(obs_, row_used_, extra);
  const auto components = graph.Components();
  component_first_device_.clear();
  for (const auto& devices : components) {
    component_first_device_.push_back(devices.front());
  }

  // Holds per device, to correct directions through held parameters.
  std::vector<std::vector<const Hold*>> holds_of(num_devices_ + 1);
  for (const Hold& h : holds_) {
    const int32_t owner = mapping_.owner(h.unknown);
    holds_of[owner >= 0 ? owner : num_devices_].push_back(&h);
  }

  std::vector<double> coefficient(n, 0.0);
  std::vector<uint8_t> seen(n, 0);
  std::vector<int32_t> position(n, -1);
  component_directions_.assign(components.size(), {});
  component_conditions_.assign(components.size(), {});
  component_unknowns_.assign(components.size(), {});
  std::vector<SparseVector> all_directions;  // scaled, for the numeric check
  std::vector<int32_t> direction_component;

  for (size_t c = 0; c < components.size(); ++c) {
    const auto& devices = components[c];
    std::vector<int32_t> unknowns;
    for (int32_t d : devices) {
      for (int s = 0; s < num_slots_; ++s) {
        const int32_t u = mapping_.unknown(d, s);
        if (u >= 0 && !seen[u]) {
          seen[u] = 1;
          unknowns.push_back(u);
        }
      }
    }
    bool has_shared = false;
    for (int32_t u : unknowns) has_shared |= mapping_.owner(u) < 0;
    std::vector<SparseVector> directions;           // scaled coordinates
    std::vector<SparseVector> conditions;           // declared, x coordinates
    std::vector<SparseVector> declared_directions;  // scaled, for the check
    std::vector<std::string> names;
    std::vector<std::string> determined;
    for (const GaugeDirection& g : declared) {
      if (g.scale) continue;  // pinned below, at the reference device
      bool valid = true;
      bool by_hold = false;
      std::vector<int32_t> touched;
      for (int32_t d : devices) {
        for (int s = 0; s < num_slots_ && valid; ++s) {
          const int32_t u = mapping_.unknown(d, s);
          const double gs = g.coefficients[s];
          if (u < 0) {
            valid = gs == 0.0;
            by_hold = !valid && !user_.held.empty() &&
                      user_.held[static_cast<size_t>(d) * num_slots_ + s];
            continue;
          }
          if (seen[u] == 1) {
            seen[u] = 2;
            coefficient[u] = gs;
            touched.push_back(u);
          } else if (coefficient[u] != gs) {
            valid = false;
          }
        }
        if (!valid) break;
      }
      SparseVector v, condition;
      bool by_prior = false;
      for (int32_t u : touched) {
        if (valid && coefficient[u] != 0.0 &&
            removal_[u] != Removal::kUnidentified) {
          v.emplace_back(u, coefficient[u] * norm_[u]);
          by_prior |= has_prior_[u] != 0;
          if (removal_[u] != Removal::kHeld) {
            condition.emplace_back(u, coefficient[u]);
          }
        }
        coefficient[u] = 0.0;
        seen[u] = 1;
      }
      if (by_hold) {
        determined.push_back("[" + g.description +
                             "] fixed by held parameters");
      }
      if (valid && by_prior) {
        determined.push_back("[" + g.description + "] fixed by priors");
        continue;
      }
      if (!valid || v.empty()) continue;
      // The declaration itself is what the check below verifies (the
      // corrections for held parameters use null directions that are only
      // null to the rank tolerance).
      declared_directions.push_back(v);
      double original2 = 0;
      for (const auto& [u, x] : v) original2 += x * x;
      // Correct for held parameters: move along their null directions so
      // the held coordinate stays put.
      IndexedVector iv(std::move(v), &position);
      std::vector<const Hold*> relevant;
      for (int32_t d : devices) {
        for (const Hold* h : holds_of[d]) relevant.push_back(h);
      }
      if (has_shared) {
        for (const Hold* h : holds_of[num_devices_]) relevant.push_back(h);
      }
      for (const Hold* h : relevant) {
        const double vp = iv.Get(h->unknown);
        if (vp == 0.0) continue;
        double zp = 0;
        for (const auto& [u, z] : h->null_direction) {
          if (u == h->unknown) zp = z;
        }
        iv.AddScaled(-vp / zp, h->null_direction);
        iv.Set(h->unknown, 0.0);
      }
      // Keep only directions independent of those already taken.
      for (const SparseVector& prev : directions) {
        double pp = 0;
        for (const auto& [u, x] : prev) pp += x * x;
        iv.AddScaled(-iv.Dot(prev) / pp, prev);
      }
      v = iv.entries();
      // What is left of it after the corrections, relative to its size: the
      // columns' scale (the data's units) must not matter.
      double norm2 = 0;
      for (const auto& [u, x] : v) norm2 += x * x;
      if (!(norm2 >= 1e-20 * original2)) continue;
      std::sort(v.begin(), v.end());
      directions.push_back(v);
      conditions.push_back(std::move(condition));
      names.push_back(g.description);
    }
    for (int32_t u : unknowns) seen[u] = 0;
    component_unknowns_[c] = unknowns;
    // [scale-gauge] The declared scale directions that are a gauge here:
    // like the linear ones, not if a slot they move is fixed (a hold) or
    // has a prior, which then fixes the scale.
    std::vector<const GaugeDirection*> scales;
    for (const GaugeDirection& g : declared) {
      if (!g.scale) continue;
      bool moves = false, valid = true, by_hold = false, by_prior = false;
      for (int32_t d : devices) {
        for (int s = 0; s < num_slots_; ++s) {
          if (g.coefficients[s] == 0.0) continue;
          moves = true;
          const int32_t u = mapping_.unknown(d, s);
          if (u < 0) {
            valid = false;
            by_hold |= !user_.held.empty() &&
                       user_.held[static_cast<size_t>(d) * num_slots_ + s];
          } else {
            by_prior |= has_prior_[u] != 0;
          }
        }
      }
      if (!moves) continue;
      if (by_hold) {
        determined.push_back("[" + g.description +
                             "] fixed by held parameters");
      } else if (valid && by_prior) {
        determined.push_back("[" + g.description + "] fixed by priors");
      }
      if (valid && !by_prior) scales.push_back(&g);
    }
    for (SparseVector& v : declared_directions) {
      all_directions.push_back(std::move(v));
      direction_component.push_back(static_cast<int32_t>(c));
    }
    const bool has_scale = !scales.empty();
    if (directions.empty() && !has_scale) {
      const bool informative = std::any_of(
          unknowns.begin(), unknowns.end(),
          [&](int32_t u) { return removal_[u] != Removal::kUnidentified; });
      if (!informative) continue;
      ComponentGauge cg;
      cg.component = static_cast<int32_t>(c);
      cg.num_devices = static_cast<int32_t>(devices.size());
      cg.determined = std::move(determined);
      gauge->push_back(std::move(cg));
      continue;
    }

    // Reference device: the given one if it is in this component, otherwise
    // the device with the most observations and no held parameter.
    int32_t reference = -1;
    const int32_t wanted =
        options_.reference.empty() ? -1 : obs_.devices.Find(options_.reference);
    for (int32_t d : devices) {
      if (d == wanted) reference = d;
    }
    if (reference < 0) {
      int64_t best = -1;
      for (int32_t d : devices) {
        bool clean = true;
        for (int s = 0; s < num_slots_; ++s) {
          const int32_t u = mapping_.unknown(d, s);
          if (u >= 0 && mapping_.owner(u) == d &&
              removal_[u] != Removal::kNone) {
            clean = false;
          }
        }
        const int64_t deg = graph.degree(d, 0) + graph.degree(d, 1);
        // Ties go to the smallest id (independent of the row order).
        if (clean && (deg > best ||
                      (deg == best && reference >= 0 &&
                       obs_.devices.name(d) < obs_.devices.name(reference)))) {
          best = deg;
          reference = d;
        }
      }
      if (reference < 0) reference = devices.front();
    }

    ComponentGauge cg;
    cg.component = static_cast<int32_t>(c);
    cg.num_devices = static_cast<int32_t>(devices.size());
    cg.reference = obs_.devices.name(reference);
    cg.directions = names;
    cg.determined = std::move(determined);

    // Pin one unknown per direction, preferring the reference device's,
    // eliminating each pinned coordinate from the remaining directions.
    std::vector<SparseVector> work = directions;
    for (size_t i = 0; i < work.size(); ++i) {
      int32_t pick = -1;
      double best = 0;
      double total = 0;
      for (const auto& [u, x] : work[i]) total = std::max(total, std::abs(x));
      // First choice: the reference device's first-declared parameter that
      // the direction moves (the paper's convention: B_T = 0, G_T = ½ of
      // the reference transmitter). Fallback: the largest coefficient.
      int best_slot = num_slots_;
      for (const auto& [u, x] : work[i]) {
        if (removal_[u] != Removal::kNone || std::abs(x) <= 1e-6 * total)
          continue;
        for (const int64_t* k = mapping_.members_begin(u);
             k != mapping_.members_end(u); ++k) {
          const int slot = static_cast<int>(*k % num_slots_);
          if (*k / num_slots_ == reference && slot < best_slot) {
            best_slot = slot;
            pick = u;
          }
        }
      }
      for (const auto& [u, x] : work[i]) {
        if (pick >= 0) break;
        if (removal_[u] != Removal::kNone) continue;
        if (std::abs(x) > best && std::abs(x) > 1e-8 * total) {
          best = std::abs(x);
        }
      }
      if (pick < 0) {
        for (const auto& [u, x] : work[i]) {
          if (removal_[u] == Removal::kNone && std::abs(x) == best &&
              best > 0) {
            pick = u;
            break;
          }
        }
      }
      if (pick < 0) continue;
      removal_[pick] = Removal::kPinned;
      cg.pinned.push_back(UnknownName(pick) + " = " +
                          FormatSignificant(CurrentValue(pick), 6));
      double xp = 0;
      for (const auto& [u, x] : work[i]) {
        if (u == pick) xp = x;
      }
      for (size_t j = i + 1; j < work.size(); ++j) {
        IndexedVector wj(std::move(work[j]), &position);
        const double yp = wj.Get(pick);
        if (yp != 0.0) wj.AddScaled(-yp / xp, work[i]);
        work[j] = wj.entries();
      }
    }
    // [scale-gauge] Scale directions: always pin the reference device's
    // first slot the direction moves, at its current value (model.h). The
    // model's map under sum-to-zero moves any parameter of the component,
    // so it is not applied where the user holds a value or gives a prior.
    bool user_fixed = false;
    for (int32_t d : devices) {
      for (int s = 0; s < num_slots_; ++s) {
        const int32_t u = mapping_.unknown(d, s);
        user_fixed |= u < 0 && !user_.held.empty() &&
                      user_.held[static_cast<size_t>(d) * num_slots_ + s];
        user_fixed |= u >= 0 && has_prior_[u] != 0;
      }
    }
    for (const GaugeDirection* g : scales) {
      for (int s = 0; s < num_slots_; ++s) {
        if (g->coefficients[s] == 0.0) continue;
        const int32_t u = mapping_.unknown(reference, s);
        if (u < 0 || removal_[u] != Removal::kNone) continue;
        removal_[u] = Removal::kPinned;
        cg.directions.push_back(g->description);
        cg.pinned.push_back(UnknownName(u) + " = " +
                            FormatSignificant(CurrentValue(u), 6));
        ScalePin pin{devices, u, static_cast<int32_t>(c), !user_fixed, {}};
        for (int32_t d : devices) {
          for (const Hold* h : holds_of[d])
            pin.holds.push_back(h - holds_.data());
        }
        if (has_shared) {
          for (const Hold* h : holds_of[num_devices_]) {
            pin.holds.push_back(h - holds_.data());
          }
        }
        std::sort(pin.holds.begin(), pin.holds.end());
        scale_pins_.push_back(std::move(pin));
        break;
      }
    }
    // V and B for the sum-to-zero shift (see their declaration).
    for (size_t i = 0; i < directions.size(); ++i) {
      double y2 = 0, w2 = 0;
      for (const auto& [u, y] : directions[i]) y2 += y * y;
      for (const auto& [u, w] : conditions[i]) {
        w2 += (w / norm_[u]) * (w / norm_[u]);
      }
      const double y_norm = std::sqrt(y2), w_norm = std::sqrt(w2);
      SparseVector x, b;
      for (const auto& [u, y] : directions[i]) {
        x.emplace_back(u, (y / norm_[u]) / y_norm);
      }
      if (w_norm > 0) {
        for (const auto& [u, w] : conditions[i]) b.emplace_back(u, w / w_norm);
      }
      component_directions_[c].push_back(std::move(x));
      component_conditions_[c].push_back(std::move(b));
    }
    gauge->push_back(std::move(cg));
  }
  // Several groups, each with a gauge of its own: their parameters are not
  // on a common reference.
  std::vector<int32_t> gauged_sizes;
  for (const ComponentGauge& g : *gauge) {
    if (!g.directions.empty()) gauged_sizes.push_back(g.num_devices);
  }
  if (gauged_sizes.size() > 1) {
    std::string sizes;
    for (size_t c = 0; c < gauged_sizes.size() && c < 6; ++c) {
      sizes += (c ? ", " : "") + std::to_string(gauged_sizes[c]);
    }
    if (gauged_sizes.size() > 6) sizes += ", ...";
    notes_.push_back(
        "the observations form " + std::to_string(gauged_sizes.size()) +
        " separate groups of devices (sizes " + sizes +
        ") that share no observation: each group has its own gauge, so "
        "parameters of different groups are relative to different "
        "references and must not be compared; observations between devices "
        "of different groups (or an anchored device in each) would join them");
  }

  // Check the declarations: moving along a direction must not change any
  // prediction. Directions of different components have disjoint supports
  // and every row lies in one component, so one pass over the rows checks
  // the i-th direction of every component at once.
  if (!all_directions.empty()) {
    const int width = system_.width;
    size_t max_per_component = 0;
    std::vector<size_t> first_of(components.size() + 1, 0);
    for (int32_t c : direction_component) ++first_of[c + 1];
    for (size_t c = 0; c < components.size(); ++c) {
      max_per_component = std::max(max_per_component, first_of[c + 1]);
      first_of[c + 1] += first_of[c];
    }
    std::vector<int32_t> component_of(n, -1);
    for (size_t i = 0; i < all_directions.size(); ++i) {
      for (const auto& [u, y] : all_directions[i]) {
        component_of[u] = direction_component[i];
      }
    }
    std::vector<double> change2(all_directions.size(), 0.0);
    std::vector<double> dense(n, 0.0);
    for (size_t index = 0; index < max_per_component; ++index) {
      for (size_t c = 0; c < components.size(); ++c) {
        if (first_of[c] + index >= first_of[c + 1]) continue;
        for (const auto& [u, y] : all_directions[first_of[c] + index]) {
          dense[u] = y / norm_[u];
        }
      }
      for (int64_t r = 0; r < system_.num_rows; ++r) {
        double change = 0;
        int32_t component = -1;
        for (int k = 0; k < width; ++k) {
          const int32_t u = system_.column[r * width + k];
          if (u < 0) continue;
          change += system_.value[r * width + k] * dense[u];
          if (component_of[u] >= 0) component = component_of[u];
        }
        if (component < 0 ||
            first_of[component] + index >= first_of[component + 1]) {
          continue;
        }
        const double w = system_.weight.empty() ? 1.0 : system_.weight[r];
        change2[first_of[component] + index] += w * change * change;
      }
      std::fill(dense.begin(), dense.end(), 0.0);
    }
    for (size_t i = 0; i < all_directions.size(); ++i) {
      double size2 = 0;
      for (const auto& [u, y] : all_directions[i]) size2 += y * y;
      if (std::sqrt(change2[i]) > kGaugeCheckTolerance * std::sqrt(size2)) {
        return Status(StatusCode::kNumerical,
                      "model '" + model_.name() +
                          "' declares a gauge direction that changes its "
                          "predictions (relative change " +
                          FormatSignificant(std::sqrt(change2[i] / size2), 6) +
                          "); this is a bug in the model plugin");
      }
    }
  }
  return Status::Ok();
}

}  // namespace macrocal::calibration_internal
