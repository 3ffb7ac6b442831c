// updraft reference [list | NAME... | all] [--transcription LIST] [--solver LIST] [--out DIR]
//                    [--option BACKEND.NAME=VALUE ...] [--quiet|--verbose]: the reference
// catalogue solved by the chosen
// transcriptions and NLP backends, each checked against its published optimum. Writes
// DIR/reference.json (default DIR names the problems, transcriptions and solvers, then a hash of
// the --mesh-tolerance, --steps, --intervals and --option values given: output_folder.hpp), each
// run with its iteration history ("iterations").

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "common_flags.hpp"
#include "interrupt.hpp"
#include "multipliers_output.hpp"
#include "output.hpp"
#include "output_folder.hpp"
#include "progress.hpp"
#include "updraft/problems/reference/catalogue.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/studies/reference_runs.hpp"

namespace updraft::cli {
namespace {

struct ReferenceArgs {
  std::vector<std::string> names;
  std::vector<std::string> transcriptions = {"ms", "hermite-simpson"};
  std::vector<std::string> solvers = {"ipopt", "sqp"};
  double mesh_tolerance = 1e-6;
  int steps = 100;
  int intervals = 20;
  std::vector<std::string> backend_options;
  std::string scaling = "none";
  std::string out;
  const CLI::App* command = nullptr;
};

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const std::string& item : items) s += (s.empty() ? "" : ",") + item;
  return s;
}

// out/reference-<problems>-<transcriptions>-<solvers>[-<hash of the other settings given>].
std::string default_out(const ReferenceArgs& args) {
  std::string name = fmt::format("reference-{}-{}-{}", joined(args.names),
                                 joined(args.transcriptions), joined(args.solvers));
  return default_output_dir(
      name, given_option_values(*args.command, {"--mesh-tolerance", "--steps", "--intervals",
                                                "--option", "--scaling"}));
}

std::string known_names(const std::vector<reference::ReferenceProblem>& all) {
  std::string s;
  for (const auto& p : all) s += (s.empty() ? "" : ", ") + p.name;
  return s;
}

int run_reference_command(const ReferenceArgs& args) {
  if (args.steps < 1 || args.steps > 100000)
    throw UsageError("reference: --steps must be in 1..100000, got " + std::to_string(args.steps));
  if (args.intervals < 1 || args.intervals > 100000)
    throw UsageError("reference: --intervals must be in 1..100000, got " +
                     std::to_string(args.intervals));
  const std::vector<reference::ReferenceProblem> all = reference::catalogue(args.steps);
  if (args.names.empty() || (args.names.size() == 1 && args.names[0] == "list")) {
    for (const auto& p : all)
      fmt::print("{:<20} J* = {:<14.10g} {} ({})\n", p.name, p.reference_objective,
                 p.reference_kind, p.source);
    return kExitOk;
  }
  std::vector<const reference::ReferenceProblem*> chosen;
  for (const std::string& name : args.names) {
    if (name == "all") {
      for (const auto& p : all) chosen.push_back(&p);
      continue;
    }
    auto it = std::find_if(all.begin(), all.end(), [&](const auto& p) { return p.name == name; });
    if (it == all.end())
      throw UsageError("reference: unknown problem '" + name + "' (expected list, all or one of " +
                       known_names(all) + ")");
    chosen.push_back(&*it);
  }
  const std::vector<std::string> known = studies::reference_transcriptions();
  for (const std::string& t : args.transcriptions)
    if (std::find(known.begin(), known.end(), t) == known.end())
      throw UsageError("reference: --transcription: unknown '" + t +
                       "' (expected ms, trapezoidal, hermite-simpson or radau)");
  for (const std::string& s : args.solvers)
    if (!backends::is_nlp_solver(s))
      throw UsageError("reference: --solver: '" + s +
                       "' is not an NLP backend (expected ipopt, sqp or nlopt:<algorithm>)");
  studies::ReferenceRunOptions options;
  options.backend_options = parse_backend_option_flags(args.backend_options);
  options.callback = [](const IterationRecord& r) {
    print_iteration(r);
    return true;
  };
  options.mesh_tolerance = args.mesh_tolerance;
  options.initial_intervals = args.intervals;
  try {
    options.scaling = parse_scaling_mode(args.scaling);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("reference: --scaling: ") + e.what());
  }
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("reference: --mesh-tolerance: ") + e.what());
  }
  const std::string out = args.out.empty() ? default_out(args) : args.out;
  check_output_dir(out, "--out");

  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  const std::size_t total = chosen.size() * args.transcriptions.size() * args.solvers.size();
  int missed = 0;
  fmt::print("{:<18} {:<16} {:<12} {:>16} {:>16} {:>9} {:>6} {:>8}  {:<18} {:<22} {}\n", "problem",
             "transcription", "solver", "J", "published", "rel.err", "iter", "time s", "status",
             "mesh", "mesh error");
  for (const auto* p : chosen)
    for (const std::string& t : args.transcriptions)
      for (const std::string& s : args.solvers) {
        if (interrupt_signal() != 0) {
          throw Interrupted(fmt::format("reference stopped after {} of {} runs; nothing written",
                                        rows.size(), total));
        }
        studies::ReferenceRun r;
        {
          ProgressLine progress(fmt::format("reference {} {} {}", p->name, t, s));
          r = studies::run_reference(*p, t, s, options);
        }
        const char* verdict = !r.applicable ? "n/a" : (r.passed() ? "ok" : "MISSED");
        if (r.applicable && !r.passed()) ++missed;
        fmt::print(
            "{:<18} {:<16} {:<12} {:>16.10g} {:>16.10g} {:>9.2e} {:>6} {:>8.3f}  {:<18} {:<22} "
            "{:.1e}{} [{}]\n",
            r.problem, r.transcription, r.solver, r.objective, r.reference, r.relative_error,
            r.iterations, r.seconds, r.status, r.mesh, r.mesh_error,
            r.mesh_converged ? "" : " (above the tolerance)", verdict);
        nlohmann::ordered_json row;
        row["problem"] = r.problem;
        row["transcription"] = r.transcription;
        row["solver"] = r.solver;
        row["status"] = r.status;
        row["objective"] = std::isfinite(r.objective) ? nlohmann::ordered_json(r.objective)
                                                      : nlohmann::ordered_json(nullptr);
        row["published"] = r.reference;
        row["relative_error"] = std::isfinite(r.relative_error)
                                    ? nlohmann::ordered_json(r.relative_error)
                                    : nlohmann::ordered_json(nullptr);
        row["tolerance"] = r.tolerance;
        row["mesh"] = r.mesh;
        row["mesh_error"] = std::isfinite(r.mesh_error) ? nlohmann::ordered_json(r.mesh_error)
                                                        : nlohmann::ordered_json(nullptr);
        row["mesh_converged"] = r.mesh_converged;
        row["iterations"] = r.iterations;
        row["seconds"] = r.seconds;
        row["verdict"] = verdict;
        if (t != "ms") row["multipliers"] = multipliers_json(r.multipliers, p->ocp->info());
        row["iteration_log"] = iterations_json(r.history);
        rows.push_back(row);
      }
  nlohmann::ordered_json doc;
  doc["runs"] = rows;
  doc["missed"] = missed;
  OutputTransaction files(out);
  files.add("reference.json", json_text(doc));
  files.commit();
  fmt::print("wrote {}/reference.json\n", out);
  if (missed > 0) {
    fmt::print(stderr, "updraft: {} run(s) missed their published optimum's tolerance\n", missed);
    return kExitNumerical;
  }
  return kExitOk;
}

}  // namespace

