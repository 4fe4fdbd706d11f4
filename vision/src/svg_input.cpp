#include "sketchbot/vision/svg_input.hpp"

#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xmlerror.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>
#include <set>
#include <string_view>

namespace sketchbot::vision {

namespace {

// 2×3 affine: x' = a x + c y + e, y' = b x + d y + f (SVG's matrix(a b c d e f)).
struct Affine {
  double a = 1, b = 0, c = 0, d = 1, e = 0, f = 0;
  [[nodiscard]] cv::Point2d apply(const cv::Point2d& p) const {
    return {a * p.x + c * p.y + e, b * p.x + d * p.y + f};
  }
  [[nodiscard]] Affine then(const Affine& m) const {  // this, then m... as matrices: *this · m
    return {a * m.a + c * m.b, b * m.a + d * m.b,     a * m.c + c * m.d,
            b * m.c + d * m.d, a * m.e + c * m.f + e, b * m.e + d * m.f + f};
  }
  // The largest stretch of the linear part: how much a local length can grow.
  [[nodiscard]] double max_scale() const {
    const double p = a * a + b * b, q = c * c + d * d, r = a * c + b * d;
    const double tr = p + q, det = p * q - r * r;
    return std::sqrt(std::max(0.0, 0.5 * (tr + std::sqrt(std::max(0.0, tr * tr - 4 * det)))));
  }
};

struct Failure {
  std::string msg;
};

std::string attr(xmlNode* n, const char* name) {
  xmlChar* v = xmlGetProp(n, reinterpret_cast<const xmlChar*>(name));
  if (!v) return {};
  std::string s(reinterpret_cast<const char*>(v));
  xmlFree(v);
  return s;
}
bool has_attr(xmlNode* n, const char* name) {
  return xmlHasProp(n, reinterpret_cast<const xmlChar*>(name)) != nullptr;
}
std::string name_of(xmlNode* n) {
  return reinterpret_cast<const char*>(n->name);
}
// An inkscape:label (any namespace prefix "label" from Inkscape's namespace).
std::string label_of(xmlNode* n) {
  for (xmlAttr* a = n->properties; a; a = a->next) {
    if (std::strcmp(reinterpret_cast<const char*>(a->name), "label") == 0 && a->ns &&
        std::strstr(reinterpret_cast<const char*>(a->ns->href), "inkscape")) {
      xmlChar* v = xmlNodeListGetString(n->doc, a->children, 1);
      std::string s = v ? reinterpret_cast<const char*>(v) : "";
      xmlFree(v);
      return s;
    }
  }
  return {};
}
// A CSS property from style="a: b; c: d", or the presentation attribute.
std::string property(xmlNode* n, const char* name) {
  const std::string style = attr(n, "style");
  const std::string key = name;
  std::size_t at = 0;
  while (at < style.size()) {
    std::size_t end = style.find(';', at);
    if (end == std::string::npos) end = style.size();
    const std::string_view decl(style.data() + at, end - at);
    const std::size_t colon = decl.find(':');
    if (colon != std::string_view::npos) {
      auto trim = [](std::string_view s) {
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())))
          s.remove_prefix(1);
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
        return s;
      };
      if (trim(decl.substr(0, colon)) == key) return std::string(trim(decl.substr(colon + 1)));
    }
    at = end + 1;
  }
  return attr(n, name);
}

// ---- numbers, lengths, lists -----------------------------------------------------------------

struct Scanner {
  std::string_view s;
  std::size_t i = 0;
  void skip_sep() {
    while (i < s.size() && (std::isspace(static_cast<unsigned char>(s[i])) || s[i] == ',')) ++i;
  }
  void skip_ws() {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  }
  [[nodiscard]] bool done() {
    skip_sep();
    return i >= s.size();
  }
  // An SVG number: sign, digits, fraction, exponent; "1.5.5" is two numbers.
  bool number(double& out) {
    skip_sep();
    const std::size_t start = i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    bool digits = false;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, digits = true;
    if (i < s.size() && s[i] == '.') {
      ++i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, digits = true;
    }
    if (!digits) {
      i = start;
      return false;
    }
    if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
      std::size_t j = i + 1;
      if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
      if (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) {
        while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
        i = j;
      }
    }
    const std::string tok(s.substr(start, i - start));
    char* end = nullptr;
    out = std::strtod(tok.c_str(), &end);
    return std::isfinite(out);
  }
  bool flag(bool& out) {  // an arc flag: a single 0 or 1, no separator needed after it
    skip_sep();
    if (i < s.size() && (s[i] == '0' || s[i] == '1')) {
      out = s[i++] == '1';
      return true;
    }
    return false;
  }
};

