#include "flags.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sketchbot::tools {

namespace {

constexpr std::size_t kHelpColumn = 27;  // where a flag's help starts
constexpr std::size_t kWidth = 92;       // --help's lines end by here

std::vector<std::string> split_names(const std::string& names) {
  std::vector<std::string> out;
  std::string_view rest = names;
  while (!rest.empty()) {
    const std::size_t c = rest.find(',');
    std::string_view one = rest.substr(0, c);
    while (!one.empty() && one.front() == ' ') one.remove_prefix(1);
    while (!one.empty() && one.back() == ' ') one.remove_suffix(1);
    if (!one.empty()) out.emplace_back(one);
    rest = c == std::string_view::npos ? std::string_view{} : rest.substr(c + 1);
  }
  return out;
}

// `text` wrapped into lines that start at kHelpColumn; the first line continues `out`.
void wrap(std::string& out, std::string_view text) {
  std::size_t col = out.size() - (out.rfind('\n') == std::string::npos ? 0 : out.rfind('\n') + 1);
  bool first = true;
  while (!text.empty()) {
    const std::size_t sp = text.find(' ');
    const std::string_view word = text.substr(0, sp);
    text = sp == std::string_view::npos ? std::string_view{} : text.substr(sp + 1);
    if (!first && col + 1 + word.size() > kWidth) {
      out += '\n';
      out.append(kHelpColumn, ' ');
      col = kHelpColumn;
      first = true;
    }
    if (!first) {
      out += ' ';
      ++col;
    }
    out += word;
    col += word.size();
    first = false;
  }
}

}  // namespace

Flags::Flags(std::string head, std::string tail) : head_(std::move(head)), tail_(std::move(tail)) {}

Flags& Flags::section(std::string title) {
  sections_.push_back(std::move(title));
  return *this;
}

Flags& Flags::add(std::string names, std::string value, std::string help, FlagSetter set) {
  Flag f;
  f.names = split_names(names);
  f.shown = names + (value.empty() ? "" : " " + value);
  f.help = std::move(help);
  f.switch_ = value.empty();
  f.set = std::move(set);
  f.section = sections_.empty() ? 0 : sections_.size() - 1;
  flags_.push_back(std::move(f));
  return *this;
}

Flags& Flags::on(std::string names, std::string help, bool& target, bool to) {
  return add(std::move(names), "", std::move(help), [&target, to](std::string_view) -> Result<> {
    target = to;
    return ok();
  });
}

Flags& Flags::on(std::string names, std::string help, std::function<void()> set) {
  return add(std::move(names), "", std::move(help),
             [set = std::move(set)](std::string_view) -> Result<> {
               set();
               return ok();
             });
}

const Flags::Flag* Flags::find(std::string_view name) const {
  for (const Flag& f : flags_)
    for (const std::string& n : f.names)
      if (n == name) return &f;
  return nullptr;
}

Result<> Flags::parse(const std::vector<std::string_view>& args, bool& help,
                      const std::function<Result<>(std::string_view)>& positional) const {
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view a = args[i];
    if (a == "-h" || a == "--help") {
      help = true;
      return ok();
    }
    // --flag=value gives the value in the same word.
    std::optional<std::string_view> inline_value;
    if (const std::size_t eq = a.find('='); a.starts_with("--") && eq != std::string_view::npos) {
      inline_value = a.substr(eq + 1);
      a = a.substr(0, eq);
    }
    const Flag* f = find(a);
    if (f == nullptr) {
      if (!a.empty() && a[0] == '-' && a != "-")
        return fail("unknown option " + std::string(args[i]) + " (see --help)");
      if (Result<> p = positional(a); !p) return p;
      continue;
    }
    std::string_view v;
    if (f->switch_ && inline_value) return fail(std::string(a) + " takes no value");
    if (!f->switch_) {
      if (inline_value) {
        v = *inline_value;
      } else if (i + 1 >= args.size()) {
        return fail(std::string(a) + " needs a value");
      } else {
        v = args[++i];
      }
    }
    if (Result<> s = f->set(v); !s) {
      if (!s.error().empty() && s.error()[0] == '-') return s;
      return fail(std::string(a) + ": '" + std::string(v) + "' is not " + s.error());
    }
  }
  return ok();
}

