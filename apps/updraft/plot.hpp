#pragma once
// The plotting module of the program: every figure of every subcommand is a FigureSet (data files
// plus one gnuplot body per figure) rendered by gnuplot, run as a child process on a generated
// script, in a private temporary directory. Each figure is written three times:
//   NAME.png  300 dpi (pHYs chunk set), 6.5 x 4.5 in unless the figure says otherwise,
//   NAME.pdf  vector, the same size in inches,
//   NAME.svg  compact: fields are embedded as one raster image, never as thousands of polygons.
// The data files and the script (plot.gp) are returned with the figures, so a figure can be
// re-rendered by `gnuplot plot.gp` in its directory. Colours are the Okabe-Ito palette (safe for
// the common colour-vision deficiencies); fields use a blue-white-vermillion diverging map.
//
// gnuplot is looked up on PATH, or taken from $UPDRAFT_GNUPLOT if set. The figures of a run are
// never its result: add_figures() reports a missing or failing gnuplot in one line on stderr and
// adds nothing, while `updraft plot` (render_figure_set) reports it as its error.

#include <filesystem>
#include <string>
#include <vector>

#include "output.hpp"

namespace updraft::cli {

// The Okabe-Ito palette (Wong, Nature Methods 8, 441, 2011), as gnuplot colour strings.
namespace palette {
inline constexpr const char* kBlack = "#000000";
inline constexpr const char* kOrange = "#E69F00";
inline constexpr const char* kSkyBlue = "#56B4E9";
inline constexpr const char* kGreen = "#009E73";
inline constexpr const char* kYellow = "#F0E442";
inline constexpr const char* kBlue = "#0072B2";
inline constexpr const char* kVermillion = "#D55E00";
inline constexpr const char* kPurple = "#CC79A7";
inline constexpr const char* kGrey = "#666666";
}  // namespace palette

// The figure formats, in the order they are written.
inline constexpr const char* kFigureFormats[] = {"png", "pdf", "svg"};
inline constexpr int kPngDotsPerInch = 300;

struct FigureFile {
  std::string name;   // relative to the output directory
  std::string bytes;  // whole contents
};

// One gnuplot script's figures and the data files they read.
class FigureSet {
 public:
  // `description`: the script's first comment line (what the figures show).
  explicit FigureSet(std::string description) : description_(std::move(description)) {}

  // A data file written beside the script (plain text; gnuplot reads it by name).
  void add_data(const std::string& name, std::string text);
  // gnuplot commands run once before the figures (e.g. `set table` to tabulate contours).
  void add_setup(const std::string& commands) { setup_ += commands; }
  // A figure: `body` draws it after the terminal, output, palette and grid are set (and may use
  // multiplot). Size in inches.
  void add_figure(const std::string& name, std::string body, double width_in = 6.5,
                  double height_in = 4.5);

  // The script's file name (default plot.gp): figure sets that share an output directory, such
  // as the trade studies, name theirs apart.
  void set_script_name(std::string name) { script_name_ = std::move(name); }
  const std::string& script_name() const { return script_name_; }

  bool empty() const { return figures_.empty(); }
  // NAME.png, NAME.pdf, NAME.svg of every figure, in order.
  std::vector<std::string> figure_files() const;
  const std::vector<FigureFile>& data() const { return data_; }
  // The whole script.
  std::string script() const;

 private:
  struct Figure {
    std::string name, body;
    double width_in, height_in;
  };
  std::string description_;
  std::string script_name_ = "plot.gp";
  std::string setup_;
  std::vector<FigureFile> data_;
  std::vector<Figure> figures_;
};

// A gnuplot single-quoted string.
std::string gnuplot_quoted(const std::string& s);

// The gnuplot program to run; throws UsageError (exit 2) naming it if it is not installed.
std::string find_gnuplot();

// Runs `program script` with working directory `dir`, stdin /dev/null and stdout+stderr into
// `log`; returns the exit status (-1 if killed by a signal). UsageError if `program` is not
// installed, NumericalError if it cannot be started or waited for.
int run_gnuplot(const std::string& program, const std::filesystem::path& dir,
                const std::string& script, const std::filesystem::path& log);

// Renders `set` in a private temporary directory and returns the figure files (PNGs with their
// 300 dpi pHYs chunk), then the data files and the script. UsageError if gnuplot is missing,
// NumericalError if it fails or leaves a figure unwritten or empty.
std::vector<FigureFile> render_figure_set(const FigureSet& set);

// Renders `set` and queues its files in `files`; if gnuplot is missing or fails, prints one line
// "updraft: note: no figures: <why>" on stderr and queues nothing. Returns the queued names.
std::vector<std::string> add_figures(OutputTransaction& files, const FigureSet& set);

// `png` with a pHYs chunk of `dots_per_inch` after its IHDR (replacing none: a PNG that already
// has one is returned unchanged, as is anything that is not a PNG).
std::string png_with_resolution(const std::string& png, int dots_per_inch);

}  // namespace updraft::cli
