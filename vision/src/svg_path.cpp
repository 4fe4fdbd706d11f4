// SVG shapes and path data (lines, curves, arcs, ellipses) flattened to polylines within the
// tolerance (svg_reader.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>

#include "svg_reader.hpp"

namespace sketchbot::vision::svgread {

void Reader::cubic(std::vector<cv::Point2d>& pts, cv::Point2d p0, cv::Point2d p1, cv::Point2d p2,
                   cv::Point2d p3, int depth) {
  auto dist = [](cv::Point2d p, cv::Point2d a, cv::Point2d b) {
    const cv::Point2d ab = b - a;
    const double l = cv::norm(ab);
    return l > 0 ? std::abs((p - a).cross(ab)) / l : cv::norm(p - a);
  };
  // The curve lies in the control points' hull: both within tol of the chord is enough.
  if (depth >= 18 || std::max(dist(p1, p0, p3), dist(p2, p0, p3)) <= tol) {
    grow(pts, 1);
    pts.push_back(p3);
    return;
  }
  const cv::Point2d a = 0.5 * (p0 + p1), b = 0.5 * (p1 + p2), c = 0.5 * (p2 + p3);
  const cv::Point2d d = 0.5 * (a + b), e = 0.5 * (b + c), m = 0.5 * (d + e);
  cubic(pts, p0, a, d, m, depth + 1);
  cubic(pts, m, e, c, p3, depth + 1);
}

void Reader::arc(std::vector<cv::Point2d>& pts, const Affine& ctm, cv::Point2d c, double rx,
                 double ry, double phi, double t0, double dt) {
  const double r = std::max(rx, ry) * ctm.max_scale();
  // The chord's sagitta r (1 − cos(step / 2)) is the tolerance; a quarter turn at most.
  double step = r > tol ? 2 * std::acos(1 - tol / r) : M_PI / 2;
  if (!(step > 0)) step = 1e-9;
  const double count = std::ceil(std::abs(dt) / std::min(step, M_PI / 2));
  if (!(count <= static_cast<double>(kMaxSvgPoints))) too_many();
  const int n = std::max(1, static_cast<int>(count));
  grow(pts, static_cast<std::size_t>(n));
  const double cp = std::cos(phi), sp = std::sin(phi);
  for (int k = 1; k <= n; ++k) {
    const double t = t0 + dt * k / n;
    const cv::Point2d q(c.x + rx * std::cos(t) * cp - ry * std::sin(t) * sp,
                        c.y + rx * std::cos(t) * sp + ry * std::sin(t) * cp);
    pts.push_back(ctm.apply(q));
  }
}

void Reader::ellipse(xmlNode* n, const Affine& ctm, double cx, double cy, double rx, double ry) {
  if (rx < 0 || ry < 0) fail_at(n, "a negative radius");
  if (rx == 0 || ry == 0) return;  // draws nothing (SVG)
  Polyline l;
  l.closed = true;
  l.points.push_back(ctm.apply({cx + rx, cy}));
  arc(l.points, ctm, {cx, cy}, rx, ry, 0, 0, 2 * M_PI);
  l.points.back() = l.points.front();
  ++out.shapes;
  emit(std::move(l), n);
}

void Reader::path(xmlNode* n, const Affine& ctm) {
  const std::string d = attr(n, "d");
  Scanner sc{d};
  cv::Point2d cur(0, 0), start(0, 0), last_ctrl(0, 0);
  char prev = 0;
  Polyline l;
  bool drew = false;
  auto flush = [&](bool closed) {
    if (l.points.size() >= 2) {
      l.closed = closed && l.points.size() >= 3;
      if (l.closed && l.points.front() != l.points.back()) l.points.push_back(l.points.front());
      drew = true;
      emit(std::move(l), n);
    }
    l = Polyline{};
  };
  auto bad = [&](const char* what) {
    fail_at(n, std::string("bad path data at character ") + std::to_string(sc.i + 1) + ": " + what);
  };
  char cmd = 0;
  while (!sc.done()) {
    const char ch = d[sc.i];
    if (std::isalpha(static_cast<unsigned char>(ch))) {
      if (std::strchr("MmLlHhVvCcSsQqTtAaZz", ch) == nullptr) bad("an unknown command");
      if (cmd == 0 && ch != 'M' && ch != 'm') bad("it must begin with a moveto (M or m)");
      cmd = ch;
      ++sc.i;
    } else if (cmd == 0) {
      bad("it must begin with a moveto (M or m)");
    } else if (cmd == 'Z' || cmd == 'z') {
      bad("a number after closepath");
    }
    const bool rel = std::islower(static_cast<unsigned char>(cmd)) != 0;
    const cv::Point2d base = rel ? cur : cv::Point2d(0, 0);
    auto need = [&](double& v) {
      if (!sc.number(v)) bad("a number is missing");
    };
    auto pt = [&] {
      double x = 0, y = 0;
      need(x);
      need(y);
      return base + cv::Point2d(x, y);
    };
    const char up = static_cast<char>(std::toupper(static_cast<unsigned char>(cmd)));
    grow(l.points, 2);
    if (l.points.empty() && up != 'M' && up != 'Z') l.points.push_back(ctm.apply(cur));
    switch (up) {
      case 'M': {
        flush(false);
        cur = start = pt();
        l.points.push_back(ctm.apply(cur));
        cmd = rel ? 'l' : 'L';  // further pairs are lines
        break;
      }
      case 'L':
        cur = pt();
        l.points.push_back(ctm.apply(cur));
        break;
      case 'H':
      case 'V': {  // one coordinate; the other stays
        double v = 0;
        need(v);
        double& c = up == 'H' ? cur.x : cur.y;
        c = rel ? c + v : v;
        l.points.push_back(ctm.apply(cur));
        break;
      }
      case 'C':
      case 'S':
      case 'Q':
      case 'T':
        curve_to(l.points, ctm, up, prev, pt, cur, last_ctrl);
        break;
      case 'A': {
        double rx = 0, ry = 0, rot = 0;
        bool large = false, sweep = false;
        need(rx);
        need(ry);
        need(rot);
        if (!sc.flag(large) || !sc.flag(sweep)) bad("an arc flag must be 0 or 1");
        const cv::Point2d p = pt();
        arc_to(l.points, ctm, cur, std::abs(rx), std::abs(ry), rot * M_PI / 180, large, sweep, p);
        cur = p;
        break;
      }
      case 'Z':
        if (!l.points.empty() && l.points.back() != ctm.apply(start))
          l.points.push_back(ctm.apply(start));
        flush(true);
        cur = start;
        break;
    }
    prev = up;
  }
  flush(false);
  if (drew) ++out.shapes;
}

void Reader::curve_to(std::vector<cv::Point2d>& pts, const Affine& ctm, char up, char prev,
                      const std::function<cv::Point2d()>& pt, cv::Point2d& cur,
                      cv::Point2d& last_ctrl) {
  if (up == 'C' || up == 'S') {
    cv::Point2d c1 = (prev == 'C' || prev == 'S') ? 2 * cur - last_ctrl : cur;
    if (up == 'C') c1 = pt();
    const cv::Point2d c2 = pt(), p = pt();
    cubic(pts, ctm.apply(cur), ctm.apply(c1), ctm.apply(c2), ctm.apply(p));
    last_ctrl = c2;
    cur = p;
    return;
  }
  cv::Point2d q = (prev == 'Q' || prev == 'T') ? 2 * cur - last_ctrl : cur;
  if (up == 'Q') q = pt();
  const cv::Point2d p = pt();
  // The quadratic as a cubic: control points 2/3 of the way to q.
  cubic(pts, ctm.apply(cur), ctm.apply(cur + (2.0 / 3) * (q - cur)),
        ctm.apply(p + (2.0 / 3) * (q - p)), ctm.apply(p));
  last_ctrl = q;
  cur = p;
}

void Reader::arc_to(std::vector<cv::Point2d>& pts, const Affine& ctm, cv::Point2d p1, double rx,
                    double ry, double phi, bool large, bool sweep, cv::Point2d p2) {
  if (p1 == p2) return;
  if (rx == 0 || ry == 0) {
    pts.push_back(ctm.apply(p2));
    return;
  }
  const double cp = std::cos(phi), sp = std::sin(phi);
  const cv::Point2d h = 0.5 * (p1 - p2);
  const double x1 = cp * h.x + sp * h.y, y1 = -sp * h.x + cp * h.y;
  const double lambda = x1 * x1 / (rx * rx) + y1 * y1 / (ry * ry);
  if (lambda > 1) {
    rx *= std::sqrt(lambda);
    ry *= std::sqrt(lambda);
  }
  const double num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1;
  const double den = rx * rx * y1 * y1 + ry * ry * x1 * x1;
  double k = den > 0 ? std::sqrt(std::max(0.0, num / den)) : 0;
  if (large == sweep) k = -k;
  const double cxp = k * rx * y1 / ry, cyp = -k * ry * x1 / rx;
  const cv::Point2d c(cp * cxp - sp * cyp + 0.5 * (p1.x + p2.x),
                      sp * cxp + cp * cyp + 0.5 * (p1.y + p2.y));
  auto angle = [](double ux, double uy, double vx, double vy) {
    return std::atan2(ux * vy - uy * vx, ux * vx + uy * vy);
  };
  const double t1 = angle(1, 0, (x1 - cxp) / rx, (y1 - cyp) / ry);
  double dt = angle((x1 - cxp) / rx, (y1 - cyp) / ry, (-x1 - cxp) / rx, (-y1 - cyp) / ry);
  if (!sweep && dt > 0) dt -= 2 * M_PI;
  if (sweep && dt < 0) dt += 2 * M_PI;
  arc(pts, ctm, c, rx, ry, phi, t1, dt);
  pts.back() = ctm.apply(p2);  // exactly at the end point
}

void Reader::shape(xmlNode* n, const Affine& ctm, const std::string& inherited_fill) {
  current = n;
  const std::string nm = name_of(n);
  std::string fill = property(n, "fill");
  if (fill.empty() || fill == "inherit") fill = inherited_fill;
  if (fill != "none" && nm != "line")
    notes.insert("fill is ignored: shapes are drawn by their outline");
  if (!property(n, "stroke-width").empty()) notes.insert("stroke widths are ignored");
  if (!property(n, "stroke").empty() && property(n, "stroke") != "none")
    notes.insert("stroke colours are ignored: one pen draws everything");
  if (nm == "path") {
    path(n, ctm);
  } else if (nm == "line") {
    Polyline l;
    l.points = {ctm.apply({num(n, "x1"), num(n, "y1")}), ctm.apply({num(n, "x2"), num(n, "y2")})};
    ++out.shapes;
    emit(std::move(l), n);
  } else if (nm == "polyline" || nm == "polygon") {
    const std::string v = attr(n, "points");
    Scanner sc{v};
    Polyline l;
    double x = 0, y = 0;
    while (sc.number(x)) {
      if (!sc.number(y)) fail_at(n, "points has an odd count of numbers");
      l.points.push_back(ctm.apply({x, y}));
    }
    if (!sc.done()) fail_at(n, "points holds something other than numbers");
    if (nm == "polygon" && l.points.size() >= 3) {
      l.points.push_back(l.points.front());
      l.closed = true;
    }
    ++out.shapes;
    emit(std::move(l), n);
  } else if (nm == "rect") {
    const double x = num(n, "x"), y = num(n, "y"), w = num(n, "width"), h = num(n, "height");
    if (w < 0 || h < 0) fail_at(n, "a negative width or height");
    if (w == 0 || h == 0) return;
    // Rounded corners: rx and ry default to each other, at most half the side.
    double rx = has_attr(n, "rx") ? num(n, "rx") : -1, ry = has_attr(n, "ry") ? num(n, "ry") : -1;
    if (rx < 0) rx = ry;
    if (ry < 0) ry = rx;
    rx = std::clamp(rx, 0.0, w / 2);
    ry = std::clamp(ry, 0.0, h / 2);
    Polyline l;
    l.closed = true;
    if (rx == 0 || ry == 0) {
      for (cv::Point2d q : {cv::Point2d(x, y), {x + w, y}, {x + w, y + h}, {x, y + h}, {x, y}})
        l.points.push_back(ctm.apply(q));
    } else {
      l.points.push_back(ctm.apply({x + rx, y}));
      l.points.push_back(ctm.apply({x + w - rx, y}));
      arc(l.points, ctm, {x + w - rx, y + ry}, rx, ry, 0, -M_PI / 2, M_PI / 2);
      l.points.push_back(ctm.apply({x + w, y + h - ry}));
      arc(l.points, ctm, {x + w - rx, y + h - ry}, rx, ry, 0, 0, M_PI / 2);
      l.points.push_back(ctm.apply({x + rx, y + h}));
      arc(l.points, ctm, {x + rx, y + h - ry}, rx, ry, 0, M_PI / 2, M_PI / 2);
      l.points.push_back(ctm.apply({x, y + ry}));
      arc(l.points, ctm, {x + rx, y + ry}, rx, ry, 0, M_PI, M_PI / 2);
      l.points.back() = l.points.front();
    }
    ++out.shapes;
    emit(std::move(l), n);
  } else if (nm == "circle") {
    const double r = num(n, "r");
    ellipse(n, ctm, num(n, "cx"), num(n, "cy"), r, r);
  } else if (nm == "ellipse") {
    ellipse(n, ctm, num(n, "cx"), num(n, "cy"), num(n, "rx"), num(n, "ry"));
  }
}

}  // namespace sketchbot::vision::svgread
