#include "synthesis/amplitude_adaptation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>

#include <nlopt.h>

namespace labial {
namespace {

// One term weight * |constant + sum_k coefficients[k] * s[index[k]]|.
struct Term {
  double weight = 0.0;
  double constant = 0.0;
  std::vector<std::pair<int, double>> coefficients;  // (shift index, coefficient)
};

std::vector<Term> BuildTerms(const AmplitudeProblem& problem, double ridge) {
  const int n = static_cast<int>(problem.sigmoids.size());
  const int num_nodes = static_cast<int>(problem.nodes.size());
  std::vector<std::vector<int>> starting_at(problem.nodes.size());
  for (int i = 0; i < n; ++i) {
    const AmplitudeSigmoid& s = problem.sigmoids[i];
    if (s.start_node < 0 || s.start_node >= num_nodes || s.end_node < 0 ||
        s.end_node >= num_nodes) {
      throw std::invalid_argument("AdaptAmplitudes: sigmoid " + std::to_string(i) +
                                  " names a node outside the problem");
    }
    starting_at[s.start_node].push_back(i);
  }
  std::vector<Term> terms;
  for (int i = 0; i < n; ++i) {
    const AmplitudeSigmoid& s = problem.sigmoids[i];
    const AmplitudeNode& end = problem.nodes[s.end_node];
    const AmplitudeNode& start = problem.nodes[s.start_node];
    // Syntagmatic: end of i against the mean start of the sigmoids that follow it.
    const std::vector<int>& next = starting_at[s.end_node];
    std::vector<int> followers;
    for (int j : next) {
      if (j != i) followers.push_back(j);
    }
    if (end.a1 > 0.0 && !followers.empty()) {
      Term t;
      t.weight = end.a1;
      t.constant = s.end_value;
      t.coefficients.emplace_back(i, 1.0);
      const double k = static_cast<double>(followers.size());
      for (int j : followers) {
        t.constant -= problem.sigmoids[j].start_value / k;
        t.coefficients.emplace_back(j, -1.0 / k);
      }
      terms.push_back(std::move(t));
    }
    if (start.a2 > 0.0 && start.has_target) {
      terms.push_back({start.a2, s.start_value - start.target, {{i, 1.0}}});
    }
    if (end.a3 > 0.0 && end.has_target) {
      terms.push_back({end.a3, s.end_value - end.target, {{i, 1.0}}});
    }
    if (ridge > 0.0) terms.push_back({ridge, 0.0, {{i, 1.0}}});
  }
  return terms;
}

double Residual(const Term& t, const double* s) {
  double r = t.constant;
  for (const auto& [k, a] : t.coefficients) r += a * s[k];
  return r;
}

double ExactCost(const std::vector<Term>& terms, const double* s) {
  double cost = 0.0;
  for (const Term& t : terms) cost += t.weight * std::abs(Residual(t, s));
  return cost;
}

// Minimises sum w |c + a s| for one shift exactly: a convex piecewise-linear function of one
// variable is minimal at a weighted median of its breakpoints -c/a (weights w |a|).
double SolveOneShift(const std::vector<Term>& terms, double bound) {
  std::vector<std::pair<double, double>> breakpoints;  // (point, weight)
  double total = 0.0;
  for (const Term& t : terms) {
    const double a = t.coefficients.front().second;
    if (a == 0.0 || t.weight <= 0.0) continue;
    breakpoints.emplace_back(-t.constant / a, t.weight * std::abs(a));
    total += t.weight * std::abs(a);
  }
  if (breakpoints.empty()) return 0.0;
  std::sort(breakpoints.begin(), breakpoints.end());
  double cumulative = 0.0;
  double x = breakpoints.back().first;
  for (const auto& [point, weight] : breakpoints) {
    cumulative += weight;
    if (cumulative >= 0.5 * total) {
      x = point;
      break;
    }
  }
  return std::clamp(x, -bound, bound);
}

struct NloptData {
  const std::vector<Term>* terms;
  double eps;
  bool smooth;
  int evaluations = 0;
};

double NloptObjective(unsigned /*n*/, const double* x, double* grad, void* data) {
  auto* d = static_cast<NloptData*>(data);
  ++d->evaluations;
  double cost = 0.0;
  for (const Term& t : *d->terms) {
    const double r = Residual(t, x);
    cost += d->smooth ? t.weight * (std::sqrt(r * r + d->eps * d->eps) - d->eps)
                      : t.weight * std::abs(r);
  }
  (void)grad;  // derivative-free algorithms only
  return cost;
}

const char* NloptResultName(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
      return "SUCCESS";
    case NLOPT_STOPVAL_REACHED:
      return "STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED:
      return "FTOL_REACHED";
    case NLOPT_XTOL_REACHED:
      return "XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED:
      return "MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED:
      return "MAXTIME_REACHED";
    case NLOPT_FAILURE:
      return "FAILURE";
    case NLOPT_INVALID_ARGS:
      return "INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY:
      return "OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED:
      return "ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP:
      return "FORCED_STOP";
    default:
      return "UNKNOWN";
  }
}

}  // namespace

