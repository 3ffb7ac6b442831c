#pragma once
// A user's optimal-control problem (or a reference-catalogue problem) as a bench problem: the Ocp
// on its control grid, solved by the NLP backends by name (backends::make_nlp_solver: "ipopt",
// "sqp", "nlopt:<algorithm>"), Ipopt and the SQP on multiple shooting (exact Hessian), NLopt's
// algorithms on single shooting. The objective is the OCP's J (minimized).
//
// Feasible means the problem's own check passed, not the solver's view: the returned point,
// mapped onto multiple shooting (defects, boundary rows, path constraints at the nodes, the control
// bounds at every instant), has a scaled constraint violation (scaled_constraint_violation) of at
// most feasibility_tolerance and lies within its variable bounds.

#include <memory>
#include <optional>
#include <string>

#include "updraft/core/multiple_shooting.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/problems/reference/reference_problem.hpp"
#include "updraft/studies/bench.hpp"

namespace updraft::studies {

struct OcpBenchSpec {
  std::string name;  // unique in a bench
  std::shared_ptr<const Ocp> ocp;
  ControlParameterization controls;
  int steps = 0;  // RK4 steps, >= 1
  // The "default" guess for SingleShooting(ocp, controls, steps): v = [free x0, theta, free p, tf
  // if free].
  Vector single_shooting_guess;
  // Node-state guess for multiple shooting, (steps + 1) x nx; empty: simulate the guess above.
  Matrix node_state_guess;
  // A known optimum of J and where it comes from (optional).
  std::optional<double> known_objective;
  std::string known_source;
  double feasibility_tolerance = 1e-6;  // of the problem's own check (dimensionless, scaled)
  int num_threads = 1;                  // derivative threads of multiple shooting
  int max_iterations = 0;               // > 0: the backends' iteration budget; 0: their default
};

// The spec of a reference-catalogue problem: its grid, guesses and reference optimum.
OcpBenchSpec ocp_bench_spec(const reference::ReferenceProblem& problem);

class OcpBenchProblem : public BenchProblem {
 public:
  // Throws std::invalid_argument for an empty name, a null OCP, steps < 1 or a guess of the wrong
  // size.
  explicit OcpBenchProblem(OcpBenchSpec spec);

  std::string name() const override { return spec_.name; }
  std::optional<std::pair<double, std::string>> known_best() const override;
  // Guesses: "default" (the spec's) or "random" (single-shooting variables uniform within their
  // bounds, a finite side replaced by the default guess +- 1 where a bound is infinite; node
  // states simulated from it), drawn from the case's seed. Solver failures are records (status,
  // not usable); an unknown solver or guess name throws std::invalid_argument.
  BenchRecord run(const BenchCase& c) const override;

 private:
  OcpBenchSpec spec_;
};

}  // namespace updraft::studies
