#pragma once
/// PNG line plots for reports (rate–distortion curves, frequency sweeps): one or more panels in
/// a grid, each with its own axes and legend, every series drawn as lines with point markers.
///
///   eval::Panel p{"30 Hz", "numbers per second", "NMSE", /*log_x=*/true, /*log_y=*/true};
///   p.series.push_back({"dct", {60, 120, 240}, {0.01, 0.002, 0.0004}});
///   eval::write_line_plot_png("rd.png", {p}, "Rate-distortion");
///
/// Rendering is delegated to gnuplot (Debian package gnuplot-nox; the `pngcairo` terminal when
/// the installed gnuplot has it, else `png`): the plot is written as a self-contained gnuplot
/// script with the data inline, gnuplot renders it into a temporary file beside `path`, and the
/// file is renamed onto `path` only when gnuplot succeeded (atomic: a failure leaves the previous
/// file or nothing). Names and titles may hold any text: they are written as single-quoted
/// gnuplot strings (no backslash escapes, no backquote substitution; ' is doubled) with enhanced
/// text off, so they print literally; control characters become spaces. The gnuplot binary is
/// `gnuplot` on PATH, or the environment variable TRAJCAT_GNUPLOT when set.

#include <string>
#include <utility>
#include <vector>

namespace trajcat::eval {

/// One curve: points (x[i], y[i]), drawn in the given order (sort x yourself for a line),
/// with a vertical error bar from low[i] to high[i] at each point when low and high are given
/// (both empty = no bars). A point whose bounds are not finite (or not positive on a log y axis)
/// is drawn without a bar.
struct Series {
  std::string name;  ///< legend entry
  std::vector<double> x, y;
  std::vector<double> low = {};  ///< error bars: empty, or one bound per point (with high)
  std::vector<double> high = {};
};

/// One set of axes.
struct Panel {
  std::string title, xlabel, ylabel;
  bool log_x = false;  ///< log10 axes; points with a non-positive coordinate are skipped
  bool log_y = false;
  std::vector<Series> series;
  /// Named x ticks (position, label), e.g. {{1, "F-RoPE"}, {2, "learned"}} for a categorical
  /// axis; empty = numeric ticks chosen by gnuplot on the data's x range padded by 4 % of the
  /// axis on each side. With ticks the x range is padded by half a tick step on both sides;
  /// either way end points and their error bars are not drawn on the frame.
  std::vector<std::pair<double, std::string>> x_ticks = {};
};

/// Writes `panels` as one PNG of `width` × `height` pixels, laid out in a grid of
/// ceil(sqrt(P)) columns and as many rows as needed, with `title` above them ("" = none).
/// Panels fill the grid row by row; each has its legend below it; series of the same name share
/// one colour and marker in every panel.
/// Non-finite points are skipped (and non-positive ones on log axes); a series with no point left
/// keeps its legend entry. Throws trajcat::Error when there is no panel, a series' x and y sizes
/// differ or its low/high bounds are neither empty nor one per point (panel and series named),
/// width or height is below 64, the target's directory does not exist, gnuplot is not installed
/// (install gnuplot-nox), or gnuplot fails (its stderr is in the message).
void write_line_plot_png(const std::string& path, const std::vector<Panel>& panels,
                         const std::string& title = "", int width = 1200, int height = 800);

/// The gnuplot script write_line_plot_png() runs, rendering into `output_path` (for tests and
/// for users who want to restyle a plot). Same argument checks.
std::string line_plot_script(const std::string& output_path, const std::vector<Panel>& panels,
                             const std::string& title, int width, int height);

/// `text` as a gnuplot single-quoted string literal, quotes included: ' becomes '', control
/// characters become spaces ("it's" → 'it''s').
std::string gnuplot_quote(const std::string& text);

}  // namespace trajcat::eval
