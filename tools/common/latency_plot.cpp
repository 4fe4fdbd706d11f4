#include "latency_plot.hpp"

#include "cli_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace sketchbot::tools {
namespace {

// Plot area, in SVG user units.
constexpr double kLeft = 80, kTop = 50, kWidth = 760, kHeight = 380;
constexpr const char* kColors[] = {"#1f6fb4", "#d9541e", "#2a9d3a", "#8e44ad"};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

}  // namespace

void fill_figures(LatencySeries& s) {
  std::uint64_t n = 0;
  for (std::uint64_t c : s.counts) n += c;
  s.min_us = s.p50_us = s.p99_us = s.max_us = 0;
  if (n == 0) return;
  std::uint64_t seen = 0;
  bool have_min = false, have50 = false, have99 = false;
  for (std::size_t i = 0; i < s.counts.size(); ++i) {
    if (s.counts[i] == 0) continue;
    if (!have_min) s.min_us = static_cast<double>(i), have_min = true;
    s.max_us = static_cast<double>(i + 1);
    seen += s.counts[i];
    if (!have50 && 2 * seen >= n) s.p50_us = static_cast<double>(i + 1), have50 = true;
    if (!have99 && 100 * seen >= 99 * n) s.p99_us = static_cast<double>(i + 1), have99 = true;
  }
}

namespace {

// The plot's log-log axes: x in µs from 1 over x_decades, y in samples from half a sample (so
// that bins of one sample stand above the axis) over y_decades.
struct Axes {
  double x_decades, y_decades;
  static constexpr double kYLo = -0.30102999566398120;  // log10(0.5)
  [[nodiscard]] double x(double us) const {
    return kLeft + kWidth * std::log10(std::max(us, 1.0)) / x_decades;
  }
  [[nodiscard]] double y(double count) const {
    return kTop + kHeight -
           kHeight * (std::log10(std::max(count, 0.5)) - kYLo) / (y_decades - kYLo);
  }
  double base = y(0.5);
};

// One series: a step outline of its bins, its marks and its line of the legend.
void draw_series(std::string& o, const LatencySeries& s, std::size_t k, const Axes& ax) {
  const char* color = kColors[k % std::size(kColors)];
  std::string pts;
  for (std::size_t i = 0; i < s.counts.size(); ++i) {
    if (s.counts[i] == 0) continue;
    const double y = ax.y(static_cast<double>(s.counts[i]));
    pts += fmt("%.1f", ax.x(static_cast<double>(i))) + "," + fmt("%.1f", ax.base) + " ";
    pts += fmt("%.1f", ax.x(static_cast<double>(i))) + "," + fmt("%.1f", y) + " ";
    pts += fmt("%.1f", ax.x(static_cast<double>(i + 1))) + "," + fmt("%.1f", y) + " ";
    pts += fmt("%.1f", ax.x(static_cast<double>(i + 1))) + "," + fmt("%.1f", ax.base) + " ";
  }
  o += "<polyline class=\"series\" fill=\"" + std::string(color) +
       "\" fill-opacity=\"0.25\" stroke=\"" + color + "\" stroke-width=\"1\" points=\"" + pts +
       "\"/>\n";
  // Each series' labels in their own band, each mark a step higher, so none overlaps.
  double label_y = kTop + kHeight - 8 - 56.0 * static_cast<double>(k);
  struct Mark {
    const char* name;
    double us;
  };
  for (const Mark m : {Mark{"min", s.min_us}, Mark{"p50", s.p50_us}, Mark{"p99", s.p99_us},
                       Mark{"max", s.max_us}}) {
    const double x = ax.x(m.us);
    o += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%.1f", kTop) + "\" x2=\"" +
         fmt("%.1f", x) + "\" y2=\"" + fmt("%.1f", kTop + kHeight) + "\" stroke=\"" + color +
         "\" stroke-width=\"0.8\" stroke-dasharray=\"1 3\"/>\n";
    o += "<text x=\"" + fmt("%.1f", x + 2) + "\" y=\"" + fmt("%.1f", label_y) + "\" fill=\"" +
         color + "\" font-size=\"10\">" + m.name + "</text>\n";
    label_y -= 12;
  }
  // The legend, with the figures.
  const double ly = 492 + 16.0 * static_cast<double>(k);
  o += "<rect x=\"80\" y=\"" + fmt("%.1f", ly - 9) + "\" width=\"14\" height=\"10\" fill=\"" +
       color + "\" fill-opacity=\"0.5\"/>\n";
  o += "<text x=\"100\" y=\"" + fmt("%.1f", ly) + "\">" + escape(s.label) + ": min " +
       fmt("%.0f", s.min_us) + ", p50 " + fmt("%.0f", s.p50_us) + ", p99 " + fmt("%.0f", s.p99_us) +
       ", max " + fmt("%.0f", s.max_us) + " µs</text>\n";
}

}  // namespace

