// The latency histogram as cyclictest users plot theirs: log-scale counts against µs (log
// scale too, so that the period fits beside a few µs of latency), min / p50 / p99 / max marked
// on each series, the loop period and the overrun threshold drawn. An SVG file a browser shows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::tools {

/// One histogram: counts per 1 µs bin (bin i is [i, i + 1) µs) and its figures.
struct LatencySeries {
  std::string label;
  std::vector<std::uint64_t> counts;
  double min_us = 0, p50_us = 0, p99_us = 0, max_us = 0;
};

/// The figures of a series from its counts (min and max at bin edges, p50 and p99 as the
/// upper edge of the bin they fall in, as cyclictest's histogram reads).
void fill_figures(LatencySeries& s);

struct LatencyPlot {
  std::string title;
  double period_us = 10000;         ///< drawn as a line
  double overrun_threshold_us = 0;  ///< drawn as a line (0: not drawn)
  std::vector<LatencySeries> series;
};

/// The plot as an SVG document.
std::string latency_plot_svg(const LatencyPlot& p);

/// A histogram as `cyclictest -h N` prints it: lines "<µs> <count>" (later count columns, one
/// per thread, are added); lines not starting with a digit ('#' comments, cyclictest's
/// messages) are skipped. A row that starts with a digit and is not that fails naming
/// path:line; so does a file with no row.
Result<LatencySeries> read_cyclictest_histogram(const std::string& path, std::string label);

}  // namespace sketchbot::tools
