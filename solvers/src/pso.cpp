#include "updraft/solvers/pso.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "updraft/solvers/internal.hpp"

namespace updraft {

using internal::require;

void PsoOptions::validate() const {
  require(num_particles >= 2, "PsoOptions.num_particles", ">= 2", num_particles);
  require(neighbours >= 0, "PsoOptions.neighbours", ">= 0", neighbours);
  require(inertia_start >= 0.0 && std::isfinite(inertia_start), "PsoOptions.inertia_start",
          "finite and >= 0", inertia_start);
  require(inertia_end >= 0.0 && std::isfinite(inertia_end), "PsoOptions.inertia_end",
          "finite and >= 0", inertia_end);
  require(c1 >= 0.0 && std::isfinite(c1), "PsoOptions.c1", "finite and >= 0", c1);
  require(c2 >= 0.0 && std::isfinite(c2), "PsoOptions.c2", "finite and >= 0", c2);
  require(max_iterations >= 0, "PsoOptions.max_iterations", ">= 0", max_iterations);
  require(init_region_fraction > 0.0 && init_region_fraction <= 1.0,
          "PsoOptions.init_region_fraction", "in (0, 1]", init_region_fraction);
  require(velocity_clamp_fraction > 0.0 && velocity_clamp_fraction <= 1.0,
          "PsoOptions.velocity_clamp_fraction", "in (0, 1]", velocity_clamp_fraction);
  require(collapse_tolerance >= 0.0, "PsoOptions.collapse_tolerance", ">= 0", collapse_tolerance);
  require(max_stall_iterations >= 0, "PsoOptions.max_stall_iterations", ">= 0",
          max_stall_iterations);
  require(num_threads >= 0, "PsoOptions.num_threads", ">= 0", num_threads);
}

std::string PsoSolver::check_problem(const BoxProblem& problem) const {
  const Bounds& b = problem.bounds();
  for (int i = 0; i < b.size(); ++i) {
    if (!std::isfinite(b.lower[i]) || !std::isfinite(b.upper[i])) {
      return "particle swarm optimization needs finite bounds; " + problem.variable_name(i) +
             " is unbounded";
    }
  }
  return {};
}

namespace {

// Index of the best value in the ring window around i (ties to the lower index).
int ring_best(const Vector& values, int i, int left, int right) {
  const int n = static_cast<int>(values.size());
  int best = i;
  for (int off = -left; off <= right; ++off) {
    const int j = ((i + off) % n + n) % n;
    if (values[j] < values[best] || (values[j] == values[best] && j < best)) best = j;
  }
  return best;
}

int arg_min(const Vector& values) {
  int best = 0;
  for (int i = 1; i < values.size(); ++i)
    if (values[i] < values[best]) best = i;
  return best;
}

}  // namespace

PsoSearchResult PsoSolver::search(const BoxProblem& problem, const Vector& center,
                                  double center_value, double init_region_fraction,
                                  int max_iterations, std::uint64_t seed, const std::string& phase,
                                  SolveContext& context) const {
  const PsoOptions& o = options_;
  const int n = problem.num_variables();
  const int np = o.num_particles;
  const Vector& lb = problem.bounds().lower;
  const Vector& ub = problem.bounds().upper;
  const Vector width = ub - lb;
  const Vector vmax = o.velocity_clamp_fraction * width;
  const double inf = std::numeric_limits<double>::infinity();

  internal::Random rng(seed);
  internal::ParallelFor pool(internal::resolve_threads(o.num_threads, np));

  // Initial swarm in the T% box around the centre, clipped to the bounds.
  const Vector half = 0.5 * init_region_fraction * width;
  const Vector lo = (center - half).cwiseMax(lb);
  const Vector hi = (center + half).cwiseMin(ub);
  Matrix x(n, np), vel(n, np);
  for (int i = 0; i < np; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == 0) {
        x(j, 0) = center[j];
      } else {
        x(j, i) = std::clamp(lo[j] + rng.uniform() * (hi[j] - lo[j]), lb[j], ub[j]);
      }
      const double target = lo[j] + rng.uniform() * (hi[j] - lo[j]);
      vel(j, i) = 0.5 * (target - x(j, i));
    }
  }

  Vector fitness(np);
  auto evaluate = [&](int first) {
    pool.run(np - first, [&](int k) {
      const int i = first + k;
      const double f = problem.value(x.col(i));
      fitness[i] = std::isnan(f) ? inf : f;
    });
  };
  int first = 0;
  if (std::isfinite(center_value)) {
    fitness[0] = center_value;
    first = 1;
  }
  evaluate(first);

  Matrix pbest = x;
  Vector pbest_value = fitness;
  const bool global = o.neighbours >= np - 1;
  const int left = o.neighbours / 2;
  const int right = o.neighbours - left;
  std::vector<int> lbest(np);
  auto update_lbest = [&] {
    if (global) {
      std::fill(lbest.begin(), lbest.end(), arg_min(pbest_value));
    } else {
      for (int i = 0; i < np; ++i) lbest[i] = ring_best(pbest_value, i, left, right);
    }
  };
  update_lbest();
  int gbest = arg_min(pbest_value);

  PsoSearchResult result;
  auto finish = [&](SolverStatus status, std::string message, int iterations) {
    result.status = status;
    result.message = std::move(message);
    result.best = pbest.col(gbest);
    result.best_value = pbest_value[gbest];
    result.iterations = iterations;
    return result;
  };
  if (!context.report(pbest_value[gbest], std::numeric_limits<double>::quiet_NaN(), phase)) {
    return finish(context.stop_status(), context.stop_message(), 0);
  }

  int stall = 0;
  for (int k = 1; k <= max_iterations; ++k) {
    const double t = max_iterations > 1 ? static_cast<double>(k - 1) / (max_iterations - 1) : 0.0;
    const double w = o.inertia_start + (o.inertia_end - o.inertia_start) * t;
    // Eqs 81-84; random numbers drawn in a fixed order on this thread.
    for (int i = 0; i < np; ++i) {
      const int l = lbest[i];
      for (int j = 0; j < n; ++j) {
        const double r1 = rng.uniform();
        const double r2 = rng.uniform();
        double v = w * vel(j, i) + o.c1 * r1 * (pbest(j, i) - x(j, i)) +
                   o.c2 * r2 * (pbest(j, l) - x(j, i));
        v = std::clamp(v, -vmax[j], vmax[j]);
        const double xn = std::clamp(x(j, i) + v, lb[j], ub[j]);
        vel(j, i) = xn - x(j, i);
        x(j, i) = xn;
      }
    }
    evaluate(0);

    const double previous_best = pbest_value[gbest];
    for (int i = 0; i < np; ++i) {
      if (fitness[i] < pbest_value[i]) {
        pbest_value[i] = fitness[i];
        pbest.col(i) = x.col(i);
      }
    }
    update_lbest();
    gbest = arg_min(pbest_value);
    stall = pbest_value[gbest] < previous_best ? 0 : stall + 1;

    if (!context.report(pbest_value[gbest], std::numeric_limits<double>::quiet_NaN(), phase)) {
      return finish(context.stop_status(), context.stop_message(), k);
    }
    if (o.collapse_tolerance > 0.0) {
      double spread = 0.0;
      for (int i = 0; i < np; ++i)
        for (int j = 0; j < n; ++j)
          if (width[j] > 0.0)
            spread = std::max(spread, std::abs(x(j, i) - pbest(j, gbest)) / width[j]);
      if (spread <= o.collapse_tolerance) {
        std::ostringstream os;
        os << "swarm collapsed (relative spread " << spread << " <= " << o.collapse_tolerance
           << ")";
        return finish(SolverStatus::kConverged, os.str(), k);
      }
    }
    if (o.max_stall_iterations > 0 && stall >= o.max_stall_iterations) {
      return finish(SolverStatus::kStalled,
                    "no improvement for " + std::to_string(stall) + " iterations", k);
    }
  }
  return finish(SolverStatus::kBudgetExhausted,
                "iteration budget of " + std::to_string(max_iterations) + " moves exhausted",
                max_iterations);
}

SolverResult PsoSolver::do_solve(const BoxProblem& problem, const Vector& guess,
                                 SolveContext& context) const {
  PsoSearchResult s =
      search(problem, guess, context.initial_objective(), options_.init_region_fraction,
             options_.max_iterations, options_.seed, "pso", context);
  SolverResult result;
  result.status = s.status;
  result.message = std::move(s.message);
  result.solution = std::move(s.best);
  result.objective = s.best_value;
  result.iterations = s.iterations;
  return result;
}

}  // namespace updraft
