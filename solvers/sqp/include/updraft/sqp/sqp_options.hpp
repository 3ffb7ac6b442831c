#pragma once
// The Riccati SQP's options, statuses and result (riccati_sqp.hpp).

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace updraft::sqp {

struct SqpOptions {
  int max_iterations = 2;            // iterations per solve() (the seed: 2 per control update)
  double line_search_beta = 0.5;     // beta of eq 141, in (0, 1)
  int max_line_search_steps = 30;    // m = 0 .. max - 1
  double bound_tolerance = 1e-6;     // epsilon of eq 124 (control units)
  double min_curvature = 1e-6;       // floor of R + B'SB's Cholesky pivots, of active diagonals
  double gradient_tolerance = 1e-9;  // converged when ||projected gradient||_inf <= this
  // The cost's rounding level, as a multiple of eps * sum_i |l_i| (eps = 2.2e-16, l_i the stage
  // and terminal costs of the current plan). Near a solution the Newton step's predicted decrease
  // -g'du (free components) falls below the cost's rounding noise, and a strict decrease test
  // then passes or fails by the last bits of the arithmetic (measured on M1's horizon problem:
  // noise of +-2.5e-12 = 13 eps sum|l| against a predicted decrease of 1.3e-12 at a projected
  // gradient of 1.8e-5). When the predicted decrease is below this level the full step (alpha =
  // 1) is accepted if its cost exceeds the current one by at most this level; 0: a strict
  // decrease always.
  double rounding_allowance = 100.0;
  // Positive-definite modification (riccati.hpp): R_i + mu I at every node, mu grown from
  // regularization_min by regularization_factor until every R + mu I + B'SB is PD; each iteration
  // starts from the previous mu / regularization_factor.
  double regularization_min = 1e-4;
  double regularization_factor = 10.0;
  int max_regularization_sweeps = 20;
  // 1 or 2. With 2, and a problem offering the two-phase Hessian (StageProblem::
  // make_batch_workspace or make_stage_workspace), the Newton step's stage work is shared with
  // one worker thread: the lambda-free part of the stage derivatives (dynamics_forward_batch or
  // dynamics_forward) and, once a block's co-states are swept, its Hessian contractions run on
  // either thread, and the Riccati sweep follows a block behind; while this thread simulates
  // (rollout(), the line search), the worker computes the dynamics part of the stages already
  // simulated, for the Newton step that follows. The result is the same to the last bit.
  // Otherwise (or with 1) everything runs here.
  int threads = 1;
  // With threads = 2: use the worker only while it is measured to make iterations faster. The
  // solver times its iterations (wall clock) in probes of 2 WorkerProbe::kIterations
  // iterations: a quarter without the worker, half with it, a quarter without again, so that a
  // cost drifting with the flight counts alike on both sides. It keeps the worker if that half
  // took at most 90 % of the time of the other two (WorkerProbe::kMargin, worker_probe.hpp), else
  // runs without it, for the next WorkerProbe::kPeriod iterations (twice as many after each
  // probe that confirms the last verdict, up to 16 times), then probes again. The with-half ends
  // early, and the probe with it, once the worker can no longer win (a stall of a time slice, a
  // slower core). The worker's workspaces are made by a helper thread off this core in the
  // idle scheduling class (their page faults take only time no other thread wants; while another
  // job holds the other core they wait, and so do the probes) and the first probe follows
  // kIterations iterations after that. On a machine where the second core is busy or far (another
  // job, a virtual CPU) the worker then costs only the probes. Without it (false) the worker is
  // always on and the constructor waits for it.
  bool adaptive_threads = true;

  // Throws std::invalid_argument "SqpOptions.<field> must be <requirement>, got <value>".
  void validate() const {
    auto bad = [](const char* f, const char* req, double v) {
      std::ostringstream s;
      s << "SqpOptions." << f << " must be " << req << ", got " << v;
      throw std::invalid_argument(s.str());
    };
    if (max_iterations < 1) bad("max_iterations", ">= 1", max_iterations);
    if (!(line_search_beta > 0.0 && line_search_beta < 1.0))
      bad("line_search_beta", "in (0, 1)", line_search_beta);
    if (max_line_search_steps < 1) bad("max_line_search_steps", ">= 1", max_line_search_steps);
    if (!(bound_tolerance >= 0.0) || !std::isfinite(bound_tolerance))
      bad("bound_tolerance", "finite and >= 0", bound_tolerance);
    if (!(min_curvature > 0.0) || !std::isfinite(min_curvature))
      bad("min_curvature", "finite and > 0", min_curvature);
    if (!(gradient_tolerance >= 0.0)) bad("gradient_tolerance", ">= 0", gradient_tolerance);
    if (!(rounding_allowance >= 0.0) || !std::isfinite(rounding_allowance))
      bad("rounding_allowance", "finite and >= 0", rounding_allowance);
    if (!(regularization_min > 0.0) || !std::isfinite(regularization_min))
      bad("regularization_min", "finite and > 0", regularization_min);
    if (!(regularization_factor > 1.0) || !std::isfinite(regularization_factor))
      bad("regularization_factor", "finite and > 1", regularization_factor);
    if (max_regularization_sweeps < 1)
      bad("max_regularization_sweeps", ">= 1", max_regularization_sweeps);
    if (threads != 1 && threads != 2) bad("threads", "1 or 2", threads);
  }
};

enum class SqpStatus {
  kConverged,         // projected gradient below tolerance: a stationary point
  kMaxIterations,     // the iteration budget is spent; the plan is feasible and improved
  kNoDescent,         // the line search found no cost reduction; the plan is feasible, unchanged
  kInfeasibleStart,   // the initial controls give +inf cost (outside the barrier's domain)
  kNumericalFailure,  // non-finite derivatives or step
};

inline const char* to_string(SqpStatus s) {
  switch (s) {
    case SqpStatus::kConverged:
      return "converged";
    case SqpStatus::kMaxIterations:
      return "max_iterations";
    case SqpStatus::kNoDescent:
      return "no_descent";
    case SqpStatus::kInfeasibleStart:
      return "infeasible_start";
    case SqpStatus::kNumericalFailure:
      return "numerical_failure";
  }
  return "unknown";
}

struct SqpResult {
  SqpStatus status = SqpStatus::kMaxIterations;
  int iterations = 0;
  double initial_cost = 0.0;
  double cost = 0.0;
  double projected_gradient_norm = 0.0;  // ||g||_inf over the free components, last iteration
  double step_norm = 0.0;                // ||du||_inf of the last Newton step
  double last_alpha = 0.0;               // accepted alpha of the last iteration (0: none)
  int cost_evaluations = 0;              // rollouts by the line search
  double regularization = 0.0;           // mu of the PD modification, last iteration
  int riccati_sweeps = 0;                // backward sweeps, last iteration
  int active_bounds = 0;                 // active control components, last iteration
  // Stages whose dynamics forward sweep the worker (threads = 2) computed during the simulation
  // before the last Newton step, instead of that step (0 with one thread).
  int reused_forward_stages = 0;
  // True when the controls are feasible and no worse than at the start: safe to apply.
  bool usable() const {
    return status == SqpStatus::kConverged || status == SqpStatus::kMaxIterations ||
           status == SqpStatus::kNoDescent;
  }
};

}  // namespace updraft::sqp