bool AmplitudeAdaptationOptions::Check() const {
  return max_shift_mm > 0.0 && std::isfinite(max_shift_mm) && ridge >= 0.0 &&
         std::isfinite(ridge) && smoothing_mm > 0.0 && shift_tolerance_mm > 0.0 &&
         max_evaluations >= 0;
}

double AmplitudeCost(const AmplitudeProblem& problem, const std::vector<double>& shifts,
                     double ridge) {
  if (shifts.size() != problem.sigmoids.size()) {
    throw std::invalid_argument("AmplitudeCost: one shift per sigmoid expected");
  }
  const std::vector<Term> terms = BuildTerms(problem, ridge);
  return ExactCost(terms, shifts.data());
}

AmplitudeAdaptationSummary AdaptAmplitudes(const AmplitudeProblem& problem,
                                           const AmplitudeAdaptationOptions& options) {
  if (!options.Check()) throw std::invalid_argument("AdaptAmplitudes: invalid options");
  AmplitudeAdaptationSummary summary;
  const int n = static_cast<int>(problem.sigmoids.size());
  summary.shifts.assign(n, 0.0);
  summary.termination = "SUCCESS";
  if (n == 0) return summary;
  const std::vector<Term> terms = BuildTerms(problem, options.ridge);
  summary.initial_cost = ExactCost(terms, summary.shifts.data());

  // Connected components of the shifts through the terms: each is an independent problem.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&parent](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Term& t : terms) {
    for (std::size_t k = 1; k < t.coefficients.size(); ++k) {
      parent[find(t.coefficients[k].first)] = find(t.coefficients[0].first);
    }
  }
  std::vector<std::vector<int>> members(n);
  for (int i = 0; i < n; ++i) members[find(i)].push_back(i);
  std::vector<std::vector<const Term*>> component_terms(n);
  for (const Term& t : terms) component_terms[find(t.coefficients[0].first)].push_back(&t);

  for (int root = 0; root < n; ++root) {
    const std::vector<int>& vars = members[root];
    if (vars.empty()) continue;
    // Re-index the component's terms to local shift indices.
    std::vector<int> local(n, -1);
    for (std::size_t k = 0; k < vars.size(); ++k) local[vars[k]] = static_cast<int>(k);
    std::vector<Term> sub;
    sub.reserve(component_terms[root].size());
    for (const Term* t : component_terms[root]) {
      Term u = *t;
      for (auto& [index, a] : u.coefficients) index = local[index];
      sub.push_back(std::move(u));
    }
    const unsigned m = static_cast<unsigned>(vars.size());
    std::vector<double> x(m, 0.0);
    if (m == 1) {
      x[0] = SolveOneShift(sub, options.max_shift_mm);
      ++summary.evaluations;
    } else {
      nlopt_algorithm algorithm = NLOPT_LN_BOBYQA;
      bool smooth = true;
      if (options.algorithm == AmplitudeAlgorithm::kNewuoa) algorithm = NLOPT_LN_NEWUOA_BOUND;
      if (options.algorithm == AmplitudeAlgorithm::kPraxis) {
        algorithm = NLOPT_LN_PRAXIS;
      }
      nlopt_opt opt = nlopt_create(algorithm, m);
      NloptData data{&sub, options.smoothing_mm, smooth};
      nlopt_set_min_objective(opt, NloptObjective, &data);
      std::vector<double> lower(m, -options.max_shift_mm), upper(m, options.max_shift_mm);
      nlopt_set_lower_bounds(opt, lower.data());
      nlopt_set_upper_bounds(opt, upper.data());
      nlopt_set_xtol_abs1(opt, options.shift_tolerance_mm);
      nlopt_set_ftol_abs(opt, 1e-12);
      const int max_evaluations =
          options.max_evaluations > 0 ? options.max_evaluations : 400 * (static_cast<int>(m) + 2);
      nlopt_set_maxeval(opt, max_evaluations);
      std::vector<double> step(m, std::min(1.0, options.max_shift_mm / 4.0));
      nlopt_set_initial_step(opt, step.data());
      double value = 0.0;
      const nlopt_result result = nlopt_optimize(opt, x.data(), &value);
      nlopt_destroy(opt);
      summary.evaluations += data.evaluations;
      if (result < 0) {
        summary.termination = NloptResultName(result);
        std::fill(x.begin(), x.end(), 0.0);
      } else if (summary.termination == "SUCCESS") {
        summary.termination = NloptResultName(result);
      }
      // The smoothed optimum must not be worse than no shift on the exact cost.
      const std::vector<double> zero(m, 0.0);
      if (ExactCost(sub, x.data()) > ExactCost(sub, zero.data())) x = zero;
    }
    for (std::size_t k = 0; k < vars.size(); ++k) summary.shifts[vars[k]] = x[k];
  }
  summary.final_cost = ExactCost(terms, summary.shifts.data());
  return summary;
}

}  // namespace labial
