#pragma once
// The trajectory library: the feasible optima of a parameter sweep (`updraft sweep`, layout in
// docs/trajectory_library.md), indexed by the swept scenario parameters, and the warm start of a
// new closed-cycle solve from the nearest of them.
//
//   build_library(SWEEP)   reads SWEEP/sweep.json and each feasible case's result.json, writes
//                          SWEEP/library/index.json and one SWEEP/library/<case>.json per case
//   load_library(DIR)      reads and validates a library folder (or a sweep folder holding one)
//   nearest_cases          the k nearest cases by scaled distance
//   interpolation_weights  inverse-distance weights (exact at a case)
//   blend_cases            the weighted blend of cases in normalized time tau = t / tf
//   case_guess             a case (or blend) as the decision vector of a scenario's problem
//   library_warm_start     the candidates for a scenario (each neighbour, the blend), evaluated on
//                          its problem, and the best of them
//   warm_start_schedule    the order in which a sweep solves its cases so that each can start
//                          from solved neighbours
//
// Distances: d(a, b) = sqrt(sum_i ((a_i - b_i) / s_i)^2) with s_i the parameter's scale (the
// swept range of parameter i over every case of the sweep; |value|, or 1 for 0, when the
// parameter takes one value). Units: those of the scenario keys (SI, radians).

#include <stdexcept>
#include <string>
#include <vector>

#include "updraft/core/control_parameterization.hpp"
#include "updraft/core/ocp.hpp"
#include "updraft/problems/closed_cycle.hpp"
#include "updraft/problems/scenario.hpp"

