// PNG line plots through gnuplot: a valid PNG of the requested size, argument checks, escaping,
// and clear errors when gnuplot is missing or fails.

#include "trajcat/eval/line_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using testing::ScratchDir;

uint32_t be32(const std::string& bytes, size_t at) {
  auto b = [&](size_t i) { return static_cast<uint32_t>(static_cast<unsigned char>(bytes[i])); };
  return b(at) << 24 | b(at + 1) << 16 | b(at + 2) << 8 | b(at + 3);
}

std::vector<Panel> two_panels() {
  Panel a{"10 Hz", "numbers per second", "NMSE", true, true, {}};
  a.series.push_back({"dct", {10, 20, 40}, {1e-2, 3e-3, 1e-4}});
  a.series.push_back({"bspline", {10, 20, 40}, {2e-2, 4e-3, 2e-4}});
  Panel b{"30 Hz", "numbers per second", "NMSE", false, false, {}};
  b.series.push_back({"dct", {1, 2, 3}, {3, 2, 1}});
  return {a, b};
}

/// Restores an environment variable when the scope ends.
struct EnvOverride {
  std::string name;
  EnvOverride(std::string n, const std::string& value) : name(std::move(n)) {
    setenv(name.c_str(), value.c_str(), 1);
  }
  ~EnvOverride() { unsetenv(name.c_str()); }
};

