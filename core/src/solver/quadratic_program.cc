#include "solver/quadratic_program.h"

#include <Eigen/SparseCore>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "macrocal/number_format.h"

namespace macrocal::solver_internal {

void SparseLinearRows::Add(
    const std::vector<std::pair<int32_t, double>>& entries, double b,
    double w) {
  for (const auto& [c, v] : entries) {
    column.push_back(c);
    value.push_back(v);
  }
  start.push_back(static_cast<int64_t>(column.size()));
  rhs.push_back(b);
  if (w != 1.0 && weight.empty()) weight.assign(rhs.size() - 1, 1.0);
  if (!weight.empty()) weight.push_back(w);
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

const char* StatusText(Ipopt::SolverReturn status) {
  switch (status) {
    case Ipopt::SUCCESS:
      return "optimal";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      return "acceptable (not fully converged)";
    case Ipopt::MAXITER_EXCEEDED:
      return "iteration limit reached";
    case Ipopt::LOCAL_INFEASIBILITY:
      return "the constraints cannot all hold";
    case Ipopt::DIVERGING_ITERATES:
      return "diverging iterates (unbounded)";
    case Ipopt::RESTORATION_FAILURE:
      return "restoration phase failed";
    case Ipopt::ERROR_IN_STEP_COMPUTATION:
      return "error in the step computation";
    default:
      return "failed";
  }
}

// The program as Ipopt's TNLP: x free, g(x) = C x with lower bounds only.
class QuadraticNlp : public Ipopt::TNLP {
 public:
  // `inequalities`: the working set of the inequalities (a subset).
  QuadraticNlp(const QuadraticProgram& p, const SparseLinearRows& inequalities,
               const std::vector<double>& start)
      : p_(p), c_(inequalities), start_(start) {
    const int32_t n = p.num_columns;
    const SparseLinearRows& a = p.objective;
    using Triplet = Eigen::Triplet<double, int64_t>;
    std::vector<Triplet> entries;
    entries.reserve(a.column.size());
    for (int64_t r = 0; r < a.size(); ++r) {
      for (int64_t e = a.start[r]; e < a.start[r + 1]; ++e) {
        entries.emplace_back(r, a.column[e], a.value[e]);
      }
    }
    Eigen::SparseMatrix<double, Eigen::ColMajor, int64_t> am(a.size(), n);
    am.setFromTriplets(entries.begin(), entries.end());
    Eigen::SparseMatrix<double, Eigen::ColMajor, int64_t> w(a.size(), a.size());
    w.setIdentity();
    if (!a.weight.empty()) {
      for (int64_t r = 0; r < a.size(); ++r) w.coeffRef(r, r) = a.weight[r];
    }
    Eigen::SparseMatrix<double, Eigen::ColMajor, int64_t> h =
        Eigen::SparseMatrix<double, Eigen::ColMajor, int64_t>(am.transpose() *
                                                              w * am);
    for (int32_t c = 0; c < n; ++c) h.coeffRef(c, c) += p.pull_weight[c];
    h.makeCompressed();
    // Lower triangle, ×2 (the Hessian of Σ w (aᵀx − b)²).
    for (int64_t c = 0; c < h.outerSize(); ++c) {
      for (decltype(h)::InnerIterator it(h, c); it; ++it) {
        if (it.row() < it.col()) continue;
        h_row_.push_back(static_cast<Index>(it.row()));
        h_col_.push_back(static_cast<Index>(it.col()));
        h_value_.push_back(2 * it.value());
      }
    }
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = p_.num_columns;
    m = static_cast<Index>(c_.size() + p_.equalities.size());
    nnz_jac_g =
        static_cast<Index>(c_.column.size() + p_.equalities.column.size());
    nnz_h_lag = static_cast<Index>(h_value_.size());
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index c = 0; c < n; ++c) {
      x_l[c] = -kInfinity;
      x_u[c] = kInfinity;
    }
    const Index inequalities = static_cast<Index>(c_.size());
    for (Index k = 0; k < m; ++k) {
      if (k < inequalities) {
        g_l[k] = c_.rhs[k];
        g_u[k] = kInfinity;
      } else {
        g_l[k] = g_u[k] = p_.equalities.rhs[k - inequalities];
      }
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool /*init_z*/,
                          Number* /*z_l*/, Number* /*z_u*/, Index /*m*/,
                          bool /*init_lambda*/, Number* /*lambda*/) override {
    if (init_x) std::copy(start_.begin(), start_.begin() + n, x);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool /*new_x*/,
              Number& value) override {
    value = Objective(n, x, nullptr);
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool /*new_x*/,
                   Number* grad) override {
    Objective(n, x, grad);
    return true;
  }

  bool eval_g(Index /*n*/, const Number* x, bool /*new_x*/, Index /*m*/,
              Number* g) override {
    Index k = 0;
    for (const SparseLinearRows* c : {&c_, &p_.equalities}) {
      for (int64_t r = 0; r < c->size(); ++r, ++k) {
        double s = 0;
        for (int64_t e = c->start[r]; e < c->start[r + 1]; ++e) {
          s += c->value[e] * x[c->column[e]];
        }
        g[k] = s;
      }
    }
    return true;
  }

  bool eval_jac_g(Index /*n*/, const Number* /*x*/, bool /*new_x*/, Index /*m*/,
                  Index /*nele_jac*/, Index* row, Index* col,
                  Number* values) override {
    Index k = 0;
    size_t at = 0;
    for (const SparseLinearRows* c : {&c_, &p_.equalities}) {
      for (int64_t r = 0; r < c->size(); ++r, ++k) {
        for (int64_t e = c->start[r]; e < c->start[r + 1]; ++e, ++at) {
          if (values == nullptr) {
            row[at] = k;
            col[at] = c->column[e];
          } else {
            values[at] = c->value[e];
          }
        }
      }
    }
    return true;
  }

  bool eval_h(Index /*n*/, const Number* /*x*/, bool /*new_x*/,
              Number obj_factor, Index /*m*/, const Number* /*lambda*/,
              bool /*new_lambda*/, Index /*nele_hess*/, Index* row, Index* col,
              Number* values) override {
    if (values == nullptr) {
      std::copy(h_row_.begin(), h_row_.end(), row);
      std::copy(h_col_.begin(), h_col_.end(), col);
    } else {
      for (size_t e = 0; e < h_value_.size(); ++e) {
        values[e] = obj_factor * h_value_[e];
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x,
                         const Number* /*z_l*/, const Number* /*z_u*/,
                         Index /*m*/, const Number* /*g*/,
                         const Number* /*lambda*/, Number objective,
                         const Ipopt::IpoptData* /*data*/,
                         Ipopt::IpoptCalculatedQuantities* /*cq*/) override {
    status_ = status;
    x_.assign(x, x + n);
    objective_ = objective;
  }

  Ipopt::SolverReturn status() const { return status_; }
  const std::vector<double>& x() const { return x_; }
  double objective() const { return objective_; }

 private:
  static constexpr double kInfinity = 1e20;  // above nlp_*_bound_inf

  // Σ w (aᵀx − b)² + Σ p (x − μ)², and its gradient when `grad` is given.
  double Objective(Index n, const Number* x, Number* grad) const {
    const SparseLinearRows& a = p_.objective;
    if (grad != nullptr) std::fill(grad, grad + n, 0.0);
    double f = 0;
    for (int64_t r = 0; r < a.size(); ++r) {
      double s = -a.rhs[r];
      for (int64_t e = a.start[r]; e < a.start[r + 1]; ++e) {
        s += a.value[e] * x[a.column[e]];
      }
      const double w = a.weight.empty() ? 1.0 : a.weight[r];
      f += w * s * s;
      if (grad == nullptr) continue;
      for (int64_t e = a.start[r]; e < a.start[r + 1]; ++e) {
        grad[a.column[e]] += 2 * w * s * a.value[e];
      }
    }
    for (Index c = 0; c < n; ++c) {
      const double d = x[c] - p_.pull_mean[c];
      f += p_.pull_weight[c] * d * d;
      if (grad != nullptr) grad[c] += 2 * p_.pull_weight[c] * d;
    }
    return f;
  }

  const QuadraticProgram& p_;
  const SparseLinearRows& c_;
  const std::vector<double>& start_;
  std::vector<Index> h_row_, h_col_;
  std::vector<double> h_value_;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  std::vector<double> x_;
  double objective_ = 0;
};

}  // namespace

namespace {

// One Ipopt solve of the program with the inequalities `working`.
Result<QuadraticProgramSolution> SolveOnce(const QuadraticProgram& program,
                                           const SparseLinearRows& working,
                                           const std::vector<double>& start,
                                           double tolerance,
                                           int max_iterations) {
  Ipopt::SmartPtr<QuadraticNlp> nlp = new QuadraticNlp(program, working, start);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");  // no banner on stdout
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetNumericValue("tol", tolerance);
  app->Options()->SetIntegerValue("max_iter", max_iterations);
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  // No options file: a stray ipopt.opt in the working directory must not
  // change the result.
  if (app->Initialize("") != Ipopt::Solve_Succeeded) {
    return Status(StatusCode::kNumerical, "Ipopt could not be initialised");
  }
  const Ipopt::ApplicationReturnStatus run = app->OptimizeTNLP(nlp);
  QuadraticProgramSolution out;
  out.status = StatusText(nlp->status());
  if (run != Ipopt::Solve_Succeeded &&
      run != Ipopt::Solved_To_Acceptable_Level) {
    return Status(StatusCode::kNumerical,
                  std::string("the quadratic program was not solved: Ipopt ") +
                      "stopped with status '" + out.status + "'");
  }
  out.x = nlp->x();
  out.objective = nlp->objective();
  out.iterations = app->Statistics()->IterationCount();
  return out;
}

// Slack of inequality k at x, and the size of its terms.
std::pair<double, double> Slack(const SparseLinearRows& c, int64_t k,
                                const std::vector<double>& x) {
  double s = 0, size = std::abs(c.rhs[k]);
  for (int64_t e = c.start[k]; e < c.start[k + 1]; ++e) {
    s += c.value[e] * x[c.column[e]];
    size += std::abs(c.value[e] * x[c.column[e]]);
  }
  return {s - c.rhs[k], size};
}

}  // namespace

Result<QuadraticProgramSolution> SolveQuadraticProgram(
    const QuadraticProgram& program, double tolerance, int max_iterations) {
  const SparseLinearRows& all = program.constraints;
  if (all.column.size() + program.equalities.column.size() >
      static_cast<size_t>(std::numeric_limits<Index>::max())) {
    return Status(StatusCode::kNumerical,
                  "the quadratic program has more constraint entries than "
                  "Ipopt's 32-bit indices address");
  }
  // Constraint generation: most inequalities are slack at the optimum, and
  // Ipopt's linear algebra (one sparse LDLᵀ of the whole KKT system per
  // step) grows far faster than their number. So solve with a working set,
  // add every inequality the solution violates, and solve again from there,
  // until none is violated: the working set only grows, and an optimum of
  // a subset that satisfies them all is the optimum of the whole program.
  constexpr double kViolated = 1e-9;  // of the size of a constraint's terms
  constexpr int kMaxRounds = 100;
  std::vector<uint8_t> in_working(static_cast<size_t>(all.size()), 0);
  SparseLinearRows working;
  std::vector<double> start = program.start;
  QuadraticProgramSolution out;
  for (int round = 0;; ++round) {
    Result<QuadraticProgramSolution> solved =
        SolveOnce(program, working, start, tolerance, max_iterations);
    if (!solved.ok()) return solved.status();
    const int iterations = out.iterations;
    out = std::move(solved).value();
    out.iterations += iterations;
    out.rounds = round + 1;
    out.working_set = working.size();
    int64_t added = 0;
    std::vector<std::pair<int32_t, double>> entries;
    for (int64_t k = 0; k < all.size(); ++k) {
      if (in_working[k]) continue;
      const auto [slack, size] = Slack(all, k, out.x);
      if (slack >= -kViolated * size) continue;
      in_working[k] = 1;
      entries.clear();
      for (int64_t e = all.start[k]; e < all.start[k + 1]; ++e) {
        entries.emplace_back(all.column[e], all.value[e]);
      }
      working.Add(entries, all.rhs[k]);
      ++added;
    }
    if (added == 0) break;
    if (round + 1 == kMaxRounds) {
      return Status(StatusCode::kNumerical,
                    "the quadratic program's working set still grew after " +
                        std::to_string(kMaxRounds) + " rounds");
    }
    start = out.x;
  }
  // A constraint counts as active when its slack is below this share of
  // the size of its terms (an interior point stops a little inside).
  constexpr double kActive = 1e-6;
  for (int64_t k = 0; k < all.size(); ++k) {
    const auto [slack, size] = Slack(all, k, out.x);
    if (slack <= kActive * size) ++out.active;
    if (slack < 0) out.worst_violation = std::max(out.worst_violation, -slack);
  }
  return out;
}

}  // namespace macrocal::solver_internal
