#include "updraft/studies/ocp_bench.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/internal.hpp"
#include "updraft/solvers/nlp_adapters.hpp"

namespace updraft::studies {

namespace {

// Multiple shooting for Ipopt and the SQP (sparse, exact Hessian), single shooting for NLopt.
bool uses_multiple_shooting(const std::string& solver) {
  return solver == "ipopt" || solver == "sqp";
}

}  // namespace

OcpBenchSpec ocp_bench_spec(const reference::ReferenceProblem& p) {
  return {.name = p.name,
          .ocp = p.ocp,
          .controls = p.controls,
          .steps = p.steps,
          .single_shooting_guess = p.single_shooting_guess,
          .node_state_guess = p.node_state_guess,
          .known_objective = p.reference_objective,
          .known_source = p.source.empty() ? p.reference_kind : p.source};
}

OcpBenchProblem::OcpBenchProblem(OcpBenchSpec spec) : spec_(std::move(spec)) {
  if (spec_.name.empty()) throw std::invalid_argument("OcpBenchSpec::name is empty");
  if (!spec_.ocp) throw std::invalid_argument("OcpBenchSpec::ocp is null (" + spec_.name + ")");
  internal::require(spec_.steps >= 1, "OcpBenchSpec::steps", ">= 1", spec_.steps);
  internal::require(spec_.feasibility_tolerance > 0.0, "OcpBenchSpec::feasibility_tolerance",
                    "> 0", spec_.feasibility_tolerance);
  const SingleShooting ss(spec_.ocp, spec_.controls, spec_.steps);
  if (spec_.single_shooting_guess.size() != ss.num_variables()) {
    throw std::invalid_argument("OcpBenchSpec::single_shooting_guess of " + spec_.name + " has " +
                                std::to_string(spec_.single_shooting_guess.size()) +
                                " entries, the transcription has " +
                                std::to_string(ss.num_variables()));
  }
}

std::optional<std::pair<double, std::string>> OcpBenchProblem::known_best() const {
  if (!spec_.known_objective) return std::nullopt;
  return std::make_pair(*spec_.known_objective, spec_.known_source);
}

BenchRecord OcpBenchProblem::run(const BenchCase& c) const {
  if (!backends::is_nlp_solver(c.solver)) {
    throw std::invalid_argument("OcpBenchProblem " + spec_.name + ": solver '" + c.solver +
                                "' is not an NLP backend (ipopt, sqp, nlopt:<algorithm>)");
  }
  if (c.guess != "default" && c.guess != "random") {
    throw std::invalid_argument("OcpBenchProblem " + spec_.name + ": guess '" + c.guess +
                                "' (expected default or random)");
  }
  const SingleShooting ss(spec_.ocp, spec_.controls, spec_.steps);
  const MultipleShooting ms(spec_.ocp, spec_.controls, spec_.steps);
  Vector v = spec_.single_shooting_guess;
  if (c.guess == "random") {
    internal::Random random(c.seed);
    const Bounds& b = ss.variable_bounds();
    for (int i = 0; i < v.size(); ++i) {
      const double lo = std::isfinite(b.lower[i]) ? b.lower[i] : v[i] - 1.0;
      const double hi = std::isfinite(b.upper[i]) ? b.upper[i] : v[i] + 1.0;
      v[i] = lo + (hi - lo) * random.uniform();
    }
  }
  std::unique_ptr<NlpSolver> solver = spec_.max_iterations > 0
                                          ? backends::make_nlp_solver(c.solver, spec_.max_iterations)
                                          : backends::make_nlp_solver(c.solver);
  SolverResult r;
  Vector z;  // the solution on multiple shooting
  if (uses_multiple_shooting(c.solver)) {
    Vector z0 = ms.from_single_shooting(ss, v);
    if (c.guess == "default" && spec_.node_state_guess.size() > 0) {
      const int nx = spec_.ocp->dimensions().nx;
      for (int k = 0; k <= spec_.steps; ++k) {
        z0.segment(ms.state_index(k), nx) = spec_.node_state_guess.row(k).transpose();
      }
    }
    const MultipleShootingNlp nlp(ms, spec_.num_threads);
    r = solver->solve(nlp, z0);
    z = r.solution;
  } else {
    const SingleShootingNlp nlp(ss);
    r = solver->solve(nlp, v);
    if (r.solution.size() == ss.num_variables()) z = ms.from_single_shooting(ss, r.solution);
  }
  BenchRecord out;
  out.status = to_string(r.status);
  out.usable = is_usable(r.status);
  out.wall_time_s = r.wall_time_s;
  out.cost_evals = r.cost_evals;
  out.grad_evals = r.grad_evals;
  out.iterations = r.iterations;
  out.objective = r.objective;
  if (z.size() == ms.num_variables() && z.allFinite()) {
    MultipleShooting::Workspace ws = ms.make_workspace();
    Vector g(ms.num_constraints());
    ms.constraints(z, g, ws);
    const double violation = std::max(scaled_constraint_violation(ms.constraint_bounds(), g),
                                      scaled_constraint_violation(ms.variable_bounds(), z));
    out.objective = ms.objective(z, ws);
    out.feasible = out.usable && violation <= spec_.feasibility_tolerance;
    out.figures = {{"violation", violation}};
  } else {
    out.figures = {{"violation", std::numeric_limits<double>::infinity()}};
  }
  return out;
}

}  // namespace updraft::studies
