#pragma once
// Private to core: the collocation methods' interval schemes.

#include <vector>

#include "updraft/core/collocation.hpp"

namespace updraft::collocation_detail {

// Values and derivatives (d/dtau) of the Lagrange basis polynomials through `nodes` at tau; either
// output may be null; each has nodes.size() entries.
void lagrange_basis(const std::vector<double>& nodes, double tau, double* value,
                    double* derivative);

// The n Radau IIA points on (0, 1], increasing, the last equal to 1. Precondition: n >= 1.
std::vector<double> radau_points(int n);

// The scheme of one interval (radau_points_per_interval is used by kRadau only).
Collocation::Scheme make_scheme(CollocationMethod method, int radau_points_per_interval);

}  // namespace updraft::collocation_detail
