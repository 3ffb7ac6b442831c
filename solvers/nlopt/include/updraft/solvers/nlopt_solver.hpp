#pragma once
// NLopt (S. G. Johnson, https://github.com/stevengj/nlopt) as an NlpSolver; the algorithm is
// chosen by name. Target updraft::nlopt; this header includes no NLopt header.
//
//   name      NLopt algorithm        constraints g            bounds           derivatives
//   slsqp     NLOPT_LD_SLSQP         equality + inequality     any              gradient
//   mma       NLOPT_LD_MMA           inequality only           any              gradient
//   ccsaq     NLOPT_LD_CCSAQ         inequality only           any              gradient
//   lbfgs     NLOPT_LD_LBFGS         none (m == 0: use it on   any              gradient
//                                    a penalized box form)
//   cobyla    NLOPT_LN_COBYLA        equality + inequality     any              none
//   bobyqa    NLOPT_LN_BOBYQA        none                      any              none
//   isres     NLOPT_GN_ISRES         equality + inequality     finite           none
//   crs2      NLOPT_GN_CRS2_LM       none                      finite           none
//   direct    NLOPT_GN_DIRECT_L      none                      finite           none
//   mlsl      NLOPT_G_MLSL_LDS       none                      finite           local method's
//             + local_algorithm (any local name above without constraints, default lbfgs)
// A row with cl == cu is an equality c - cu = 0; otherwise each finite side is an inequality
// (c - cu <= 0, cl - c <= 0), all with tolerance constraint_tolerance. Unsupported constraint
// kinds or infinite bounds for a global method -> kInvalidProblem, naming the algorithm.
//
// Status mapping (nlopt_result; the raw code and name are in backend_status(_name)):
//   SUCCESS, STOPVAL_REACHED, FTOL_REACHED, XTOL_REACHED -> kConverged; MAXEVAL_REACHED ->
//   kBudgetExhausted; MAXTIME_REACHED -> kTimeLimitReached; ROUNDOFF_LIMITED -> kStalled;
//   FORCED_STOP -> kEvaluationError if a problem callback threw (the exception is caught, the
//   message kept, and nlopt::forced_stop raised), else kUserStopped / kTimeLimitReached (progress
//   callback or wall time); FAILURE, OUT_OF_MEMORY -> kBackendError; INVALID_ARGS ->
//   kInvalidProblem. As for every NlpSolver, usable => the point passes the one feasibility
//   verdict, CommonOptions::feasibility_tolerance (scaled; see nlp.hpp), else kInfeasible;
//   constraint_tolerance only steers NLopt.
//
// Progress: one history record per objective evaluation. NLopt is re-entrant; an NloptSolver may
// be used from several threads on different problems.

#include <cstdint>
#include <string>
#include <vector>

#include "updraft/solvers/nlp.hpp"

namespace updraft {

struct NloptOptions {
  std::string algorithm = "slsqp";        // one of nlopt_algorithm_names()
  std::string local_algorithm = "lbfgs";  // mlsl only: a local, bound-only algorithm
  double relative_tolerance = 1e-10;      // ftol_rel on f, >= 0
  double absolute_tolerance = 0.0;        // ftol_abs on f, >= 0
  double x_relative_tolerance = 1e-10;    // xtol_rel on x, >= 0
  double constraint_tolerance = 1e-8;     // per-row tolerance on g handed to NLopt, > 0 (SLSQP
                                          // and COBYLA meet it roughly: violations of 1e-8 to
                                          // 2e-7 were measured); not the verdict (that is
                                          // CommonOptions::feasibility_tolerance)
  int max_evaluations = 20000;            // objective evaluations, >= 1
  int population = 0;                     // isres/crs2/mlsl; 0 = NLopt's default, >= 0
  std::uint64_t seed = 42;                // stochastic methods (nlopt_srand; process-wide)
  int local_max_evaluations = 2000;       // mlsl's local searches, >= 1

  // Throws std::invalid_argument, e.g. "NloptOptions.algorithm must be one of slsqp, ..., got x".
  void validate() const;
};

// The accepted algorithm names, in the order of the table above.
const std::vector<std::string>& nlopt_algorithm_names();

class NloptSolver : public NlpSolver {
 public:
  explicit NloptSolver(NloptOptions options = {}) : options_(std::move(options)) {}

  // "nlopt:<algorithm>".
  std::string name() const override { return "nlopt:" + options_.algorithm; }
  const NloptOptions& options() const { return options_; }
  NloptOptions& mutable_options() { return options_; }

  void validate_options() const override { options_.validate(); }
  std::string check_nlp_problem(const NlpProblem& problem) const override;

 protected:
  SolverResult do_solve_nlp(const NlpProblem& problem, const Vector& guess,
                            NlpSolveContext& context) const override;

 private:
  NloptOptions options_;
};

}  // namespace updraft