void add_reference_command(CLI::App& app, Runner& run) {
  CLI::App* cmd = app.add_subcommand(
      "reference", "Solve the reference catalogue and compare with the published optima");
  auto args = std::make_shared<ReferenceArgs>();
  args->command = cmd;
  cmd->add_option("problems", args->names, "list (the default), all, or problem names")
      ->type_name("NAME");
  cmd->add_option("--transcription", args->transcriptions,
                  "Comma-separated: ms, trapezoidal, hermite-simpson, radau (default "
                  "ms,hermite-simpson)")
      ->delimiter(',')
      ->type_name("LIST");
  cmd->add_option("--solver", args->solvers,
                  "Comma-separated NLP backends: ipopt, sqp, nlopt:<algorithm> (default ipopt,sqp)")
      ->delimiter(',')
      ->type_name("LIST");
  cmd->add_option("--mesh-tolerance", args->mesh_tolerance,
                  "Collocation: the mesh refinement's local error tolerance (default 1e-6)")
      ->type_name("TOL");
  cmd->add_option("--steps", args->steps, "RK4 steps of the ms transcription (default 100)")
      ->type_name("N");
  cmd->add_option("--intervals", args->intervals,
                  "Collocation: intervals of the first, uniform mesh (default 20)")
      ->type_name("N");
  cmd->add_option(
         "--scaling", args->scaling,
         "Collocation: none (default) or auto (scaled from the bounds; docs/collocation.md)")
      ->type_name("MODE");
  add_out_flag(*cmd, args->out, "out/reference-<problems>-<transcriptions>-<solvers>...");
  add_backend_option_flag(*cmd, args->backend_options);
  add_verbosity_flags(*cmd);
  cmd->footer(
      "Exit 0 when every run reaches its problem's published optimum within the source's digits "
      "(and, for collocation, its mesh tolerance), 1 when one misses, 2 on bad input. Writes "
      "DIR/reference.json. "
      "docs/collocation.md describes the transcriptions.");
  cmd->callback([&run, args] { run = [args] { return run_reference_command(*args); }; });
}

}  // namespace updraft::cli
