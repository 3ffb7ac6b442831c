// The classic Rosenbrock starting point shared by the solver tests.

#pragma once

#include "updraft/solvers/test_problems.hpp"

namespace updraft::testing {

// The standard start of the n-dimensional Rosenbrock function: -1.2 in the even coordinates, 1.0
// in the odd ones (n >= 1).
inline Vector rosenbrock_guess(int n) {
  Vector v(n);
  for (int i = 0; i < n; ++i) v[i] = (i % 2 == 0) ? -1.2 : 1.0;
  return v;
}

}  // namespace updraft::testing
