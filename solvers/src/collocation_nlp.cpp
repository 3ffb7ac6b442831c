#include "updraft/solvers/collocation_nlp.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "updraft/core/compressed_hermite_simpson.hpp"
#include "updraft/solvers/nlp_scaling.hpp"

namespace updraft {

void MeshRefinementOptions::validate() const {
  auto fail = [](const char* field, const char* rule, double v) {
    std::ostringstream os;
    os << "MeshRefinementOptions." << field << " must be " << rule << ", got " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(tolerance) && tolerance > 0.0))
    fail("tolerance", "finite and > 0", tolerance);
  if (max_refinements < 0) fail("max_refinements", ">= 0", max_refinements);
  if (max_intervals < 1) fail("max_intervals", ">= 1", max_intervals);
  if (max_split < 2) fail("max_split", ">= 2", max_split);
  if (!(std::isfinite(objective_tolerance) && objective_tolerance >= 0.0))
    fail("objective_tolerance", "finite and >= 0", objective_tolerance);
  integration.validate();
}

std::string MeshRefinementResult::brief_report() const {
  std::ostringstream os;
  os << (collocation ? to_string(collocation->method()) : std::string("collocation")) << ", "
     << history.size() << (history.size() == 1 ? " mesh" : " meshes");
  if (!history.empty())
    os << " (" << history.front().intervals << " -> " << history.back().intervals << " intervals)";
  os << ": " << to_string(result.status);
  if (std::isfinite(result.objective)) {
    os << ", objective = " << result.objective;
  } else {
    os << ", no objective";  // the last mesh's solve returned no point
  }
  os << ", max error " << max_error
     << (mesh_converged ? " (mesh converged)" : " (mesh NOT converged)");
  if (!message.empty()) os << "; " << message;
  return os.str();
}

