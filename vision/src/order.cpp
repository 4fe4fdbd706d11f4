#include "sketchbot/vision/order.hpp"

#include <algorithm>
#include <limits>
#include <tuple>

namespace sketchbot::vision {

const char* to_string(OrderMethod m) {
  switch (m) {
    case OrderMethod::none:
      return "none";
    case OrderMethod::greedy:
      return "greedy";
    case OrderMethod::two_opt:
      return "two-opt";
  }
  return "?";
}

double pen_up_travel(const Polylines& lines, const cv::Point2d& home) {
  double s = 0;
  cv::Point2d at = home;
  for (const Polyline& l : lines) {
    if (l.points.empty()) continue;
    s += cv::norm(l.points.front() - at);
    at = l.points.back();
  }
  return s;
}

namespace {

double d2(const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d d = a - b;
  return d.dot(d);
}

// A loop's points 0..m-1 (p[m] == p[0]) re-entered at vertex v.
void rotate_loop(Polyline& l, std::size_t v) {
  auto& p = l.points;
  if (v == 0 || p.size() < 3) return;
  p.pop_back();
  std::rotate(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(v), p.end());
  p.push_back(p.front());
}

void flip(Polyline& l) {
  std::reverse(l.points.begin(), l.points.end());
}

void greedy(Polylines& lines, const cv::Point2d& home, bool seams) {
  const std::size_t n = lines.size();
  std::vector<std::uint8_t> used(n, 0);
  Polylines out;
  out.reserve(n);
  cv::Point2d at = home;
  for (std::size_t step = 0; step < n; ++step) {
    // Key: (squared distance, stroke, reversed, vertex), smallest wins.
    std::tuple<double, std::size_t, int, std::size_t> best{std::numeric_limits<double>::infinity(),
                                                           n, 0, 0};
    for (std::size_t k = 0; k < n; ++k) {
      if (used[k]) continue;
      const auto& p = lines[k].points;
      if (lines[k].closed && seams) {
        for (std::size_t v = 0; v + 1 < p.size(); ++v) {
          const std::tuple<double, std::size_t, int, std::size_t> c{d2(at, p[v]), k, 0, v};
          if (c < best) best = c;
        }
      } else {
        const std::tuple<double, std::size_t, int, std::size_t> f{d2(at, p.front()), k, 0, 0};
        if (f < best) best = f;
        if (!lines[k].closed) {
          const std::tuple<double, std::size_t, int, std::size_t> r{d2(at, p.back()), k, 1, 0};
          if (r < best) best = r;
        }
      }
    }
    const auto [dist, k, rev, v] = best;
    (void)dist;
    used[k] = 1;
    Polyline l = std::move(lines[k]);
    if (rev) flip(l);
    if (l.closed) rotate_loop(l, v);
    at = l.points.back();
    out.push_back(std::move(l));
  }
  lines.swap(out);
}

// 2-opt over block reversals; returns true when something improved.
bool two_opt(Polylines& lines, const cv::Point2d& home, long long& budget, OrderStats& st) {
  const std::size_t n = lines.size();
  bool any = false;
  for (bool improved = true; improved && budget > 0;) {
    improved = false;
    ++st.passes;
    for (std::size_t i = 0; i < n && budget > 0; ++i) {
      for (std::size_t j = i; j < n; ++j) {
        if (--budget < 0) break;
        ++st.evaluations;
        const cv::Point2d& prev = i == 0 ? home : lines[i - 1].points.back();
        const cv::Point2d& si = lines[i].points.front();
        const cv::Point2d& ej = lines[j].points.back();
        double before = cv::norm(prev - si), after = cv::norm(prev - ej);
        if (j + 1 < n) {
          const cv::Point2d& next = lines[j + 1].points.front();
          before += cv::norm(ej - next);
          after += cv::norm(si - next);
        }
        if (after < before - 1e-12) {
          std::reverse(lines.begin() + static_cast<std::ptrdiff_t>(i),
                       lines.begin() + static_cast<std::ptrdiff_t>(j) + 1);
          for (std::size_t k = i; k <= j; ++k) flip(lines[k]);
          improved = any = true;
        }
      }
    }
  }
  if (budget <= 0) st.budget_spent = true;
  return any;
}

// Moves each loop's seam to the vertex nearest to both neighbours; true when one moved.
bool reseat(Polylines& lines, const cv::Point2d& home) {
  bool moved = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (!lines[i].closed) continue;
    const auto& p = lines[i].points;
    const cv::Point2d& prev = i == 0 ? home : lines[i - 1].points.back();
    const bool has_next = i + 1 < lines.size();
    auto cost = [&](const cv::Point2d& v) {
      return cv::norm(prev - v) + (has_next ? cv::norm(v - lines[i + 1].points.front()) : 0.0);
    };
    std::size_t best = 0;
    double best_cost = cost(p[0]);
    for (std::size_t v = 1; v + 1 < p.size(); ++v) {
      const double c = cost(p[v]);
      if (c < best_cost - 1e-12) {
        best_cost = c;
        best = v;
      }
    }
    if (best != 0) {
      rotate_loop(lines[i], best);
      moved = true;
    }
  }
  return moved;
}

int join_consecutive(Polylines& lines, double radius) {
  if (radius <= 0 || lines.size() < 2) return 0;
  Polylines out;
  out.reserve(lines.size());
  int joins = 0;
  for (Polyline& l : lines) {
    if (!out.empty() && cv::norm(out.back().points.back() - l.points.front()) <= radius) {
      Polyline& dst = out.back();
      for (const auto& q : l.points)
        if (dst.points.back() != q) dst.points.push_back(q);
      dst.closed = false;  // a loop with a tail is drawn as one open stroke
      ++joins;
      continue;
    }
    out.push_back(std::move(l));
  }
  lines.swap(out);
  return joins;
}

}  // namespace

OrderStats order_strokes(Polylines& lines, const OrderOptions& o) {
  OrderStats st;
  std::erase_if(lines, [](const Polyline& l) { return l.points.size() < 2; });
  st.travel_given = pen_up_travel(lines, o.home);
  if (o.method != OrderMethod::none && !lines.empty()) {
    greedy(lines, o.home, o.seams);
    st.travel_greedy = pen_up_travel(lines, o.home);
    if (o.method == OrderMethod::two_opt) {
      long long budget = o.two_opt_budget;
      for (int round = 0; round < 3; ++round) {
        two_opt(lines, o.home, budget, st);
        if (!o.seams || !reseat(lines, o.home)) break;
      }
    }
  }
  st.joins = join_consecutive(lines, o.join_radius);
  st.travel_final = pen_up_travel(lines, o.home);
  return st;
}

}  // namespace sketchbot::vision
