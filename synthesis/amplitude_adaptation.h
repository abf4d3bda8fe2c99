#ifndef LABIAL_SYNTHESIS_AMPLITUDE_ADAPTATION_H_
#define LABIAL_SYNTHESIS_AMPLITUDE_ADAPTATION_H_

#include <cstddef>
#include <string>
#include <vector>

namespace labial {

// Amplitude adaptation of concatenated sigmoids (Robert, Laprie & Bonneau 2007, section 3.2.2,
// Eq. 2). Each sigmoid i of one parameter receives one vertical shift s_i (mm) that minimises
//
//   sum_i a1(e_i) |E_i + s_i - mean_{j: b_j = e_i} (B_j + s_j)|       (syntagmatic: junctions)
// + sum_i a2(b_i) |B_i + s_i - T(b_i)|                                 (paradigmatic: starts)
// + sum_i a3(e_i) |E_i + s_i - T(e_i)|                                 (paradigmatic: ends)
// + ridge * sum_i |s_i|
//
// A node whose target is a limit (AmplitudeNode::target_is_limit) has one-sided paradigmatic terms
// max(0, . - T(n)) instead: the sigmoids into and out of a closure aim beyond lip contact, and
// that virtual depth is not pulled back to the contact value.
//
// where B_i = Sig_i(tmin), E_i = Sig_i(tmax) are the sigmoid's values at the two ends of its
// window, b_i and e_i its first and last phoneme (nodes), and T(n) the reference value of a
// phoneme: the isolated-vowel mean for vowels (the paper), the phoneme's trained mean for
// consonants that resist coarticulation (an extension, so that bilabial closures keep their value).
// The weights are per phoneme (node); the caller gives a2 = 0 for non-vowels (the paper) and zero
// weights to phonemes without resistance to coarticulation. The ridge term (not in the paper,
// default small) makes the optimum unique where Eq. 2 is flat (a chain of consonants without
// reference value): it prefers the recorded amplitudes.
struct AmplitudeNode {
  double a1 = 0.0;      // weight of the junction at this phoneme
  double a2 = 0.0;      // weight of sigmoid starts on this phoneme (vowels only, per the paper)
  double a3 = 0.0;      // weight of sigmoid ends on this phoneme
  double target = 0.0;  // T(n), mm; ignored when has_target is false
  bool has_target = false;
  // The target is a physical limit that the virtual movement may pass (LA at a closure: lip
  // contact): only values above it cost, a2 max(0, B + s - T) and a3 max(0, E + s - T).
  bool target_is_limit = false;
};

struct AmplitudeSigmoid {
  double start_value = 0.0;  // Sig_i(tmin), mm, before the shift
  double end_value = 0.0;    // Sig_i(tmax), mm
  int start_node = 0;        // index into AmplitudeProblem::nodes
  int end_node = 0;
};

struct AmplitudeProblem {
  std::vector<AmplitudeNode> nodes;
  std::vector<AmplitudeSigmoid> sigmoids;
};

enum class AmplitudeAlgorithm {
  // The default. Eq. 2 is convex and piecewise linear, and synthesis gives it a chain structure
  // (each sigmoid is joined to the next one only): it is then solved EXACTLY by dynamic programming
  // over convex piecewise-linear functions (the fused-lasso recursion), in O(n m) for n shifts and
  // m terms: microseconds per sentence. Components that are not chains (branching junctions of
  // overlapping units) go to kBobyqa. Why not Powell by default: on a 24-sigmoid chain, BOBYQA
  // needs ~3,600 evaluations (~0.3 s) and stops up to 1.5 % above the optimum on the
  // non-smooth cost; the exact solution costs ~10 us.
  kExactChain,
  // NLopt LN_BOBYQA (Powell's bound-constrained quadratic-model method) on the objective with
  // |x| replaced by sqrt(x^2 + eps^2): BOBYQA's quadratic models need a smooth objective; the
  // smoothing moves the optimum by at most eps per term. The paper's "Powell type" minimiser,
  // accurate on small problems (tested against the exact optimum), slow on long chains.
  kBobyqa,
  // NLopt LN_NEWUOA_BOUND: Powell's unconstrained predecessor of BOBYQA, same smoothing.
  kNewuoa,
  // NLopt LN_PRAXIS: Brent's principal-axis variant of Powell's conjugate-direction method, the
  // method the paper's "Powell type" names; works on the non-smooth objective but is slower.
  kPraxis,
};

struct AmplitudeAdaptationOptions {
  AmplitudeAlgorithm algorithm = AmplitudeAlgorithm::kExactChain;
  // Bound on each shift, mm (> 0).
  double max_shift_mm = 20.0;
  // Weight of the ridge term sum |s_i| (>= 0), relative to the a weights.
  double ridge = 0.01;
  // Smoothing eps of |x| for kBobyqa and kNewuoa, mm (> 0).
  double smoothing_mm = 1e-3;
  // Stop when every shift moves less than this, mm (> 0).
  double shift_tolerance_mm = 1e-6;
  // Limit on objective evaluations per problem (>= 1); 0 picks 400 * (n + 2).
  int max_evaluations = 0;
  bool Check() const;
};

struct AmplitudeAdaptationSummary {
  std::vector<double> shifts;  // s_i, mm, one per sigmoid
  double initial_cost = 0.0;   // Eq. 2 (exact, non-smoothed) at s = 0
  double final_cost = 0.0;     // Eq. 2 at the returned shifts
  int evaluations = 0;
  std::string termination;  // NLopt's result, e.g. "XTOL_REACHED"
};

// Eq. 2 (with the ridge term) at the given shifts; the exact, non-smoothed cost.
double AmplitudeCost(const AmplitudeProblem& problem, const std::vector<double>& shifts,
                     double ridge);

// Minimises Eq. 2 over the shifts. The problem's node indices must be valid (checked: throws
// std::invalid_argument). An empty problem gives an empty summary. Never returns a cost above the
// initial one: when the minimiser fails, the zero shifts are kept and the termination says why.
AmplitudeAdaptationSummary AdaptAmplitudes(const AmplitudeProblem& problem,
                                           const AmplitudeAdaptationOptions& options);

}  // namespace labial

#endif  // LABIAL_SYNTHESIS_AMPLITUDE_ADAPTATION_H_
