#include "trajcat/eval/line_plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

extern char** environ;

namespace trajcat::eval {
namespace {

/// Single-quoted gnuplot string: no backslash escapes and no backquote substitution inside, the
/// only special character is ' itself, written twice.
std::string quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    unsigned char u = static_cast<unsigned char>(c);
    if (c == '\'') {
      out += "''";
    } else if (u < 0x20 || u == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += "'";
  return out;
}

bool usable(double v, bool log_axis) { return std::isfinite(v) && (!log_axis || v > 0); }

void check_arguments(const std::vector<Panel>& panels, int width, int height) {
  TRAJCAT_CHECK(!panels.empty(), "line plot: no panel to draw");
  TRAJCAT_CHECK(width >= 64 && height >= 64, "line plot: size {}x{} px is too small (minimum 64)",
                width, height);
  for (size_t p = 0; p < panels.size(); ++p) {
    for (const Series& s : panels[p].series) {
      TRAJCAT_CHECK(s.x.size() == s.y.size(),
                    "line plot: panel {} ('{}') series '{}' has {} x values but {} y values", p,
                    panels[p].title, s.name, s.x.size(), s.y.size());
      TRAJCAT_CHECK((s.low.empty() && s.high.empty()) ||
                        (s.low.size() == s.x.size() && s.high.size() == s.x.size()),
                    "line plot: panel {} ('{}') series '{}' has {} points but {} low and {} high "
                    "error bounds (expected none or one per point)",
                    p, panels[p].title, s.name, s.x.size(), s.low.size(), s.high.size());
    }
    for (const auto& [x, label] : panels[p].x_ticks) {
      TRAJCAT_CHECK(usable(x, panels[p].log_x),
                    "line plot: panel {} ('{}') x tick '{}' is at {}, not a {} position", p,
                    panels[p].title, label, x, panels[p].log_x ? "positive finite" : "finite");
    }
  }
}

/// Runs `gnuplot script` with stdout and stderr into `log_path`; returns the exit status.
int run_gnuplot(const std::string& script_path, const std::string& log_path) {
  const char* env = std::getenv("TRAJCAT_GNUPLOT");
  std::string program = env != nullptr && *env != '\0' ? env : "gnuplot";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv = {const_cast<char*>(program.c_str()),
                             const_cast<char*>(script_path.c_str()), nullptr};
  pid_t pid = 0;
  int rc = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    fail(
        "line plot: cannot run '{}': {} (install the Debian package gnuplot-nox, or point "
        "TRAJCAT_GNUPLOT at a gnuplot binary)",
        program, std::strerror(rc));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) fail("line plot: waiting for gnuplot failed: {}", std::strerror(errno));
  }
  if (WIFEXITED(status)) {
    // posix_spawnp reports a missing program as exit status 127 on some C libraries.
    if (WEXITSTATUS(status) == 127) {
      fail(
          "line plot: cannot run '{}' (exit 127; install the Debian package gnuplot-nox, or "
          "point TRAJCAT_GNUPLOT at a gnuplot binary)",
          program);
    }
    return WEXITSTATUS(status);
  }
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

/// Removes a file when the scope ends.
struct TempFile {
  std::string path;
  ~TempFile() { std::remove(path.c_str()); }
};

}  // namespace

std::string gnuplot_quote(const std::string& text) { return quoted(text); }

namespace {

/// One colour and marker per distinct series name across all panels (1, 2, …).
std::map<std::string, int> series_styles(const std::vector<Panel>& panels) {
  std::map<std::string, int> style;
  int next_style = 1;
  for (const Panel& p : panels) {
    for (const Series& s : p.series) {
      if (style.emplace(s.name, next_style).second) ++next_style;
    }
  }
  return style;
}

bool has_point(const Series& s, const Panel& panel) {
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (usable(s.x[i], panel.log_x) && usable(s.y[i], panel.log_y)) return true;
  }
  return false;
}

/// Data blocks: one per series, finite points only (positive on log axes).
std::string data_blocks(const std::vector<Panel>& panels) {
  std::string out;
  for (size_t p = 0; p < panels.size(); ++p) {
    for (size_t s = 0; s < panels[p].series.size(); ++s) {
      const Series& series = panels[p].series[s];
      out += fmt::format("$p{}s{} << EOD\n", p, s);
      for (size_t i = 0; i < series.x.size(); ++i) {
        if (!usable(series.x[i], panels[p].log_x) || !usable(series.y[i], panels[p].log_y)) {
          continue;
        }
        out += fmt::format("{:.17g} {:.17g}", series.x[i], series.y[i]);
        if (!series.low.empty()) {
          const bool bar =
              usable(series.low[i], panels[p].log_y) && usable(series.high[i], panels[p].log_y);
          out += fmt::format(" {:.17g} {:.17g}", bar ? series.low[i] : series.y[i],
                             bar ? series.high[i] : series.y[i]);
        }
        out += "\n";
      }
      out += "EOD\n";
    }
  }
  return out;
}

/// The x values of the points `panel` draws.
std::set<double> plotted_x(const Panel& panel) {
  std::set<double> xs;
  for (const Series& s : panel.series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (usable(s.x[i], panel.log_x) && usable(s.y[i], panel.log_y)) xs.insert(s.x[i]);
    }
  }
  return xs;
}

