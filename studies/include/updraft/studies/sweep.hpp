#pragma once
// Parameter sweeps over a closed-cycle scenario (`updraft sweep SWEEP.toml`, docs/sweeps.md): the
// sweep file, its cases and their rows, and the row formats of the sweep's output folder
// (sweep.csv, sweep.json, the journal rows.jsonl). Running the cases is the program's (one child
// `updraft solve` per case); this module only describes them.
//
// The sweep file (TOML):
//   base = "S1"                 builtin scenario id, or a scenario file relative to the sweep file
//   solver = "hybrid+sqp"       any `updraft solve --solver` name
//   budget = "fast"             optional: `solve --budget`
//   starts = 1                  optional, >= 1 (default 1): `solve --starts`
//   seed = 1                    optional, an integer >= 0: `solve --seed` of every case
//   case_timeout_s = 120        optional, > 0: wall-time limit of one case
//   [options]                   optional: further `solve` flags, name without "--" = value
//   max-time = 30               (a number, a string, or true for a flag without a value)
//   [vary]                      the swept scenario keys, exactly as `--set` spells them:
//   "wind.0.peak_mps" = [1.3, 1.55, 1.8]                          a list of numbers
//   "wind.0.outer_radius_m" = { from = 35.0, to = 45.0, count = 3 }  a range (or step = ...)
//   "glider.mass_kg" = { from = 1.4, to = 1.7 }                     Latin hypercube, with
//   [latin_hypercube]
//   samples = 8                 >= 1: the samples, all Latin hypercube keys drawn jointly
//   seed = 1                    optional, an integer >= 0 (default 1)
// The cases are the full factorial of the lists and ranges (the first key varying slowest, keys in
// the file's order), times the Latin hypercube samples if there are both. The checks that need a
// scenario or the program's solver names (the base exists, every value applies to it) are the
// program's; everything else is checked here.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace updraft::studies {

// A sweep file that cannot be used; what() is one line "FILE: KEY: why".
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One swept key of the full factorial: its values in order.
struct SweepAxis {
  std::string key;             // a --set key, e.g. "wind.0.peak_mps"
  std::vector<double> values;  // finite, at least one
};

// One Latin hypercube key: sampled in [from, to] (from < to).
struct SweepLhsKey {
  std::string key;
  double from = 0.0, to = 0.0;
};

struct SweepSpec {
  std::string file;           // the sweep file as named (in messages)
  std::string base;           // as written
  std::string base_resolved;  // a builtin id as written, a file path relative to the sweep file's
                              // folder made relative to the working directory (or absolute)
  std::string solver;
  std::string budget;  // "" = solve's default
  int starts = 1;
  std::optional<std::uint64_t> seed;
  // Further solve flags (name without "--", value; "" for a flag without a value), sorted by name.
  std::vector<std::pair<std::string, std::string>> options;
  double case_timeout_s = std::numeric_limits<double>::infinity();  // s; +inf = none
  std::vector<SweepAxis> axes;       // lists and ranges, in the file's order
  std::vector<SweepLhsKey> lhs;      // Latin hypercube keys, in the file's order
  int lhs_samples = 0;               // > 0 iff !lhs.empty()
  std::uint64_t lhs_seed = 1;
  // 16 hexadecimal digits (FNV-1a, 64 bits) of the normalized content: every field above that
  // selects the cases or their solves (not `file`, not case_timeout_s), numbers at round-trip
  // precision. Comments, layout, key order and number spelling do not change it.
  std::string hash;

  // The swept keys: the axes', then the Latin hypercube's.
  std::vector<std::string> parameters() const;
};

// The flag names a sweep's [options] may not set (they are the sweep's own: solver, budget,
// starts, seed, set, out, plot, no-plot, quiet, verbose, help).
const std::vector<std::string>& reserved_sweep_options();

