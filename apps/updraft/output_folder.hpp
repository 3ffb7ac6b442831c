#pragma once
// Output folders: the default folder name of a run, and the policy for a folder that exists.
//
// Default names are built from the run's configuration (scenario, solver, budget, seed, ...) so
// that two different configurations never share a folder, and contain only the portable
// characters [A-Za-z0-9._-]: "hybrid+sqp" is written "hybrid_sqp", "nlopt:slsqp" "nlopt-slsqp".
// Settings that the readable part does not show are summarized by a short hash of their values.
//
// An existing folder is used only if it is empty or was written by updraft (it holds the mark
// file kOutputMark, which every run writes). A run replaces such a folder's contents whole: after
// its files are in place, every other entry is removed, so a folder never mixes two runs. Any
// other non-empty folder is refused (exit 2), before the run starts.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace updraft::cli {

// The mark file every run writes into its output folder.
inline constexpr const char* kOutputMark = ".updraft-output";

// `text` with every character outside [A-Za-z0-9._-] replaced: '+' by '_', ':' by '-', ',' by
// '.', anything else by '_'.
std::string portable_name(const std::string& text);

// "out/" + portable_name(name): where a run writes without --out.
std::string default_output_dir(const std::string& name);

// default_output_dir(name), then "-" + settings_hash(settings) unless `settings` is empty: the
// folder of a run whose name leaves settings out.
std::string default_output_dir(const std::string& name, const std::vector<std::string>& settings);

// 8 hexadecimal digits (FNV-1a, 32 bits) of `items` joined: a stable short name of settings.
std::string settings_hash(const std::vector<std::string>& items);

// "name=value" for each option of `names` given on `cmd`'s command line (every value of a
// repeated option), in the order of `names`: what settings_hash summarizes.
std::vector<std::string> given_option_values(const CLI::App& cmd,
                                             const std::vector<std::string>& names);

// Throws UsageError naming `what` if `dir` exists and is not a directory, or is a non-empty
// directory without kOutputMark. Called before a run starts, so that it does not end in an
// output it may not write.
void check_output_dir(const std::string& dir, const std::string& what);

}  // namespace updraft::cli
