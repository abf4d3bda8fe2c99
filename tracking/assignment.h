#ifndef LABIAL_TRACKING_ASSIGNMENT_H_
#define LABIAL_TRACKING_ASSIGNMENT_H_

#include <vector>

#include <Eigen/Core>

namespace labial {

// Optimal assignment (Hungarian / Kuhn-Munkres, O(n^3), Jonker-Volgenant style shortest
// augmenting paths) of rows to columns of a rectangular cost matrix. Entries >= `forbidden` (or
// non-finite) may not be assigned. Returns, for each row, its column or -1. Minimises the total
// cost of the assigned pairs while assigning as many rows as the allowed entries permit.
std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost, double forbidden);

}  // namespace labial

#endif  // LABIAL_TRACKING_ASSIGNMENT_H_