// A length in user units: a number with an optional absolute unit (CSS: 96 px to the inch).
std::optional<double> length(const std::string& v, double if_missing, bool* bad = nullptr) {
  if (v.empty()) return if_missing;
  Scanner sc{v};
  double x = 0;
  if (!sc.number(x)) {
    if (bad) *bad = true;
    return std::nullopt;
  }
  std::string unit(sc.s.substr(sc.i));
  while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.back()))) unit.pop_back();
  if (unit.empty() || unit == "px") return x;
  if (unit == "mm") return x * 96 / 25.4;
  if (unit == "cm") return x * 96 / 2.54;
  if (unit == "in") return x * 96;
  if (unit == "pt") return x * 96 / 72;
  if (unit == "pc") return x * 16;
  if (bad) *bad = true;
  return std::nullopt;
}
// Millimetres per unit of a root width/height, or 0 for none or a relative unit.
double mm_of(const std::string& v, double* value) {
  Scanner sc{v};
  double x = 0;
  if (!sc.number(x) || !(x > 0)) return 0;
  *value = x;
  std::string unit(sc.s.substr(sc.i));
  while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.back()))) unit.pop_back();
  if (unit.empty() || unit == "px") return 25.4 / 96;
  if (unit == "mm") return 1;
  if (unit == "cm") return 10;
  if (unit == "in") return 25.4;
  if (unit == "pt") return 25.4 / 72;
  if (unit == "pc") return 25.4 / 6;
  return 0;
}

std::optional<Affine> parse_transform(const std::string& t) {
  Affine m;
  Scanner sc{t};
  while (!sc.done()) {
    std::size_t b = sc.i;
    while (sc.i < t.size() && std::isalpha(static_cast<unsigned char>(t[sc.i]))) ++sc.i;
    const std::string fn = t.substr(b, sc.i - b);
    sc.skip_ws();
    if (sc.i >= t.size() || t[sc.i] != '(') return std::nullopt;
    ++sc.i;
    std::vector<double> v;
    double x = 0;
    while (sc.number(x)) v.push_back(x);
    sc.skip_sep();
    if (sc.i >= t.size() || t[sc.i] != ')') return std::nullopt;
    ++sc.i;
    const double rad = v.empty() ? 0 : v[0] * M_PI / 180;
    Affine k;
    if (fn == "matrix" && v.size() == 6) {
      k = {v[0], v[1], v[2], v[3], v[4], v[5]};
    } else if (fn == "translate" && (v.size() == 1 || v.size() == 2)) {
      k.e = v[0];
      k.f = v.size() == 2 ? v[1] : 0;
    } else if (fn == "scale" && (v.size() == 1 || v.size() == 2)) {
      k.a = v[0];
      k.d = v.size() == 2 ? v[1] : v[0];
    } else if (fn == "rotate" && (v.size() == 1 || v.size() == 3)) {
      const Affine r{std::cos(rad), std::sin(rad), -std::sin(rad), std::cos(rad), 0, 0};
      if (v.size() == 3) {
        k = Affine{1, 0, 0, 1, v[1], v[2]}.then(r).then(Affine{1, 0, 0, 1, -v[1], -v[2]});
      } else {
        k = r;
      }
    } else if (fn == "skewX" && v.size() == 1) {
      k.c = std::tan(rad);
    } else if (fn == "skewY" && v.size() == 1) {
      k.b = std::tan(rad);
    } else {
      return std::nullopt;
    }
    m = m.then(k);
  }
  return m;
}

// ---- the reader ------------------------------------------------------------------------------