namespace {

// Every interval split in two equal halves (Radau: each half keeps its interval's points).
CollocationMesh halved(const CollocationMesh& mesh) {
  CollocationMesh out;
  out.breaks.push_back(mesh.breaks.front());
  for (int k = 0; k < mesh.intervals(); ++k) {
    out.breaks.push_back(0.5 * (mesh.breaks[k] + mesh.breaks[k + 1]));
    out.breaks.push_back(mesh.breaks[k + 1]);
    if (!mesh.points.empty()) out.points.insert(out.points.end(), 2, mesh.points[k]);
  }
  return out;
}

// The same transcription on the next mesh, and the free-control collocation it solves.
std::shared_ptr<const Collocation> on_mesh(const Collocation& c, CollocationMesh mesh) {
  return std::make_shared<const Collocation>(c.ocp_ptr(), c.method(), std::move(mesh), c.options());
}
std::shared_ptr<const ParameterizedCollocation> on_mesh(const ParameterizedCollocation& c,
                                                        CollocationMesh mesh) {
  return std::make_shared<const ParameterizedCollocation>(c.with_mesh(std::move(mesh)));
}
void keep(const std::shared_ptr<const Collocation>& c, MeshRefinementResult& out) {
  out.collocation = c;
}
void keep(const std::shared_ptr<const ParameterizedCollocation>& c, MeshRefinementResult& out) {
  out.parameterized = c;
  out.collocation = std::shared_ptr<const Collocation>(c, &c->base());
}

// One mesh's solve in the compressed form: its solution and constraint multipliers mapped back
// to the separated form (the midpoint states and the interpolation rows' multipliers
// reconstructed); the other fields as the solver returned them.
template <class Transcription>
SolverResult solve_compressed(const NlpSolver& solver, const Transcription& separated,
                              const Vector& z, int& variables) {
  const CompressedHermiteSimpson<Transcription> compressed(separated);
  variables = compressed.num_variables();
  BasicCollocationNlp<CompressedHermiteSimpson<Transcription>> nlp(compressed);
  SolverResult r = solve_scaled(solver, nlp, compressed.scaling(), compressed.compress(z));
  if (r.solution.size() == compressed.num_variables()) {
    if (r.constraint_multipliers.size() == compressed.num_constraints())
      r.constraint_multipliers =
          compressed.separated_multipliers(r.solution, 1.0, r.constraint_multipliers);
    r.solution = compressed.expand(r.solution);
  }
  return r;
}

void check_compressed(const Collocation& c) {
  if (c.method() != CollocationMethod::kHermiteSimpson)
    throw std::invalid_argument(
        "MeshRefinementOptions.compressed applies to hermite-simpson only, got " +
        to_string(c.method()));
  if (c.options().scaling.mode != ScalingMode::kNone)
    throw std::invalid_argument(
        "MeshRefinementOptions.compressed applies to an unscaled collocation (scaling none)");
}

template <class Transcription>
MeshRefinementResult refine(const Transcription& initial, const Vector& z0, const NlpSolver& solver,
                            const MeshRefinementOptions& options) {
  MeshRefinementResult out;
  auto current = std::make_shared<const Transcription>(initial);
  Vector z = z0;
  for (int round = 0;; ++round) {
    const auto start = std::chrono::steady_clock::now();
    int variables = current->num_variables();
    SolverResult r;
    if (options.compressed) {
      r = solve_compressed(solver, *current, z, variables);
    } else {
      BasicCollocationNlp<Transcription> nlp(*current);
      r = solve_scaled(solver, nlp, current->scaling(), z);
    }
    MeshIteration it;
    it.intervals = current->intervals();
    it.variables = variables;
    it.status = r.status;
    it.objective = r.objective;
    it.iterations = r.iterations;
    out.result = std::move(r);
    keep(current, out);
    if (!is_usable(out.result.status)) {
      it.wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      out.history.push_back(it);
      out.max_error = std::numeric_limits<double>::infinity();
      out.message = "the solve on mesh " + std::to_string(round + 1) + " is not usable";
      return out;
    }
    z = out.result.solution;
    const MeshErrorEstimate est = current->estimate_error(z, options.integration);
    it.max_error = est.max_error;
    it.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.history.push_back(it);
    out.max_error = est.max_error;
    const bool error_ok = est.ok && est.max_error <= options.tolerance;
    const double change =
        out.history.size() < 2
            ? std::numeric_limits<double>::infinity()
            : std::abs(it.objective - out.history[out.history.size() - 2].objective) /
                  std::max(1.0, std::abs(it.objective));
    const bool objective_ok =
        options.objective_tolerance == 0.0 || change <= options.objective_tolerance;
    out.mesh_converged = error_ok && objective_ok;
    if (out.mesh_converged) {
      std::ostringstream os;
      os << "error below the tolerance " << options.tolerance;
      if (options.objective_tolerance > 0.0) os << ", objective change " << change;
      out.message = os.str();
      return out;
    }
    if (!est.ok) {
      out.message = "error estimate failed: " + est.message;
      return out;
    }
    if (round >= options.max_refinements) {
      out.message = "max_refinements (" + std::to_string(options.max_refinements) + ") reached";
      return out;
    }
    // The estimate is met but the objective has not settled: halve every interval.
    CollocationMesh next = error_ok
                               ? halved(current->mesh())
                               : current->refined_mesh(est, options.tolerance, options.max_split);
    if (next.intervals() > options.max_intervals) {
      out.message = "the next mesh would have " + std::to_string(next.intervals()) +
                    " intervals, above max_intervals (" + std::to_string(options.max_intervals) +
                    ")";
      return out;
    }
    auto refined = on_mesh(*current, std::move(next));
    z = refined->interpolate_from(*current, z);
    current = std::move(refined);
  }
}

}  // namespace

MeshRefinementResult solve_with_mesh_refinement(const Collocation& initial, const Vector& z0,
                                                const NlpSolver& solver,
                                                const MeshRefinementOptions& options) {
  options.validate();
  if (options.compressed) check_compressed(initial);
  MeshRefinementResult out = refine(initial, z0, solver, options);
  const SolverResult& r = out.result;
  // Only read out: the backends' multipliers of the last mesh's NLP (none from a backend that
  // does not report them, nor from an unusable solve).
  if (is_usable(r.status) && r.constraint_multipliers.size() == out.collocation->num_constraints())
    out.multipliers = recover_multipliers(*out.collocation, r.solution, r.constraint_multipliers);
  return out;
}

MeshRefinementResult solve_with_mesh_refinement(const ParameterizedCollocation& initial,
                                                const Vector& z0, const NlpSolver& solver,
                                                const MeshRefinementOptions& options) {
  options.validate();
  if (options.compressed) check_compressed(initial.base());
  MeshRefinementResult out = refine(initial, z0, solver, options);
  const SolverResult& r = out.result;
  const ParameterizedCollocation& last = *out.parameterized;
  if (is_usable(r.status) && r.constraint_multipliers.size() == last.num_constraints())
    out.multipliers = recover_multipliers(last.base(), last.to_base(r.solution),
                                          last.base_multipliers(r.constraint_multipliers));
  return out;
}

}  // namespace updraft