// Parses and checks a sweep file's text. `allowed_options`: the flag names (without "--") that
// [options] may use; empty = any not reserved. Throws SweepError naming `file`, the key and why:
// an unknown key anywhere, a missing base or solver, a value of the wrong type, a non-finite or
// out-of-range number, an empty list, a range with count < 1, from > to, a step <= 0, both count
// and step, a range of one value given as count > 1, a Latin hypercube key without
// [latin_hypercube] samples, or samples without a key, a key swept twice, no key at all.
SweepSpec parse_sweep(const std::string& text, const std::string& file,
                      const std::vector<std::string>& allowed_options = {});
// The file read and parsed; SweepError if it cannot be read.
SweepSpec load_sweep(const std::filesystem::path& path,
                     const std::vector<std::string>& allowed_options = {});

// "c" + 4-digit zero-padded index (more digits past 9999).
std::string sweep_case_id(std::size_t index);

struct SweepCase {
  std::size_t index = 0;
  std::string id;              // sweep_case_id(index)
  std::vector<double> values;  // in SweepSpec::parameters() order
};

// Every case in order: the full factorial of the axes (the first axis slowest), each combined with
// every Latin hypercube sample (the sample index fastest). The samples: for each key, the interval
// split into `samples` strata, one point per stratum uniformly within it, the strata permuted
// independently per key; deterministic in lhs_seed (splitmix64, the same on every platform).
std::vector<SweepCase> sweep_cases(const SweepSpec& spec);

// A number as `--set` and the tables write it: the shortest text that reads back exactly.
std::string sweep_number(double value);
// "key=value" for each parameter of the case: its `solve --set` arguments.
std::vector<std::string> sweep_settings(const SweepSpec& spec, const SweepCase& c);

// One case's outcome: a row of sweep.csv / sweep.json.
struct SweepRow {
  std::string id;              // the case id
  std::size_t index = 0;
  std::vector<double> values;  // the case's parameters
  // The solve's status (result.json, e.g. "CONVERGED"), or "failed" (exited nonzero without a
  // result.json), "crashed", "timed_out", "cancelled".
  std::string status;
  bool feasible = false;
  double gain_m = std::numeric_limits<double>::quiet_NaN();  // NaN = none (null, empty cell)
  double climb_rate_mps = std::numeric_limits<double>::quiet_NaN();
  double tf_s = std::numeric_limits<double>::quiet_NaN();
  double wall_s = 0.0;    // the case's child process, wall seconds
  int best_start = -1;    // the winning start, 0-based (its seed is seed + best_start); -1 = none
  std::string reason;     // one line, "" when the solve ran to a result
  std::string dir;        // "cases/<id>"
  int worker = -1;        // the worker slot or MPI rank that ran it
  std::string host;

  // Completed: a result.json was read (any solve status); failed, crashed, timed-out and cancelled
  // rows are run again on resume.
  bool completed() const;
};

// The row of a case whose child wrote `result` (its result.json).
SweepRow sweep_row_from_result(const SweepCase& c, const nlohmann::json& result);

// The row as one JSON object (layout of sweep.json; non-finite numbers as null), and back. The
// parse throws SweepError on a malformed row.
nlohmann::ordered_json sweep_row_json(const SweepSpec& spec, const SweepRow& row);
SweepRow sweep_row_from_json(const SweepSpec& spec, const nlohmann::json& j);

// sweep.csv: header "case,<parameters>,status,feasible,gain_m,climb_rate_mps,tf_s,wall_s,
// best_start,reason,dir,worker,host", one row per case in case order (missing numbers empty;
// reason quoted as CSV does).
std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows);
// sweep.json: sweep_hash, base, solver, budget, starts, seed, parameters, cases (total), rows.
nlohmann::ordered_json sweep_json(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                                  std::size_t total_cases);

// The journal (rows.jsonl): a header line {"sweep_hash": ..., "parameters": [...]}, then one row
// per line as completed. A later row of a case supersedes an earlier one.
std::string sweep_journal_header(const SweepSpec& spec);
struct SweepJournal {
  std::string hash;               // the header's sweep_hash ("" if there is no header)
  std::vector<SweepRow> rows;     // the latest row of each case, in case order
  std::size_t ignored_lines = 0;  // unparsable lines (a line cut short by a kill)
};
SweepJournal read_sweep_journal(const SweepSpec& spec, const std::string& text);

}  // namespace updraft::studies
