#include "calibration/auto_program.h"

#include <Eigen/Dense>
#include <cmath>
#include <numeric>

#include "macrocal/number_format.h"

namespace macrocal::calibration_internal {
namespace {

// A device-local direction whose curvature in the data terms is below this
// share of the device's largest is reported as one the data do not see.
constexpr double kInvisible = 1e-3;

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

std::map<std::string, int64_t> InvisibleDirections(
    const std::vector<ParameterSpec>& specs, const Unknowns& unknowns,
    int32_t num_devices, const solver_internal::SparseLinearRows& a) {
  const int slots = static_cast<int>(specs.size());
  const int32_t n = unknowns.count;
  std::map<std::string, int64_t> invisible;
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
  return invisible;
}

}  // namespace macrocal::calibration_internal