std::string Flags::help() const {
  std::string out = head_;
  for (std::size_t s = 0; s < std::max<std::size_t>(1, sections_.size()); ++s) {
    if (s < sections_.size()) out += sections_[s] + "\n";
    for (const Flag& f : flags_) {
      if (f.section != s) continue;
      out += "  " + f.shown;
      if (out.size() - out.rfind('\n') - 1 + 2 > kHelpColumn) {
        out += '\n';
        out.append(kHelpColumn, ' ');
      } else {
        out.append(kHelpColumn - (out.size() - out.rfind('\n') - 1), ' ');
      }
      wrap(out, f.help);
      out += '\n';
    }
  }
  return out + tail_;
}

Result<> no_words(std::string_view word) {
  return fail("unknown argument '" + std::string(word) + "' (see --help)");
}

int read_command_line(const Flags& flags, const std::vector<std::string_view>& args, bool& help,
                      const std::function<Result<>(std::string_view)>& positional,
                      const char* program) {
  const Result<> parsed = flags.parse(args, help, positional);
  if (help) {
    std::fputs(flags.help().c_str(), stdout);
    return 0;
  }
  if (!parsed) {
    std::fprintf(stderr, "%s: %s\n", program, parsed.error().c_str());
    return 2;
  }
  return -1;
}

bool parse_number(std::string_view s, double& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end && std::isfinite(out);
}

bool parse_integer(std::string_view s, long long& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end;
}

FlagSetter text(std::string& target, std::string what) {
  return [&target, what = std::move(what)](std::string_view v) -> Result<> {
    if (v.empty()) return fail(what);
    target = std::string(v);
    return ok();
  };
}

FlagSetter number(double& target, double lo, double hi, std::string what, double scale) {
  return [&target, lo, hi, what = std::move(what), scale](std::string_view v) -> Result<> {
    double x = 0;
    if (!parse_number(v, x) || !(x >= lo) || !(x <= hi)) return fail(what);
    target = x * scale;
    return ok();
  };
}

namespace {
template <class I>
FlagSetter integer_of(I& target, long long lo, long long hi) {
  return [&target, lo, hi](std::string_view v) -> Result<> {
    long long n = 0;
    if (!parse_integer(v, n) || n < lo || n > hi)
      return fail("an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    target = static_cast<I>(n);
    return ok();
  };
}
}  // namespace

FlagSetter integer(int& target, long long lo, long long hi) {
  return integer_of(target, lo, hi);
}
FlagSetter integer(long long& target, long long lo, long long hi) {
  return integer_of(target, lo, hi);
}

FlagSetter word_or_integer(int& target, std::string word, int word_value, long long lo,
                           long long hi) {
  const std::string what =
      word + " or an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return
      [&target, word = std::move(word), word_value, lo, hi, what](std::string_view v) -> Result<> {
        long long n = 0;
        if (v == word) {
          target = word_value;
        } else if (parse_integer(v, n) && n >= lo && n <= hi) {
          target = static_cast<int>(n);
        } else {
          return fail(what);
        }
        return ok();
      };
}

FlagSetter pair(std::optional<std::array<double, 2>>& target, char sep, std::string what,
                std::function<bool(const std::array<double, 2>&)> valid) {
  return [&target, sep, what = std::move(what),
          valid = std::move(valid)](std::string_view v) -> Result<> {
    std::size_t at = v.find(sep);
    if (sep == 'x' && at == std::string_view::npos) at = v.find('X');
    std::array<double, 2> xy{};
    if (at == std::string_view::npos || !parse_number(v.substr(0, at), xy[0]) ||
        !parse_number(v.substr(at + 1), xy[1]) || (valid && !valid(xy)))
      return fail(what);
    target = xy;
    return ok();
  };
}

FlagSetter one(std::string& target, std::string noun) {
  return [&target, noun = std::move(noun)](std::string_view v) -> Result<> {
    if (!target.empty())
      return fail("one " + noun + " only (got '" + target + "' and '" + std::string(v) + "')");
    target = std::string(v);
    return ok();
  };
}

FlagSetter list(std::vector<std::string>& target, std::string what) {
  return [&target, what = std::move(what)](std::string_view v) -> Result<> {
    target.clear();
    for (std::string_view rest = v; !rest.empty();) {
      const std::size_t at = rest.find(',');
      if (at == 0) return fail(what);
      target.emplace_back(rest.substr(0, at));
      rest = at == std::string_view::npos ? std::string_view{} : rest.substr(at + 1);
    }
    if (target.empty()) return fail(what);
    return ok();
  };
}

}  // namespace sketchbot::tools
