#include "sketchbot/vision/svg_input.hpp"

#include "svg_reader.hpp"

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

#include "sketchbot/core/colour.hpp"

namespace sketchbot::vision {

namespace svgread {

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

// An Inkscape layer: inkscape:groupmode="layer".
bool is_layer(xmlNode* n) {
  for (xmlAttr* a = n->properties; a; a = a->next) {
    if (std::strcmp(reinterpret_cast<const char*>(a->name), "groupmode") == 0 && a->ns &&
        std::strstr(reinterpret_cast<const char*>(a->ns->href), "inkscape")) {
      xmlChar* v = xmlNodeListGetString(n->doc, a->children, 1);
      const bool layer = v && std::strcmp(reinterpret_cast<const char*>(v), "layer") == 0;
      xmlFree(v);
      return layer;
    }
  }
  return false;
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

// A length in user units: a number with an optional absolute unit (CSS: 96 px to the inch).
std::optional<double> length(const std::string& v, double if_missing, bool* bad) {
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

Affine Reader::viewport(xmlNode* n) {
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

bool Reader::hidden(xmlNode* n) {
  return property(n, "display") == "none" || property(n, "visibility") == "hidden" ||
         property(n, "visibility") == "collapse";
}

Reader::PenKey Reader::pen_key(xmlNode* n) {
  std::string stroke = property(n, "stroke");
  if (stroke.empty() || stroke == "inherit") stroke = stroke_ctx;
  std::string fill = property(n, "fill");
  if (fill.empty() || fill == "inherit") fill = fill_ctx;
  const std::string& css = stroke != "none" ? stroke : fill != "none" ? fill : stroke;
  auto rgb = core::parse_colour(css);
  if (!rgb && css != "none") notes.insert("colour '" + css + "' is not read: drawn as black");
  PenKey k{layer_ctx, core::colour_hex(rgb.value_or(std::array<unsigned char, 3>{0, 0, 0}))};
  if (k.layer >= 0 && layers[static_cast<std::size_t>(k.layer)].colour.empty())
    layers[static_cast<std::size_t>(k.layer)].colour = k.colour;
  return k;
}

namespace {
// A layer's number: "2 red" → 2 (AxiDraw's layer numbering), or -1.
long layer_number(const std::string& name) {
  std::size_t i = 0;
  while (i < name.size() && std::isdigit(static_cast<unsigned char>(name[i]))) ++i;
  if (i == 0 || i > 9) return -1;
  return std::stol(name.substr(0, i));
}
}  // namespace

void Reader::resolve_pens() {
  std::vector<SvgPen> pens;
  std::vector<int> of_layer(layers.size(), -1);
  std::vector<std::size_t> order(layers.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const long na = layer_number(layers[a].name), nb = layer_number(layers[b].name);
    if (na < 0 || nb < 0) return na >= 0 && nb < 0;  // numbered first
    return na < nb;
  });
  std::vector<bool> used(layers.size(), false);
  for (const PenKey& k : line_keys)
    if (k.layer >= 0) used[static_cast<std::size_t>(k.layer)] = true;
  // A pen is a colour: layers drawn in the same colour share the first one's pen (no change
  // between them), and so do lines outside every layer.
  const auto pen_of = [&](const std::string& colour) {
    for (std::size_t i = 0; i < pens.size(); ++i)
      if (pens[i].colour == colour) return static_cast<int>(i);
    return -1;
  };
  for (std::size_t i : order) {
    if (!used[i]) continue;  // a layer that draws nothing is no pen
    of_layer[i] = pen_of(layers[i].colour);
    if (of_layer[i] < 0) {
      of_layer[i] = static_cast<int>(pens.size());
      pens.push_back({layers[i].name, layers[i].colour});
    }
  }
  std::vector<int> line_pen;
  line_pen.reserve(line_keys.size());
  for (const PenKey& k : line_keys) {
    int p = k.layer >= 0 ? of_layer[static_cast<std::size_t>(k.layer)] : pen_of(k.colour);
    if (p < 0) {
      p = static_cast<int>(pens.size());
      pens.push_back({k.colour, k.colour});
    }
    line_pen.push_back(p);
  }
  if (pens.size() > 1) {
    out.pens = std::move(pens);
    out.line_pen = std::move(line_pen);
  }
}

void Reader::walk(xmlNode* parent, const Affine& ctm, int depth, bool top,
                  const std::string& fill) {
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
    std::string own_stroke = property(n, "stroke");
    if (own_stroke.empty() || own_stroke == "inherit") own_stroke = stroke_ctx;
    // The context a group's children inherit: its stroke and fill, and its layer.
    struct Context {
      Reader& rd;
      std::string stroke, fill;
      int layer;
      ~Context() {
        rd.stroke_ctx = std::move(stroke);
        rd.fill_ctx = std::move(fill);
        rd.layer_ctx = layer;
      }
    } saved{*this, stroke_ctx, fill_ctx, layer_ctx};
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
      if (top && nm == "g" && is_layer(n)) {
        std::string name = label_of(n);
        if (name.empty()) name = attr(n, "id");
        for (char& c : name)
          if (static_cast<unsigned char>(c) < 0x20) c = ' ';
        if (!name.empty() && name.front() == '%' && opt.layers.empty()) {
          notes.insert("layers whose name starts with % are notes, not drawn");
          continue;
        }
        layer_ctx = static_cast<int>(layers.size());
        layers.push_back({name, ""});
      }
      stroke_ctx = own_stroke;
      fill_ctx = own_fill;
      walk(n, m, depth + 1, false, own_fill);
    } else if (nm == "svg") {
      stroke_ctx = own_stroke;
      fill_ctx = own_fill;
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

}  // namespace svgread

using namespace svgread;

namespace {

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
    rd.fill_ctx = root_fill.empty() ? "black" : root_fill;
    const std::string root_stroke = property(root, "stroke");
    if (!root_stroke.empty() && root_stroke != "inherit") rd.stroke_ctx = root_stroke;
    rd.walk(root, Affine{}, 0, true, rd.fill_ctx);
  } catch (const Failure& f) {
    return fail(f.msg);
  }
  for (const std::string& l : options.layers)
    if (!rd.found.count(l))
      return fail(path + ": no layer \"" + l + "\" (by id or inkscape:label)");
  if (rd.hidden_layers > 0)
    rd.notes.insert(std::to_string(rd.hidden_layers) + " hidden layer(s) skipped");
  if (rd.out.lines.empty()) return fail(path + ": nothing to draw: no visible line, shape or path");
  rd.resolve_pens();
  rd.out.notes.assign(rd.notes.begin(), rd.notes.end());
  return std::move(rd.out);
}

}  // namespace sketchbot::vision
