#include "sketchbot/motion/plan.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "sketchbot/config/yaml_reader.hpp"

namespace sketchbot::motion {

using config::Diagnostics;
using config::MapReader;
using config::Node;
using config::Reader;

std::size_t Plan::point_count() const {
  std::size_t n = 0;
  for (const Stroke& s : strokes) n += s.points_m.size();
  return n;
}

int Plan::pen_changes() const {
  int n = 0;
  for (std::size_t k = 1; k < strokes.size(); ++k) n += strokes[k].pen != strokes[k - 1].pen;
  return n;
}

std::string Plan::pen_label(int pen) const {
  if (pens.empty()) return "the pen";
  const Pen& p = pens[static_cast<std::size_t>(std::clamp<int>(pen, 0, int(pens.size()) - 1))];
  std::string out = "pen " + std::to_string(pen + 1);
  if (!p.name.empty() || !p.colour.empty()) {
    out += " (" + p.name;
    if (!p.colour.empty() && p.colour != p.name) out += (p.name.empty() ? "" : ", ") + p.colour;
    out += ")";
  }
  return out;
}

namespace {

constexpr double kMaxCoordinate_m = 10.0;

// The plan's `source` block: the image it came from, its size and the crop that was drawn.
void read_source(Reader& r, MapReader& src, PlanSource& out) {
  if (const Node* v = src.optional("image")) {
    if (auto s = r.string(*v, src.path("image"))) out.image = *s;
  }
  if (const Node* v = src.optional("width_px")) {
    if (auto w = r.integer_in(*v, src.path("width_px"), 0, 1 << 20)) {
      out.width_px = static_cast<int>(*w);
    }
  }
  if (const Node* v = src.optional("height_px")) {
    if (auto h = r.integer_in(*v, src.path("height_px"), 0, 1 << 20)) {
      out.height_px = static_cast<int>(*h);
    }
  }
  if (const Node* v = src.optional("crop_px")) {
    const std::string at = src.path("crop_px");
    if (r.fixed_list(*v, at, 4)) {
      std::array<int, 4> c{};
      bool good = true;
      for (std::size_t k = 0; k < 4; ++k) {
        auto n =
            r.integer_in(*v->items[k], at + "[" + std::to_string(k) + "]", k < 2 ? 0 : 1, 1 << 20);
        good = good && n.has_value();
        if (n) c[k] = static_cast<int>(*n);
      }
      const PlanSource& ps = out;
      if (good && ps.width_px > 0 && ps.height_px > 0 &&
          (c[0] + c[2] > ps.width_px || c[1] + c[3] > ps.height_px)) {
        r.error(*v, at,
                "the crop reaches outside the " + std::to_string(ps.width_px) + "x" +
                    std::to_string(ps.height_px) + " px image");
        good = false;
      }
      if (good) out.crop_px = c;
    }
  }
  src.finish();
}

// The plan's `pens` list: each a name and a colour.
void read_pens(Reader& r, const Node& list, std::vector<Pen>& out) {
  if (!r.list(list, "pens")) return;
  if (list.items.empty()) r.error(list, "pens", "an empty pen list (leave it out for one pen)");
  for (std::size_t i = 0; i < list.items.size(); ++i) {
    const Node& item = *list.items[i];
    const std::string path = Reader::item_path("pens", i);
    MapReader m(r, item, path, item.mark);
    if (!m.valid()) continue;
    Pen pen;
    if (const Node* v = m.optional("name")) {
      if (auto s = r.string(*v, m.path("name"))) pen.name = *s;
    }
    if (const Node* v = m.optional("colour")) {
      if (auto s = r.string(*v, m.path("colour"))) {
        if (!parse_colour(*s)) {
          r.error(*v, m.path("colour"),
                  "'" + *s + "' is not a colour (#rrggbb, #rgb, rgb(r, g, b) or a CSS basic name)");
        }
        pen.colour = *s;
      }
    }
    m.finish();
    out.push_back(std::move(pen));
  }
}

std::optional<Plan> read(const config::Document& doc, Diagnostics& diag) {
  Reader r(diag);
  Plan plan;
  plan.source_file = diag.file();
  MapReader top(r, doc.root());
  if (!top.valid()) return std::nullopt;
  if (const Node* v = top.required("version")) {
    if (auto ver = r.integer(*v, "version"); ver && *ver != kPlanVersion) {
      r.error(*v, "version",
              "unsupported plan version " + std::to_string(*ver) + " (this build reads " +
                  std::to_string(kPlanVersion) + ")");
    }
  }
  if (const Node* v = top.required("units")) {
    if (auto u = r.string(*v, "units"); u && *u != "m") {
      r.error(*v, "units", "expected 'm' (plans are in metres), got '" + *u + "'");
    }
  }
  if (const Node* v = top.required("frame")) {
    if (auto f = r.string(*v, "frame"); f && *f != "table") {
      r.error(*v, "frame", "expected 'table' (plans are in the table frame), got '" + *f + "'");
    }
  }
  if (auto src = top.optional_map("source")) read_source(r, *src, plan.source);
  if (const Node* pens = top.optional("pens")) read_pens(r, *pens, plan.pens);
  if (auto reg = top.optional_map("region_m")) {
    const Node* x = reg->required("x");
    const Node* y = reg->required("y");
    if (x != nullptr && y != nullptr) {
      auto xs = r.numbers<2>(*x, reg->path("x"));
      auto ys = r.numbers<2>(*y, reg->path("y"));
      if (xs && ys) plan.region_m = std::array<double, 4>{(*xs)[0], (*xs)[1], (*ys)[0], (*ys)[1]};
    }
    reg->finish();
  }
  const Node* strokes = top.required("strokes");
  top.finish();
  if (strokes != nullptr && r.list(*strokes, "strokes")) {
    for (std::size_t i = 0; i < strokes->items.size(); ++i) {
      const Node& item = *strokes->items[i];
      const std::string path = Reader::item_path("strokes", i);
      MapReader m(r, item, path, item.mark);
      if (!m.valid()) continue;
      Stroke st;
      st.mark = item.mark;
      if (const Node* v = m.optional("closed")) {
        if (auto c = r.boolean(*v, m.path("closed"))) st.closed = *c;
      }
      if (const Node* v = m.optional("pen")) {
        if (plan.pens.empty()) {
          r.error(*v, m.path("pen"), "a stroke names a pen, but the plan lists no pens");
        } else if (auto k = r.integer_in(*v, m.path("pen"), 1,
                                         static_cast<std::int64_t>(plan.pens.size()))) {
          st.pen = static_cast<int>(*k) - 1;
        }
      }
      if (const Node* pts = m.required("points")) {
        const std::string ppath = m.path("points");
        if (r.list(*pts, ppath)) {
          if (pts->items.size() < 2) {
            r.error(*pts, ppath,
                    "a stroke needs at least 2 points, got " + std::to_string(pts->items.size()));
          }
          for (std::size_t k = 0; k < pts->items.size(); ++k) {
            auto p = r.numbers<2>(*pts->items[k], Reader::item_path(ppath, k));
            if (!p) continue;
            if (std::abs((*p)[0]) > kMaxCoordinate_m || std::abs((*p)[1]) > kMaxCoordinate_m) {
              r.error(*pts->items[k], Reader::item_path(ppath, k),
                      "a point more than 10 m from the table origin is not on a table");
              continue;
            }
            st.points_m.push_back(*p);
          }
        }
      }
      m.finish();
      plan.strokes.push_back(std::move(st));
    }
    if (strokes->items.empty()) r.error(*strokes, "strokes", "the plan has no strokes");
  }
  if (!diag.ok()) return std::nullopt;
  return plan;
}

}  // namespace

std::optional<Plan> parse_plan(std::string_view yaml_text, Diagnostics& diag) {
  auto doc = config::Document::parse(yaml_text, diag);
  if (!doc) return std::nullopt;
  return read(*doc, diag);
}

std::optional<Plan> load_plan(const std::string& path, Diagnostics& diag) {
  auto doc = config::Document::load(path, diag);
  if (!doc) return std::nullopt;
  return read(*doc, diag);
}

std::string plan_to_yaml(const Plan& plan) {
  std::string out =
      "# sketchbot stroke plan (docs/plan-format.md)\nversion: 1\nunits: m\nframe: table\n";
  char buf[160];
  if (!plan.source.image.empty() || plan.source.width_px > 0) {
    out += "source:\n  image: \"";
    for (char c : plan.source.image) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    std::snprintf(buf, sizeof buf, "\"\n  width_px: %d\n  height_px: %d\n", plan.source.width_px,
                  plan.source.height_px);
    out += buf;
    if (const auto& c = plan.source.crop_px) {
      std::snprintf(buf, sizeof buf, "  crop_px: [%d, %d, %d, %d]\n", (*c)[0], (*c)[1], (*c)[2],
                    (*c)[3]);
      out += buf;
    }
  }
  if (plan.region_m) {
    const auto& g = *plan.region_m;
    std::snprintf(buf, sizeof buf, "region_m: {x: [%.9g, %.9g], y: [%.9g, %.9g]}\n", g[0], g[1],
                  g[2], g[3]);
    out += buf;
  }
  if (!plan.pens.empty()) {
    out += "pens:\n";
    for (const Pen& p : plan.pens) {
      out += "  - {name: \"";
      for (char c : p.name) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
      }
      out += "\", colour: \"" + p.colour + "\"}\n";
    }
  }
  out += "strokes:\n";
  const bool pens = plan.pens.size() > 1;
  for (const Stroke& s : plan.strokes) {
    out += "  - ";
    if (pens) {
      std::snprintf(buf, sizeof buf, "pen: %d\n    ", s.pen + 1);
      out += buf;
    }
    out += s.closed ? "closed: true\n    points: [" : "points: [";
    for (std::size_t k = 0; k < s.points_m.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%s[%.9f, %.9f]", k == 0 ? "" : ", ", s.points_m[k][0],
                    s.points_m[k][1]);
      out += buf;
    }
    out += "]\n";
  }
  return out;
}

}  // namespace sketchbot::motion
