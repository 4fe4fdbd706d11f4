// Command-line flags declared once: each flag's names, value, help and what it sets, in one
// table per program. The parser and --help both come from the table, so a flag cannot be
// parsed without being documented, and its errors all read "FLAG: 'VALUE' is not WHAT".
// docs/extending.md ("A new flag").
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::tools {

/// Sets a flag's target from its value ("" for a switch). On a bad value it fails with what the
/// value should be ("a number in [0, 5]"); the parser says "FLAG: 'VALUE' is not " before it. A
/// message that starts with '-' (the flag's own name) is used as it is.
using FlagSetter = std::function<Result<>(std::string_view value)>;

class Flags {
 public:
  /// `head`: the usage line and the paragraph above the flags; `tail`: text after them.
  explicit Flags(std::string head, std::string tail = {});

  /// The flags added next are listed under this title.
  Flags& section(std::string title);
  /// A flag with a value. `names`: "--svg" or "-o, --output"; `value`: its placeholder.
  Flags& add(std::string names, std::string value, std::string help, FlagSetter set);
  /// A switch: sets `target` to `to`.
  Flags& on(std::string names, std::string help, bool& target, bool to = true);
  /// A switch that runs `set`.
  Flags& on(std::string names, std::string help, std::function<void()> set);

  /// Parses `args` (`--flag value` or `--flag=value`): -h/--help sets `help` and stops; a word
  /// that is not a flag goes to `positional` ("-" is a word). Fails with one line on an unknown
  /// flag, a missing or bad value, or what `positional` refuses.
  Result<> parse(const std::vector<std::string_view>& args, bool& help,
                 const std::function<Result<>(std::string_view)>& positional) const;

  /// --help: the head, each section with its flags (help wrapped beside them), the tail.
  [[nodiscard]] std::string help() const;

 private:
  struct Flag {
    std::vector<std::string> names;
    std::string shown;  ///< "-o, --output PLAN.yaml"
    std::string help;
    bool switch_ = false;
    FlagSetter set;
    std::size_t section = 0;
  };
  [[nodiscard]] const Flag* find(std::string_view name) const;
  std::string head_, tail_;
  std::vector<std::string> sections_;
  std::vector<Flag> flags_;
};

/// The positional words of a program that takes none: "unknown argument 'WORD' (see --help)".
Result<> no_words(std::string_view word);

/// A program's command line: parses `args` with `flags`; --help prints the help (returns 0), an
/// error prints "PROGRAM: error" on stderr (returns 2, the usage error); -1 to go on.
int read_command_line(const Flags& flags, const std::vector<std::string_view>& args, bool& help,
                      const std::function<Result<>(std::string_view)>& positional,
                      const char* program);

// ---- Setters for the common kinds of value.

/// A non-empty word (a file name).
FlagSetter text(std::string& target, std::string what = "a file name");
/// A finite number in [lo, hi], stored times `scale` (mm given, metres kept: 1e-3).
FlagSetter number(double& target, double lo, double hi, std::string what, double scale = 1);
/// An integer in [lo, hi].
FlagSetter integer(int& target, long long lo, long long hi);
FlagSetter integer(long long& target, long long lo, long long hi);
/// `word` (stored as `word_value`) or an integer in [lo, hi]; fails "WORD or an integer in [lo,
/// hi]".
FlagSetter word_or_integer(int& target, std::string word, int word_value, long long lo,
                           long long hi);
/// Two numbers "AxB" (sep 'x', also 'X') or "A,B" (sep ','), which `valid` (if given) accepts.
FlagSetter pair(std::optional<std::array<double, 2>>& target, char sep, std::string what,
                std::function<bool(const std::array<double, 2>&)> valid = {});
/// A comma-separated list of non-empty words.
FlagSetter list(std::vector<std::string>& target, std::string what);
/// One of the words; `what` lists them ("auto, on or off").
template <class T>
FlagSetter choice(T& target, std::vector<std::pair<std::string, T>> words, std::string what) {
  return
      [&target, words = std::move(words), what = std::move(what)](std::string_view v) -> Result<> {
        for (const auto& [w, t] : words)
          if (v == w) {
            target = t;
            return ok();
          }
        return fail(what);
      };
}

/// A positional word that may be given once: "one NOUN only (got 'A' and 'B')" the second time.
FlagSetter one(std::string& target, std::string noun);

/// Parsing helpers the setters use, for a program's own setters.
bool parse_number(std::string_view s, double& out);
bool parse_integer(std::string_view s, long long& out);

}  // namespace sketchbot::tools
