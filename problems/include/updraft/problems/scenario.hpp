#pragma once
// Scenario files: the problems of ../shared/spec/MODELS.md sections 4 and 5 (S1, S2, M1, M2, M3)
// and user-written variants, as TOML, with a strict loader and a builder that turns a scenario into
// an Ocp plus a control parameterization and an initial guess for SingleShooting.
//
// Units: SI everywhere (m, s, kg, m/s, rad). Scenario files may give angles in degrees only in keys
// whose name says so (`bank_max_deg`, `psi0_deg`, `rates_deg_s`, ...); the loaded Scenario holds
// radians. A file states every physical and numerical key, or names a builtin as its base
// (`base = "S1"`) and states the keys it changes. The file format (every key, its unit, the merge
// with a base) is documented at the top of problems/src/scenario.cpp and by the builtin files in
// problems/scenarios/.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "updraft/core/control_parameterization.hpp"
#include "updraft/core/ocp.hpp"
#include "updraft/problems/glider.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft {

// A scenario that cannot be loaded. what() is one line: "<file>: <key path>: <problem>, got
// <value>" (or "<file>:<line>:<column>: <TOML syntax error>").
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ScenarioKind { kClosedCycle, kRecedingHorizon };

// "closed_cycle" / "receding_horizon".
std::string to_string(ScenarioKind kind);
std::string to_string(CycleObjective objective);

// The largest sizes a scenario file may ask for, checked before anything is allocated: RK4 steps
// of a cycle or horizon, and segments of one control channel. Beyond them the transcriptions'
// sizes (and the memory they imply) stop being sensible on any machine this runs on.
inline constexpr int kMaxSteps = 20000;
inline constexpr int kMaxControlSegments = 10000;

// Closed-cycle problem of MODELS.md section 4.
struct ClosedCycleSpec {
  double heading_change_rad = 0.0;  // psi(tf) - psi(0)
  CycleObjective objective = CycleObjective::kAltitudeGain;
  int steps = 200;                           // RK4 steps per cycle
  std::vector<ControlChannelSpec> channels;  // [phi, CL]
  Bounds initial_state_bounds;               // x(0) box, 6 states (SI, rad)
  double tf_min_s = 2.0;
  double tf_max_s = 20.0;
  // Initial guess: full initial state, cycle time and control parameters theta (laid out as by
  // ControlParameterization: channel by channel, Hermite node by node [value, rate (1/s)]).
  Vector guess_x0;
  double guess_tf_s = 0.0;
  Vector guess_theta;
};

// Receding-horizon problem of MODELS.md section 5.
struct RecedingHorizonSpec {
  double horizon_s = 10.0;
  double update_interval_s = 0.05;
  int steps = 200;  // RK4 steps per horizon; horizon_s == steps * update_interval_s
  double duration_s = 60.0;
  Vector start_state;  // 6 states (SI, rad)
  // Stage cost in energy height (m): potential_weight (h0 - h_i) + kinetic_weight (V0^2 - V_i^2)/2g
  // + core_distance_weight_per_m2 * (squared horizontal distance to the first thermal's centre)
  // + 0.5 du' diag(rate_weight) du, du = u_i - u_{i-1} per update (phi in rad, CL),
  // - barrier_weight * [log(V - V_min) + log(V_max - V)]
  // + the rate bounds' boundary function, weight rate_barrier_weight.
  double potential_weight = 1.0;
  double kinetic_weight = 1.0;
  double core_distance_weight_per_m2 = 0.0;
  Eigen::Vector2d rate_weight = Eigen::Vector2d::Zero();     // [m/rad^2, m]
  double barrier_weight = 0.0;                               // m
  // Weight c_r (m) of the boundary function (eq 142) that holds the [bounds] rate bounds on every
  // plan's control steps (receding_horizon.hpp).
  double rate_barrier_weight = 0.01;
  Eigen::Vector2d guess_controls = Eigen::Vector2d::Zero();  // constant [phi (rad), CL]
  // Wind smoothing (m) of the controller's internal model only (MODELS.md section 3's blends of
  // the thermal cut-off and the gradient clamps; the plant always flies the scenario's wind). The
  // exact model's kinks stall the SQP line search (no descent along a Newton direction). 0 = the
  // model's wind is the scenario's.
  double model_wind_smoothing_m = 0.0;
};

struct Scenario {
  std::string id;
  std::string description;
  std::string source;  // file path, or "builtin:S1"
  // The builtin the file names as `base = "S1"` ("" = none: the file states every key). Keys the
  // file does not state are the base's (except id and description).
  std::string base;
  // Paths of the values taken from the base ("glider.cd0", "wind.components": an array counts as
  // one value), in key order; empty without a base.
  std::vector<std::string> inherited_keys;
  // One line, set when a closed cycle with a base changes the base's glider or wind but keeps (part
  // of) its guess, which is not re-trimmed; "" otherwise. describe() prints it, and simulate and
  // solve on stderr.
  std::string guess_note;
  ScenarioKind kind = ScenarioKind::kClosedCycle;
  GliderParameters glider;
  WindField wind;
  double smoothing_m = 0.0;  // applied to every wind component; 0 = exact model

  Bounds control_bounds;       // [phi (rad), CL]
  Bounds control_rate_bounds;  // [phidot (rad/s), CLdot (1/s)]
  double airspeed_min_mps = 3.0;
  double airspeed_max_mps = 30.0;

  ClosedCycleSpec closed_cycle;          // kind == kClosedCycle
  RecedingHorizonSpec receding_horizon;  // kind == kRecedingHorizon
};

// "S1", "S2", "M1", "M2", "M3".
std::vector<std::string> builtin_scenario_ids();
// The TOML text of a builtin scenario (embedded at build time); throws ScenarioError if unknown.
const std::string& builtin_scenario_text(const std::string& id);

// The largest input file the toolkit reads (scenario file, --guess result.json, plot input).
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{16} << 20;

// The text of an input file: `path` must name a regular file (symlinks followed) of at most
// kMaxInputFileBytes, else ScenarioError "<path>: not a regular file (a <kind> must be ...)",
// "<path>: <kind> too large (...)", "<path>: cannot open <kind> (no such file)"; a device such as
// /dev/zero or a FIFO is refused without reading. `kind` names the file in messages
// ("scenario file").
std::string read_input_file(const std::string& path, const std::string& kind);

// An id of builtin_scenario_ids() (case-sensitive) loads the builtin; anything else is a file path,
// which must name a regular file (symlinks followed) of at most kMaxInputFileBytes: a directory,
// FIFO or device (e.g. /dev/zero) or a larger file is refused with ScenarioError.
Scenario load_scenario(const std::string& id_or_path);
// Parses and validates; source_name is used in error messages and stored as Scenario::source.
Scenario parse_scenario(const std::string& toml_text, const std::string& source_name);

// Multi-line human-readable description of every resolved parameter (SI), including derived ones.
std::string describe(const Scenario& scenario);

// A scenario as an Ocp and the pieces SingleShooting needs.
struct ScenarioProblem {
  std::shared_ptr<const Ocp> ocp;
  ControlParameterization controls;
  int steps = 0;
  Vector guess;  // decision vector for SingleShooting(ocp, controls, steps)
};

// Closed cycle: ClosedCycleOcp with the scenario's bounds and guess. Receding horizon (until the
// real receding-horizon problem lands): the same model over one horizon, tf fixed = horizon_s, x0
// fixed at the start state, piecewise-constant controls with `steps` segments, heading change 0.
ScenarioProblem build_problem(const Scenario& scenario);

}  // namespace updraft