namespace updraft::studies {

// The format version written into index.json and each case file; load_library takes this one.
inline constexpr int kTrajectoryLibraryVersion = 1;

// Bad library files or arguments: one line naming the file and the field.
class LibraryError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// One control channel of the transcription a case was solved on.
struct LibraryControlChannel {
  std::string name;  // the OCP's control name, e.g. "phi"
  ControlKind kind = ControlKind::kConstant;
  int segments = 1;
  bool periodic = false;
};

// One feasible optimum of the sweep.
struct LibraryCase {
  std::string id;                  // the sweep's case id, e.g. "c0007" (or "blend")
  std::vector<double> parameters;  // in TrajectoryLibrary::parameter_names order
  double gain_m = 0.0;             // altitude gain of the case's solve (m)
  double tf_s = 0.0;               // cycle time (s)
  std::string file;                // the case file, relative to the library folder
  // The transcription: single shooting on `steps` RK4 steps with these control channels; the
  // decision vector v = [x0 (free part), theta, p (free part), tf] of the solve (names as
  // ShootingLayout::names), theta at [theta_offset, theta_offset + num_theta).
  int steps = 0;
  std::vector<LibraryControlChannel> controls;
  std::vector<std::string> decision_names;
  Vector decision;
  int theta_offset = 0;
  int num_theta = 0;
  Vector x0;  // the full initial state
  Vector p;   // the full static parameters
  // The trajectory on the steps + 1 nodes: tau = t / tf in [0, 1], states (rows: nodes, columns:
  // state_names) and the controls in force (columns: the channels' names).
  std::vector<std::string> state_names;
  Vector tau;
  Matrix states;
  Matrix control_values;
};

struct TrajectoryLibrary {
  int version = kTrajectoryLibraryVersion;
  std::string dir;                           // the library folder it was loaded from or written to
  std::string base;                          // the sweep's base scenario (builtin id or file)
  std::string solver;                        // the sweep's solver
  std::vector<std::string> parameter_names;  // scenario keys, as --set spells them
  std::vector<double> scales;                // > 0, one per parameter
  std::vector<LibraryCase> cases;            // in the sweep's case order
};

// Reads DIR/sweep.json (docs/trajectory_library.md: base, solver, parameters, rows with case,
// parameters, status, feasible, gain_m, tf_s, dir) and, for each feasible row, its
// DIR/<dir>/result.json ("solution": the decision vector); rebuilds the case's problem from the
// base scenario with the row's parameters applied (control::apply_plant_setting), re-simulates the
// decision vector on it and writes DIR/library/index.json and DIR/library/<case>.json. The folder
// is written whole or not at all (a temporary folder renamed over the old library). Throws
// LibraryError naming the file and field (no feasible case, a missing or malformed file, a
// solution of the wrong size).
TrajectoryLibrary build_library(const std::string& sweep_dir);

// Reads a library folder (DIR/index.json), or the library of a sweep folder (DIR/library/), with
// strict validation: format and version, the parameter names and scales (finite, > 0), every
// case's entry and file (same parameters, finite numbers, sizes that agree, the same
// transcription in every case). Throws LibraryError "<file>: <field>: <why>" (one line).
TrajectoryLibrary load_library(const std::string& dir);

struct Neighbour {
  int index = 0;          // into TrajectoryLibrary::cases
  double distance = 0.0;  // scaled distance to the query
};

// Scaled distances that agree to this count as equal (ties), whatever the rounding of the
// parameter values.
inline constexpr double kDistanceTieTolerance = 1e-12;

// The min(k, cases) cases nearest to `query` (one value per parameter) by scaled distance,
// nearest first; equal distances (kDistanceTieTolerance) in the library's case order. Throws
// LibraryError for k < 1, an empty library or a query of the wrong size or with non-finite values.
std::vector<Neighbour> nearest_cases(const TrajectoryLibrary& library,
                                     const std::vector<double>& query, int k);

// Distances closer than this are an exact match (the query is that case).
inline constexpr double kExactMatchDistance = 1e-9;

// Inverse-distance weights w_i = d_i^-power / sum_j d_j^-power of the neighbours (sum 1); a
// neighbour within kExactMatchDistance takes weight 1 (the first such) and the others 0.
std::vector<double> interpolation_weights(const std::vector<Neighbour>& neighbours,
                                          double power = 2.0);

// Piecewise-linear interpolation of (from, values) at the points `to` (from strictly
// increasing; outside [from.front(), from.back()] the end values).
Vector resample(const Vector& from, const Vector& values, const Vector& to);

// The weighted blend of cases (weights sum 1, same transcription): parameters, gain, tf, x0 and p
// blended linearly; the decision vector entry by entry (the control values node by node in
// normalized time; the Hermite rates, in units per second, as du/dtau = rate * tf and divided by
// the blended tf); the states and controls on the first case's tau grid, each case's resampled
// there in normalized time. id "blend".
LibraryCase blend_cases(const std::vector<const LibraryCase*>& cases,
                        const std::vector<double>& weights);

// The case as a decision vector of single shooting on `problem`: the case's own vector when the
// layout (names) and control channels are the problem's; otherwise resampled: x0, p and tf taken
// over, each control channel of the problem set from the case's control history in normalized
// time (a constant channel: its mean; piecewise constant: the value at each interval's midpoint;
// Hermite: value and rate at each node). Clipped to the problem's variable bounds. Throws
// LibraryError when the state, control or parameter counts differ.
Vector case_guess(const LibraryCase& c, const ScenarioProblem& problem);

// The values of the library's parameters in `scenario` (its glider and wind, as --set reads
// them). Throws LibraryError naming the parameter when it is not a key of the scenario.
std::vector<double> scenario_parameters(const TrajectoryLibrary& library, const Scenario& scenario);

struct LibraryWarmStartOptions {
  int neighbours = 4;  // k nearest cases, >= 1
  double power = 2.0;  // inverse-distance power, > 0
  // Throws LibraryError "LibraryWarmStartOptions.<field> must be ..., got <v>".
  void validate() const;
};

// One candidate guess, evaluated on the new problem (exact model).
struct LibraryCandidate {
  std::string name;  // a case id, or "blend"
  Vector guess;      // decision vector of the problem
  CycleAnalysis analysis;
};

struct LibraryWarmStart {
  std::vector<double> query;          // the scenario's parameter values
  std::vector<Neighbour> neighbours;  // nearest first
  std::vector<double> weights;        // interpolation_weights of the neighbours
  bool resampled = false;             // the library's transcription is not the problem's
  std::vector<LibraryCandidate>
      candidates;  // the blend (when two or more weights > 0), then each neighbour
  int chosen = 0;  // into candidates: the best-evaluated (choose_candidate)
  // Every distinct candidate (into candidates), best-ranked first (rank_candidates; a candidate
  // whose guess equals a better-ranked one's entry by entry is left out); ranking[0] == chosen.
  std::vector<int> ranking;
};

// Candidates this close to the closest to closure count as closing alike.
inline constexpr double kNearClosureFactor = 10.0;

// The best of the candidates' evaluations (an index; the earlier on a tie): if any is feasible on
// the exact model, the feasible one with the highest gain; otherwise, among those whose largest
// closure ratio is at most kNearClosureFactor times the smallest, the highest gain (so a
// neighbour of another, poorer cycle family that happens to close better does not win over
// neighbours of the family the query is in). Throws LibraryError for none.
int choose_candidate(const std::vector<CycleAnalysis>& candidates);

// Every candidate (indices), best first: choose_candidate of all, then choose_candidate of those
// left, and so on (so the first is choose_candidate's; each later one the best of the rest by the
// same rule). Throws LibraryError for none.
std::vector<int> rank_candidates(const std::vector<CycleAnalysis>& candidates);

// The warm start of `scenario` (a closed cycle) from the library: its parameter values, the
// nearest cases, their blend, every candidate evaluated on the scenario's problem and the best
// (choose_candidate), and the distinct candidates ranked (rank_candidates). Throws LibraryError
// (parameters not in the scenario, an empty library, options out of range).
LibraryWarmStart library_warm_start(const TrajectoryLibrary& library, const Scenario& scenario,
                                    const LibraryWarmStartOptions& options = {});

// --- the order of a warm-started sweep ---

struct WarmStartScheduleOptions {
  // Cases solved cold first: chosen by farthest-point sampling over the scaled parameters (the
  // first case, then repeatedly the case farthest from those chosen; ties in case order).
  // 0 = ceil(cases / 8).
  int cold_cases = 0;
  // Cases per wave at most (0 = no cap): e.g. the number of workers.
  int wave_size = 0;
  // A wave takes the unsolved cases whose distance to the nearest solved case is at most reach
  // times the smallest such distance, nearest first. >= 1.
  double reach = 1.5;
  void validate() const;  // throws LibraryError naming the field
};

struct WarmStartSchedule {
  std::vector<int> cold;                // case indices solved cold, in this order
  std::vector<std::vector<int>> waves;  // then wave by wave, each warm-started from every case
                                        // solved before the wave
};

// The schedule of `points` (one parameter vector per case, all of scales.size() values) with
// the scales of the distance. Every case appears exactly once. Throws LibraryError on sizes that
// disagree, non-finite values or scales <= 0.
WarmStartSchedule warm_start_schedule(const std::vector<std::vector<double>>& points,
                                      const std::vector<double>& scales,
                                      const WarmStartScheduleOptions& options = {});

}  // namespace updraft::studies