struct Reader {
  Reader(const std::string& file, const SvgOptions& o) : file_name(file), opt(o) {}
  const std::string& file_name;
  const SvgOptions& opt;
  double tol = 0;  // root user units
  SvgDrawing out;
  std::size_t points = 0;
  std::set<std::string> notes;

  [[noreturn]] void fail_at(xmlNode* n, const std::string& what) {
    std::string id = attr(n, "id");
    throw Failure{file_name + ":" + std::to_string(xmlGetLineNo(n)) + ": <" + name_of(n) +
                  (id.empty() ? "" : " id=\"" + id + "\"") + ">: " + what};
  }
  xmlNode* current = nullptr;  // the element being read, for messages
  [[noreturn]] void too_many() {
    fail_at(current, "more than " + std::to_string(kMaxSvgPoints) + " points after flattening");
  }
  // Room for `more` points, counting what is drawn already.
  void grow(const std::vector<cv::Point2d>& pts, std::size_t more) {
    if (points + pts.size() + more > kMaxSvgPoints) too_many();
  }
  void emit(Polyline l, xmlNode* n) {
    if (l.points.size() < 2) return;
    points += l.points.size();
    if (points > kMaxSvgPoints)
      fail_at(n, "more than " + std::to_string(kMaxSvgPoints) + " points after flattening");
    for (const cv::Point2d& p : l.points)
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) fail_at(n, "a coordinate is not finite");
    out.lines.push_back(std::move(l));
  }
  double num(xmlNode* n, const char* name, double if_missing = 0) {
    bool bad = false;
    const std::string v = attr(n, name);
    const auto x = length(v, if_missing, &bad);
    if (!x) fail_at(n, std::string(name) + "=\"" + v + "\" is not a length in user units");
    return *x;
  }

  // Flattening, all in root user units (a Bézier's control points transform exactly).
  void cubic(std::vector<cv::Point2d>& pts, cv::Point2d p0, cv::Point2d p1, cv::Point2d p2,
             cv::Point2d p3, int depth = 0) {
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
  // An elliptical arc in local coordinates (centre, radii, x-axis rotation phi, from angle t0
  // over dt), appended through the CTM; the first point is not emitted.
  void arc(std::vector<cv::Point2d>& pts, const Affine& ctm, cv::Point2d c, double rx, double ry,
           double phi, double t0, double dt) {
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
  void ellipse(xmlNode* n, const Affine& ctm, double cx, double cy, double rx, double ry) {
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

  void path(xmlNode* n, const Affine& ctm) {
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
      fail_at(n,
              std::string("bad path data at character ") + std::to_string(sc.i + 1) + ": " + what);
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
        case 'S': {
          cv::Point2d c1 = (prev == 'C' || prev == 'S') ? 2 * cur - last_ctrl : cur;
          if (up == 'C') c1 = pt();
          const cv::Point2d c2 = pt(), p = pt();
          cubic(l.points, ctm.apply(cur), ctm.apply(c1), ctm.apply(c2), ctm.apply(p));
          last_ctrl = c2;
          cur = p;
          break;
        }
        case 'Q':
        case 'T': {
          cv::Point2d q = (prev == 'Q' || prev == 'T') ? 2 * cur - last_ctrl : cur;
          if (up == 'Q') q = pt();
          const cv::Point2d p = pt();
          // The quadratic as a cubic: control points 2/3 of the way to q.
          cubic(l.points, ctm.apply(cur), ctm.apply(cur + (2.0 / 3) * (q - cur)),
                ctm.apply(p + (2.0 / 3) * (q - p)), ctm.apply(p));
          last_ctrl = q;
          cur = p;
          break;
        }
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

  // SVG's endpoint arc (implementation notes F.6.5 and F.6.6: radii scaled up when too small).
  void arc_to(std::vector<cv::Point2d>& pts, const Affine& ctm, cv::Point2d p1, double rx,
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

  void shape(xmlNode* n, const Affine& ctm, const std::string& inherited_fill) {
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

  // A nested svg's viewport: x, y, width, height and viewBox (xMidYMid meet).
  Affine viewport(xmlNode* n) {
    Affine m{1, 0, 0, 1, num(n, "x"), num(n, "y")};
    const std::string vb = attr(n, "viewBox");
    if (vb.empty()) return m;
    Scanner sc{vb};
    double v[4];
    for (double& x : v)
      if (!sc.number(x)) fail_at(n, "viewBox=\"" + vb + "\" is not four numbers");
    if (!(v[2] > 0) || !(v[3] > 0)) fail_at(n, "a viewBox of no size");
    const double w = num(n, "width", v[2]), h = num(n, "height", v[3]);
    const double s = std::min(w / v[2], h / v[3]);
    return m.then(Affine{s, 0, 0, s, (w - v[2] * s) / 2 - v[0] * s, (h - v[3] * s) / 2 - v[1] * s});
  }

  bool hidden(xmlNode* n) {
    return property(n, "display") == "none" || property(n, "visibility") == "hidden" ||
           property(n, "visibility") == "collapse";
  }

  // `fill` is the inherited fill (SVG's initial value is black).
  void walk(xmlNode* parent, const Affine& ctm, int depth, bool top, const std::string& fill) {
    if (depth > 256) fail_at(parent, "nested more than 256 deep");
    for (xmlNode* n = parent->children; n; n = n->next) {
      if (n->type != XML_ELEMENT_NODE) continue;
      const std::string nm = name_of(n);
      if (hidden(n)) {
        if (nm == "g" && top) ++hidden_layers;
        continue;
      }
      std::string own_fill = property(n, "fill");
      if (own_fill.empty() || own_fill == "inherit") own_fill = fill;
      Affine m = ctm;
      if (has_attr(n, "transform")) {
        const std::string t = attr(n, "transform");
        const auto k = parse_transform(t);
        if (!k) fail_at(n, "transform=\"" + t + "\" is not a transform list");
        m = ctm.then(*k);
      }
      if (nm == "g" || nm == "a" || nm == "switch") {
        if (top && nm == "g" && !opt.layers.empty()) {
          const std::string id = attr(n, "id"), label = label_of(n);
          const bool wanted =
              std::find_if(opt.layers.begin(), opt.layers.end(), [&](const std::string& s) {
                return s == id || (!label.empty() && s == label);
              }) != opt.layers.end();
          if (!wanted) continue;
          if (!id.empty()) found.insert(id);
          if (!label.empty()) found.insert(label);
        }
        walk(n, m, depth + 1, false, own_fill);
      } else if (nm == "svg") {
        walk(n, m.then(viewport(n)), depth + 1, false, own_fill);
      } else if (top && !opt.layers.empty()) {
        continue;  // only the layers asked for
      } else if (nm == "path" || nm == "line" || nm == "polyline" || nm == "polygon" ||
                 nm == "rect" || nm == "circle" || nm == "ellipse") {
        shape(n, m, fill);
      } else if (nm == "text") {
        notes.insert("text is skipped: convert it to paths to draw it");
      } else if (nm == "image") {
        notes.insert("embedded images are skipped");
      } else if (nm == "use") {
        notes.insert("use references are skipped: unlink clones to draw them");
      }
      // defs, symbol, clipPath, mask, marker, pattern, style, metadata, title, desc, ...: nothing
    }
  }
  int hidden_layers = 0;
  std::set<std::string> found;
};

void quiet(void*, const char*, ...) {}

}  // namespace

bool looks_like_svg(std::span<const char> text) {
  std::string_view s(text.data(), std::min<std::size_t>(text.size(), 4096));
  if (s.substr(0, 3) == "\xEF\xBB\xBF") s.remove_prefix(3);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  if (!(s.starts_with("<?xml") || s.starts_with("<svg") || s.starts_with("<!--") ||
        s.starts_with("<!DOCTYPE")))
    return false;
  return s.find("<svg") != std::string_view::npos;
}

Result<SvgDrawing> read_svg(std::span<const char> text, const std::string& path,
                            const SvgOptions& options) {
  if (text.size() > kMaxSvgBytes)
    return fail(path + ": " + std::to_string(text.size() >> 20) + " MiB of SVG; at most " +
                std::to_string(kMaxSvgBytes >> 20) + " MiB are read");
  // No network, no DTD loading, no entity substitution; errors come back, not to stderr.
  // The first error is the one that explains the rest.
  struct First {
    bool set = false;
    int line = 0, column = 0;
    std::string msg;
  } first;
  xmlSetStructuredErrorFunc(&first, [](void* ctx, xmlErrorPtr e) {
    auto* f = static_cast<First*>(ctx);
    if (f->set || !e || e->level < XML_ERR_ERROR) return;
    f->set = true;
    f->line = e->line;
    f->column = e->int2;
    f->msg = e->message ? e->message : "not well-formed XML";
  });
  // libxml2 reports some errors (encoding) through its generic handler: not to stderr.
  xmlSetGenericErrorFunc(nullptr, quiet);
  xmlDocPtr doc = xmlReadMemory(text.data(), static_cast<int>(text.size()), path.c_str(), nullptr,
                                XML_PARSE_NONET | XML_PARSE_NOWARNING);
  xmlSetStructuredErrorFunc(nullptr, nullptr);
  xmlSetGenericErrorFunc(nullptr, nullptr);
  if (!doc || first.set) {
    if (doc) xmlFreeDoc(doc);
    std::string msg = first.set ? first.msg : "not well-formed XML";
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    return fail(path + ":" + std::to_string(first.line) + ":" + std::to_string(first.column) +
                ": " + msg);
  }
  struct Free {
    xmlDocPtr d;
    ~Free() { xmlFreeDoc(d); }
  } guard{doc};
  xmlNode* root = xmlDocGetRootElement(doc);
  if (!root || name_of(root) != "svg")
    return fail(path + ":" + std::to_string(root ? xmlGetLineNo(root) : 1) +
                ": the root element is <" + (root ? name_of(root) : std::string("none")) +
                ">, not <svg>");
  Reader rd(path, options);
  try {
    SvgPage page;
    double w = 0, h = 0;
    const double mm_w = mm_of(attr(root, "width"), &w);
    mm_of(attr(root, "height"), &h);
    const std::string vb = attr(root, "viewBox");
    if (!vb.empty()) {
      Scanner sc{vb};
      double v[4];
      for (double& x : v)
        if (!sc.number(x)) rd.fail_at(root, "viewBox=\"" + vb + "\" is not four numbers");
      page = {v[0], v[1], v[2], v[3], 0};
      if (mm_w > 0 && v[2] > 0) page.mm_per_unit = mm_w * w / v[2];
    } else {
      page = {0, 0, w, h, mm_w > 0 ? mm_w : 0};
      if (mm_w > 0) {  // without a viewBox a user unit is a CSS px
        page.w = *length(attr(root, "width"), 0);
        page.h = *length(attr(root, "height"), 0);
        page.mm_per_unit = 25.4 / 96;
      }
    }
    if (!(page.w > 0) || !(page.h > 0))
      rd.fail_at(root, "the page has no size (give width and height, or a viewBox)");
    rd.out.page = page;
    rd.tol = options.tolerance ? options.tolerance(page) : 0.01 * std::max(page.w, page.h);
    if (!(rd.tol > 0) || !std::isfinite(rd.tol))
      rd.fail_at(root, "a flattening tolerance of no size");
    rd.out.tolerance = rd.tol;
    std::string root_fill = property(root, "fill");
    rd.walk(root, Affine{}, 0, true, root_fill.empty() ? "black" : root_fill);
  } catch (const Failure& f) {
    return fail(f.msg);
  }
  for (const std::string& l : options.layers)
    if (!rd.found.count(l))
      return fail(path + ": no layer \"" + l + "\" (by id or inkscape:label)");
  if (rd.hidden_layers > 0)
    rd.notes.insert(std::to_string(rd.hidden_layers) + " hidden layer(s) skipped");
  if (rd.out.lines.empty()) return fail(path + ": nothing to draw: no visible line, shape or path");
  rd.out.notes.assign(rd.notes.begin(), rd.notes.end());
  return std::move(rd.out);
}

}  // namespace sketchbot::vision