/// Named x ticks and the padded x range they need, or gnuplot's own ticks on a padded range.
std::string x_tick_commands(const Panel& panel) {
  // Autoscaled x: the data's own range padded by 4 % of the axis on each side, so points (and
  // their error bars) at the ends are not drawn on the frame. Such a range rarely spans a
  // decade, so a log axis also labels the points' own x values when there are few of them.
  if (panel.x_ticks.empty()) {
    std::string out =
        "set xtics autofreq\nset autoscale xfix\nset offsets graph 0.04, graph 0.04, 0, 0\n";
    const std::set<double> xs = plotted_x(panel);
    if (panel.log_x && !xs.empty() && xs.size() <= 8) {
      out += fmt::format("set xtics add ({:g})\n", fmt::join(xs, ", "));
    }
    return out;
  }
  std::string out = "set offsets 0, 0, 0, 0\nset xtics (";  // the range below is padded
  double low = panel.x_ticks.front().first, high = low;
  for (size_t i = 0; i < panel.x_ticks.size(); ++i) {
    const auto& [x, label] = panel.x_ticks[i];
    out += fmt::format("{}{} {:.17g}", i ? ", " : "", quoted(label), x);
    low = std::min(low, x);
    high = std::max(high, x);
  }
  const double pad =
      panel.x_ticks.size() > 1 ? 0.5 * (high - low) / (panel.x_ticks.size() - 1) : 0.5;
  return out + fmt::format(")\nset xrange [{:.17g}:{:.17g}]\n", low - pad, high + pad);
}

/// Panel `p`'s axes and its plot command; `column_width` in pixels sizes the legend's margin.
std::string panel_commands(const Panel& panel, size_t p, int column_width,
                           std::map<std::string, int>& style) {
  std::string out = "unset logscale\nset autoscale\n";
  out += "set title " + quoted(panel.title) + "\n";
  out += "set xlabel " + quoted(panel.xlabel) + "\n";
  out += "set ylabel " + quoted(panel.ylabel) + "\n";
  out += "set format x '% h'\nset format y '% h'\n";
  if (panel.log_x) out += "set logscale x 10\nset format x '%g'\n";  // 1e-07, not 0.0000001
  if (panel.log_y) out += "set logscale y 10\nset format y '%g'\n";
  out += x_tick_commands(panel);
  bool any_point = false;
  for (const Series& s : panel.series) any_point = any_point || has_point(s, panel);
  if (!any_point) out += "set xrange [1:10]\nset yrange [1:10]\n";  // empty axes, not an error
  // Room below the x label for the legend ("key below" would overlap it in a multiplot):
  // entries about (name + 8) characters of ~7 px wide, as many per row as fit.
  size_t longest = 1;
  for (const Series& s : panel.series) longest = std::max(longest, s.name.size());
  const int per_row = std::max(1, column_width / (7 * static_cast<int>(longest + 8)));
  const int key_rows =
      (static_cast<int>(std::max<size_t>(1, panel.series.size())) + per_row - 1) / per_row;
  out += fmt::format("set bmargin {}\n", 4 + key_rows + 1);
  if (panel.series.empty()) return out + "plot NaN notitle\n";
  out += "plot ";
  for (size_t s = 0; s < panel.series.size(); ++s) {
    const Series& series = panel.series[s];
    if (s > 0) out += ", \\\n     ";
    // An empty data block is an error for gnuplot; NaN keeps the legend entry.
    const bool bars = !series.low.empty() && has_point(series, panel);
    out += has_point(series, panel)
               ? fmt::format("$p{}s{} using {}", p, s, bars ? "1:2:3:4" : "1:2")
               : std::string("NaN");
    out +=
        fmt::format(" with {0} lt {1} pt {1} lw 1.5 ps 1.2 title {2}",
                    bars ? "yerrorlines" : "linespoints", style[series.name], quoted(series.name));
  }
  return out + "\n";
}

}  // namespace

std::string line_plot_script(const std::string& output_path, const std::vector<Panel>& panels,
                             const std::string& title, int width, int height) {
  check_arguments(panels, width, height);
  std::map<std::string, int> style = series_styles(panels);
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(panels.size()))));
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;

  std::string out;
  out += "# trajcat line plot (src/eval/line_plot.cpp); run with: gnuplot <this file>\n";
  out += fmt::format(
      "if (strstrt(GPVAL_TERMINALS, ' pngcairo ') > 0) {{\n"
      "  set terminal pngcairo noenhanced size {0},{1} font ',10'\n"
      "}} else {{\n"
      "  set terminal png noenhanced size {0},{1}\n"
      "}}\n",
      width, height);
  out += "set output " + quoted(output_path) + "\n";
  out += data_blocks(panels);
  out += fmt::format("set multiplot layout {},{} rowsfirst", rows, columns);
  if (!title.empty()) out += " title " + quoted(title);
  out += "\n";
  out += "set grid\nset key below box\nset style data linespoints\n";
  for (size_t p = 0; p < panels.size(); ++p) {
    out += panel_commands(panels[p], p, width / columns, style);
  }
  out += "unset multiplot\nset output\n";
  return out;
}

void write_line_plot_png(const std::string& path, const std::vector<Panel>& panels,
                         const std::string& title, int width, int height) {
  check_arguments(panels, width, height);
  AtomicFile target(path);  // checks the directory exists
  std::string script = line_plot_script(target.temp_path(), panels, title, width, height);
  TempFile script_file{target.temp_path() + ".gp"};
  TempFile log_file{target.temp_path() + ".log"};
  write_file_atomic(script_file.path, script);
  int rc = run_gnuplot(script_file.path, log_file.path);
  std::string log;
  try {
    log = read_file(log_file.path);
  } catch (const Error&) {
  }
  while (!log.empty() && (log.back() == '\n' || log.back() == ' ')) log.pop_back();
  std::error_code ec;
  auto size = std::filesystem::file_size(target.temp_path(), ec);
  if (rc != 0 || ec || size == 0) {
    fail("line plot '{}': gnuplot failed (exit {}): {}", path, rc,
         log.empty() ? std::string("no output") : log);
  }
  target.commit();
}

}  // namespace trajcat::eval