TEST(LinePlotTest, WritesPngOfRequestedSize) {
  ScratchDir dir;
  std::string path = dir.file("plot.png");
  write_line_plot_png(path, two_panels(), "rate-distortion", 640, 480);
  std::string bytes = read_file(path);
  ASSERT_GT(bytes.size(), 33u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(bytes.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(bytes, 16), 640u);
  EXPECT_EQ(be32(bytes, 20), 480u);
  // Nothing left beside it (temporary PNG, script, log).
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(LinePlotTest, ManyPanelsEmptySeriesAndBadPoints) {
  ScratchDir dir;
  std::vector<Panel> panels;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 5; ++i) {
    Panel p{"panel " + std::to_string(i), "x", "y", i % 2 == 0, i % 2 == 0, {}};
    p.series.push_back({"a", {1, 2, 0, nan, 4}, {1, 2, 3, 4, -1}});  // log axes skip 0 and -1
    p.series.push_back({"empty", {}, {}});
    panels.push_back(p);
  }
  panels.push_back(Panel{"no series", "x", "y", true, true, {}});
  std::string path = dir.file("grid.png");
  write_line_plot_png(path, panels, "");
  std::string bytes = read_file(path);
  EXPECT_EQ(be32(bytes, 16), 1200u);  // default size
  EXPECT_EQ(be32(bytes, 20), 800u);
}

TEST(LinePlotTest, RejectsMismatchedSizesAndNoPanels) {
  ScratchDir dir;
  std::vector<Panel> panels = two_panels();
  panels[1].series[0].y.pop_back();
  try {
    write_line_plot_png(dir.file("bad.png"), panels, "");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("30 Hz"), std::string::npos) << what;
    EXPECT_NE(what.find("'dct'"), std::string::npos) << what;
    EXPECT_NE(what.find("3 x values but 2 y values"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(dir.file("bad.png")));
  EXPECT_THROW(write_line_plot_png(dir.file("none.png"), {}, ""), Error);
  EXPECT_THROW(write_line_plot_png(dir.file("tiny.png"), two_panels(), "", 10, 10), Error);
  EXPECT_THROW(write_line_plot_png(dir.file("missing/dir.png"), two_panels(), ""), Error);
}

TEST(LinePlotTest, ErrorBars) {
  ScratchDir dir;
  Panel p{"lift", "control rate (Hz)", "success (%)", true, false, {}};
  Series s{"cat", {10, 25, 50}, {60, 70, 40}};
  s.low = {50, std::numeric_limits<double>::quiet_NaN(), 30};
  s.high = {70, 80, 50};
  p.series.push_back(s);
  p.series.push_back({"raw", {10, 50}, {55, 45}});
  const std::string script = line_plot_script("x.png", {p}, "", 640, 480);
  EXPECT_NE(script.find("10 60 50 70\n"), std::string::npos) << script;
  EXPECT_NE(script.find("25 70 70 70\n"), std::string::npos) << script;  // no bar: NaN bound
  EXPECT_NE(script.find("using 1:2:3:4 with yerrorlines"), std::string::npos) << script;
  EXPECT_NE(script.find("using 1:2 with linespoints"), std::string::npos) << script;
  write_line_plot_png(dir.file("bars.png"), {p});
  EXPECT_TRUE(fs::exists(dir.file("bars.png")));

  p.series[0].high.pop_back();
  const std::string e = testing::error_of([&] { line_plot_script("x.png", {p}, "", 640, 480); });
  EXPECT_NE(e.find("series 'cat' has 3 points but 3 low and 2 high error bounds"),
            std::string::npos)
      << e;
}

TEST(LinePlotTest, NamedXTicksForCategoricalAxes) {
  ScratchDir dir;
  Panel p{
      "positions", "variant", "NMSE", false, true, {}, {{1, "F-RoPE"}, {2, "it's"}, {3, "none"}}};
  p.series.push_back({"30 Hz", {1, 2, 3}, {3e-4, 1e-3, 3e-3}});
  Panel numeric{"numeric", "x", "y", false, false, {}};
  numeric.series.push_back({"a", {0.5, 1.5}, {1, 2}});
  const std::string script = line_plot_script("x.png", {p, numeric}, "", 640, 480);
  EXPECT_NE(script.find("set xtics ('F-RoPE' 1, 'it''s' 2, 'none' 3)\nset xrange [0.5:3.5]\n"),
            std::string::npos)
      << script;
  // The next panel gets gnuplot's own ticks back.
  EXPECT_NE(script.find("set xtics autofreq\nset autoscale xfix\nset offsets graph 0.04",
                        script.find("'numeric'")),
            std::string::npos)
      << script;
  // A log axis over few points also labels their own x values.
  Panel rates{"rates", "Hz", "%", true, false, {}};
  rates.series.push_back({"cat", {10, 16.7, 50}, {60, 50, 20}});
  EXPECT_NE(line_plot_script("x.png", {rates}, "", 640, 480).find("set xtics add (10, 16.7, 50)\n"),
            std::string::npos);
  write_line_plot_png(dir.file("ticks.png"), {p, numeric, rates});
  EXPECT_EQ(read_file(dir.file("ticks.png")).substr(1, 3), "PNG");

  p.x_ticks[1].first = std::numeric_limits<double>::infinity();
  const std::string e = testing::error_of([&] { line_plot_script("x.png", {p}, "", 640, 480); });
  EXPECT_NE(e.find("x tick 'it's' is at inf, not a finite position"), std::string::npos) << e;
}

TEST(LinePlotTest, EscapesQuotesInNames) {
  EXPECT_EQ(gnuplot_quote("it's"), "'it''s'");
  EXPECT_EQ(gnuplot_quote("a\"b\\c`date`"), "'a\"b\\c`date`'");
  EXPECT_EQ(gnuplot_quote("line\nbreak"), "'line break'");

  std::vector<Panel> panels = two_panels();
  panels[0].series[0].name = "cat's \"K=4\" `rm -rf x` \\n";
  panels[0].title = "it's";
  std::string script = line_plot_script("out'.png", panels, "a 'title'", 640, 480);
  EXPECT_NE(script.find("title 'cat''s \"K=4\" `rm -rf x` \\n'"), std::string::npos) << script;
  EXPECT_NE(script.find("set title 'it''s'"), std::string::npos) << script;
  EXPECT_NE(script.find("set output 'out''.png'"), std::string::npos) << script;

  // gnuplot accepts it and the names print literally (no command substitution).
  ScratchDir dir;
  std::string path = dir.file("quote's.png");
  write_line_plot_png(path, panels, "a 'title' with \"quotes\"", 640, 480);
  EXPECT_EQ(read_file(path).substr(1, 3), "PNG");
}

TEST(LinePlotTest, MissingGnuplotIsAClearError) {
  ScratchDir dir;
  EnvOverride env("TRAJCAT_GNUPLOT", "/nonexistent/gnuplot");
  try {
    write_line_plot_png(dir.file("p.png"), two_panels(), "");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("gnuplot-nox"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(dir.file("p.png")));
}

TEST(LinePlotTest, GnuplotFailureCarriesItsStderr) {
  ScratchDir dir;
  // A stand-in "gnuplot" that complains and fails.
  std::string fake = dir.file("fake-gnuplot.sh");
  write_file_atomic(fake, "#!/bin/sh\necho 'line 3: undefined variable: boom' >&2\nexit 1\n");
  fs::permissions(fake, fs::perms::owner_all);
  EnvOverride env("TRAJCAT_GNUPLOT", fake);
  try {
    write_line_plot_png(dir.file("p.png"), two_panels(), "");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("undefined variable: boom"), std::string::npos) << what;
    EXPECT_NE(what.find("exit 1"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(dir.file("p.png")));
}

}  // namespace
}  // namespace trajcat::eval