std::string latency_plot_svg(const LatencyPlot& p) {
  // x: log10 µs from 1 to a decade past the largest of the period and every max.
  double x_hi_us = std::max(p.period_us, 10.0);
  std::uint64_t y_hi = 1;
  for (const auto& s : p.series) {
    x_hi_us = std::max(x_hi_us, s.max_us);
    for (std::uint64_t c : s.counts) y_hi = std::max(y_hi, c);
  }
  const double x_decades = std::ceil(std::log10(x_hi_us * 1.5));
  const double y_decades = std::max(1.0, std::ceil(std::log10(static_cast<double>(y_hi) * 1.5)));
  const Axes ax{x_decades, y_decades};
  auto x_of = [&](double us) { return ax.x(us); };
  auto y_of = [&](double count) { return ax.y(count); };
  std::string o;
  o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"540\" viewBox=\"0 0 900 "
       "540\" font-family=\"sans-serif\" font-size=\"12\">\n";
  o += "<rect width=\"900\" height=\"540\" fill=\"white\"/>\n";
  o += "<text x=\"450\" y=\"28\" text-anchor=\"middle\" font-size=\"15\">" + escape(p.title) +
       "</text>\n";
  // Axes, grid and decade labels.
  o += "<g stroke=\"#ccc\" stroke-width=\"0.5\">\n";
  for (int d = 0; d <= static_cast<int>(x_decades); ++d) {
    const double x = x_of(std::pow(10.0, d));
    o += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%.1f", kTop) + "\" x2=\"" +
         fmt("%.1f", x) + "\" y2=\"" + fmt("%.1f", kTop + kHeight) + "\"/>\n";
  }
  for (int d = 0; d <= static_cast<int>(y_decades); ++d) {
    const double y = y_of(std::pow(10.0, d));
    o += "<line x1=\"" + fmt("%.1f", kLeft) + "\" y1=\"" + fmt("%.1f", y) + "\" x2=\"" +
         fmt("%.1f", kLeft + kWidth) + "\" y2=\"" + fmt("%.1f", y) + "\"/>\n";
  }
  o += "</g>\n<g text-anchor=\"middle\">\n";
  for (int d = 0; d <= static_cast<int>(x_decades); ++d) {
    o += "<text x=\"" + fmt("%.1f", x_of(std::pow(10.0, d))) + "\" y=\"" +
         fmt("%.1f", kTop + kHeight + 16) + "\">" + fmt("%.0f", std::pow(10.0, d)) + "</text>\n";
  }
  o += "</g>\n<g text-anchor=\"end\">\n";
  for (int d = 0; d <= static_cast<int>(y_decades); ++d) {
    o += "<text x=\"" + fmt("%.1f", kLeft - 6) + "\" y=\"" +
         fmt("%.1f", y_of(std::pow(10.0, d)) + 4) + "\">" + fmt("%.0f", std::pow(10.0, d)) +
         "</text>\n";
  }
  o += "</g>\n";
  o += "<text x=\"" + fmt("%.1f", kLeft + kWidth / 2) + "\" y=\"" +
       fmt("%.1f", kTop + kHeight + 36) +
       "\" text-anchor=\"middle\">latency (µs, log scale)</text>\n";
  o += "<text transform=\"translate(24 " + fmt("%.1f", kTop + kHeight / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">samples per 1 µs bin (log scale)</text>\n";
  o += "<rect x=\"" + fmt("%.1f", kLeft) + "\" y=\"" + fmt("%.1f", kTop) + "\" width=\"" +
       fmt("%.1f", kWidth) + "\" height=\"" + fmt("%.1f", kHeight) +
       "\" fill=\"none\" stroke=\"#444\"/>\n";
  // The period and the overrun threshold.
  auto vline = [&](double us, const char* color, const char* dash, const std::string& label,
                   double label_y) {
    const double x = x_of(us);
    o += "<line x1=\"" + fmt("%.1f", x) + "\" y1=\"" + fmt("%.1f", kTop) + "\" x2=\"" +
         fmt("%.1f", x) + "\" y2=\"" + fmt("%.1f", kTop + kHeight) + "\" stroke=\"" + color +
         "\" stroke-dasharray=\"" + dash + "\"/>\n";
    o += "<text x=\"" + fmt("%.1f", x + 3) + "\" y=\"" + fmt("%.1f", label_y) + "\" fill=\"" +
         color + "\">" + escape(label) + "</text>\n";
  };
  vline(p.period_us, "#000", "6 3", "period " + fmt("%.0f", p.period_us) + " µs", kTop + 14);
  if (p.overrun_threshold_us > 0 && p.overrun_threshold_us != p.period_us) {
    vline(p.overrun_threshold_us, "#b00", "2 2",
          "overrun " + fmt("%.0f", p.overrun_threshold_us) + " µs", kTop + 28);
  }
  for (std::size_t k = 0; k < p.series.size(); ++k) draw_series(o, p.series[k], k, ax);
  o += "</svg>\n";
  return o;
}

Result<LatencySeries> read_cyclictest_histogram(const std::string& path, std::string label) {
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot be read");
  LatencySeries s;
  s.label = std::move(label);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    // cyclictest's comments ('#') and messages (e.g. "defaulting realtime priority to 2" when
    // its stderr went to the same file) are not histogram rows.
    if (line.empty() || line[0] < '0' || line[0] > '9') continue;
    std::istringstream fields(line);
    long long us = -1;
    if (!(fields >> us) || us < 0 || us > 10'000'000) {
      return fail(path + ":" + std::to_string(n) + ": expected '<µs> <count>...', got '" +
                  line.substr(0, 60) + "'");
    }
    std::uint64_t total = 0;
    long long c = 0;
    int columns = 0;
    while (fields >> c) {
      if (c < 0) return fail(path + ":" + std::to_string(n) + ": a negative count");
      total += static_cast<std::uint64_t>(c);
      ++columns;
    }
    if (columns == 0 || !fields.eof()) {
      return fail(path + ":" + std::to_string(n) + ": expected counts after the µs bin");
    }
    if (s.counts.size() <= static_cast<std::size_t>(us)) {
      s.counts.resize(static_cast<std::size_t>(us) + 1, 0);
    }
    s.counts[static_cast<std::size_t>(us)] += total;
  }
  if (s.counts.empty()) return fail(path + ": no histogram rows ('<µs> <count>')");
  fill_figures(s);
  return s;
}

}  // namespace sketchbot::tools
