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

// One term weight * |constant + sum_k coefficients[k] * s[index[k]]|, or with `one_sided`
// weight * max(0, constant + ...) (a unary term only).
struct Term {
  double weight = 0.0;
  double constant = 0.0;
  std::vector<std::pair<int, double>> coefficients;  // (shift index, coefficient)
  bool one_sided = false;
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
      terms.push_back({start.a2, s.start_value - start.target, {{i, 1.0}}, start.target_is_limit});
    }
    if (end.a3 > 0.0 && end.has_target) {
      terms.push_back({end.a3, s.end_value - end.target, {{i, 1.0}}, end.target_is_limit});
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

// The term's cost of a residual r: |r|, or max(0, r) for a one-sided term.
double TermCost(const Term& t, double r) {
  return t.weight * (t.one_sided ? std::max(0.0, r) : std::abs(r));
}

double ExactCost(const std::vector<Term>& terms, const double* s) {
  double cost = 0.0;
  for (const Term& t : terms) cost += TermCost(t, Residual(t, s));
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

// A convex piecewise-linear function of one variable: slope left_slope left of the first
// breakpoint, increased by change[k] at x[k] (x sorted).
struct ConvexPwl {
  double left_slope = 0.0;
  std::vector<double> x, change;

  void AddAbs(double weight, double at) {  // weight * |s - at|
    left_slope -= weight;
    Insert(at, 2.0 * weight);
  }
  // weight * max(0, s - at) when rising, weight * max(0, at - s) when not.
  void AddHinge(double weight, double at, bool rising) {
    if (!rising) left_slope -= weight;
    Insert(at, weight);
  }
  void AddBox(double bound, double big) {  // big * (max(0, -bound - s) + max(0, s - bound))
    left_slope -= big;
    Insert(-bound, big);
    Insert(bound, big);
  }
  void Insert(double at, double delta) {
    auto it = std::lower_bound(x.begin(), x.end(), at);
    const auto k = it - x.begin();
    x.insert(it, at);
    change.insert(change.begin() + k, delta);
  }
  // The leftmost minimiser (the slope crosses 0).
  double Argmin() const {
    double slope = left_slope;
    for (std::size_t k = 0; k < x.size(); ++k) {
      slope += change[k];
      if (slope >= 0.0) return x[k];
    }
    return x.empty() ? 0.0 : x.back();
  }
  // Replaces F by H(s) = min_t F(t) + w |t - s| (slopes clipped to [-w, w]) and returns the
  // interval [a, b] such that the minimising t is clamp(s, a, b).
  std::pair<double, double> MinConvolveAbs(double w) {
    double a = x.empty() ? 0.0 : x.front(), b = x.empty() ? 0.0 : x.back();
    bool have_a = false, have_b = false;
    double slope = left_slope;
    const double new_left = std::clamp(left_slope, -w, w);
    std::vector<double> nx, nc;
    double previous_clipped = new_left;
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double next = slope + change[k];
      if (!have_a && next >= -w) {
        a = x[k];
        have_a = true;
      }
      if (!have_b && next >= w) {
        b = x[k];
        have_b = true;
      }
      const double clipped = std::clamp(next, -w, w);
      if (clipped > previous_clipped) {
        nx.push_back(x[k]);
        nc.push_back(clipped - previous_clipped);
      }
      previous_clipped = clipped;
      slope = next;
    }
    left_slope = new_left;
    x = std::move(nx);
    change = std::move(nc);
    return {a, std::max(a, b)};
  }
  void Shift(double d) {
    for (double& v : x) v += d;
  }
};

// Exact minimiser of a component whose only coupling terms are w |c + s_i - s_j| along a path:
// dynamic programming over convex piecewise-linear functions (the fused-lasso recursion). Returns
// false when the component is not such a path.
bool SolveChain(const std::vector<Term>& terms, int m, double bound, std::vector<double>* shifts) {
  std::vector<std::vector<std::pair<int, const Term*>>> neighbours(m);
  for (const Term& t : terms) {
    if (t.coefficients.size() == 1) continue;
    if (t.coefficients.size() != 2) return false;
    const auto [i, ai] = t.coefficients[0];
    const auto [j, aj] = t.coefficients[1];
    if (i == j || std::abs(std::abs(ai) - 1.0) > 1e-12 || std::abs(ai + aj) > 1e-12) return false;
    neighbours[i].emplace_back(j, &t);
    neighbours[j].emplace_back(i, &t);
  }
  // A path: degrees <= 2, no duplicate pair, connected without a cycle.
  int start = -1;
  for (int v = 0; v < m; ++v) {
    if (neighbours[v].size() > 2) return false;
    if (neighbours[v].size() <= 1 && start < 0) start = v;
  }
  if (start < 0) return false;  // a cycle
  std::vector<int> order{start};
  std::vector<const Term*> links;
  std::vector<bool> seen(m, false);
  seen[start] = true;
  while (true) {
    const int v = order.back();
    int next = -1;
    const Term* link = nullptr;
    for (const auto& [u, t] : neighbours[v]) {
      if (!seen[u]) {
        next = u;
        link = t;
      }
    }
    if (next < 0) break;
    seen[next] = true;
    order.push_back(next);
    links.push_back(link);
  }
  if (static_cast<int>(order.size()) != m) return false;
  for (int v = 0; v < m; ++v) {
    for (const auto& [u, t] : neighbours[v]) {
      (void)t;
      if (std::count_if(neighbours[v].begin(), neighbours[v].end(),
                        [u = u](const auto& e) { return e.first == u; }) > 1) {
        return false;
      }
    }
  }
  std::vector<ConvexPwl> unary(m);
  double total_weight = 1.0;
  for (const Term& t : terms) total_weight += t.weight;
  for (ConvexPwl& f : unary) f.AddBox(bound, 1e3 * total_weight);
  for (const Term& t : terms) {
    if (t.coefficients.size() != 1) continue;
    const auto [i, a] = t.coefficients[0];
    if (a == 0.0) continue;
    if (t.one_sided) {
      unary[i].AddHinge(t.weight * std::abs(a), -t.constant / a, a > 0.0);
    } else {
      unary[i].AddAbs(t.weight * std::abs(a), -t.constant / a);
    }
  }
  // Forward: F_{k+1}(x) = u_{k+1}(x) + min_t F_k(t) + w |t - (x - d)|.
  std::vector<std::pair<double, double>> clamps;
  std::vector<double> offsets;
  ConvexPwl f = unary[order[0]];
  for (std::size_t k = 0; k + 1 < order.size(); ++k) {
    const Term& t = *links[k];
    // w |c + alpha (s_k - s_k+1)| = w |s_k - (s_k+1 - alpha c)|, alpha the sign on s_k.
    const double alpha =
        t.coefficients[0].first == order[k] ? t.coefficients[0].second : t.coefficients[1].second;
    const double d = alpha * t.constant;
    clamps.push_back(f.MinConvolveAbs(t.weight));
    f.Shift(d);
    offsets.push_back(d);
    const ConvexPwl& u = unary[order[k + 1]];
    f.left_slope += u.left_slope;
    for (std::size_t q = 0; q < u.x.size(); ++q) f.Insert(u.x[q], u.change[q]);
  }
  shifts->assign(m, 0.0);
  double s = f.Argmin();
  (*shifts)[order.back()] = s;
  for (std::size_t k = order.size() - 1; k-- > 0;) {
    s = std::clamp(s - offsets[k], clamps[k].first, clamps[k].second);
    (*shifts)[order[k]] = s;
  }
  for (double& v : *shifts) v = std::clamp(v, -bound, bound);
  return true;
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
    if (!d->smooth) {
      cost += TermCost(t, r);
      continue;
    }
    const double abs_r = std::sqrt(r * r + d->eps * d->eps) - d->eps;
    cost += t.weight * (t.one_sided ? 0.5 * (abs_r + r) : abs_r);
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
    const bool one_sided =
        std::any_of(sub.begin(), sub.end(), [](const Term& t) { return t.one_sided; });
    if (m == 1 && !one_sided) {
      x[0] = SolveOneShift(sub, options.max_shift_mm);
      ++summary.evaluations;
    } else if (options.algorithm == AmplitudeAlgorithm::kExactChain &&
               SolveChain(sub, static_cast<int>(m), options.max_shift_mm, &x)) {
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
