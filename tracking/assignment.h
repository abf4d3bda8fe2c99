#ifndef LABIAL_TRACKING_ASSIGNMENT_H_
#define LABIAL_TRACKING_ASSIGNMENT_H_

#include <vector>

#include <Eigen/Core>

namespace labial {

// Optimal assignment (Hungarian / Kuhn-Munkres, O(n^3), Jonker-Volgenant style shortest
// augmenting paths) of rows to columns of a rectangular cost matrix. Entries >= `forbidden` (or
// non-finite) may not be assigned. Returns, for each row, its column or -1. Minimises the total
// cost of the assigned pairs while assigning as many rows as the allowed entries permit.
//
// With `unassigned_cost` >= 0, leaving a row (or a column) unassigned costs that much instead, and
// a pair is used only when it lowers the total: pair (r, c) competes with 2 * unassigned_cost
// (gated assignment, as in multi-target tracking).
std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost, double forbidden,
                                 double unassigned_cost = -1.0);

}  // namespace labial

#endif  // LABIAL_TRACKING_ASSIGNMENT_H_
