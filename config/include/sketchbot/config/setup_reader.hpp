// Reads a robot set-up file (docs/config-format.md) in one pass shared with the backend.
//
// config/ reads the sections it owns (arm, joints, table, calibration, loop, tool, motion,
// safety) into a RobotConfig. The backend block, and the backend's own keys in each joint's
// entry (can_id, actuator, sim, ...), are the backend's: its settings reader (next to it in
// hal/, dispatched by hal/backends/setup.hpp) reads them through backend() and joints(), with
// the same Reader, so every message keeps file:line:column. finish() then reports every key
// nobody asked for, listing the known ones.
//
// Start-up code only.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/config/diagnostics.hpp"
#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/config/yaml_document.hpp"
#include "sketchbot/config/yaml_reader.hpp"

namespace sketchbot::config {

/// The config format version this build reads.
inline constexpr int kConfigVersion = 1;

class SetupReader {
 public:
  /// Reads `path` (diagnostics name the file as given) and its own sections; null when the
  /// file cannot be read or parsed as YAML (the reason is in `diag`).
  static std::unique_ptr<SetupReader> load(const std::string& path, Diagnostics& diag);
  /// The same for YAML text; `diag.file()` names it in messages.
  static std::unique_ptr<SetupReader> parse(std::string_view yaml_text, Diagnostics& diag);

  SetupReader(const SetupReader&) = delete;
  SetupReader& operator=(const SetupReader&) = delete;
  ~SetupReader();

  /// The sections config/ owns, as read (check diag().ok() before trusting them).
  [[nodiscard]] const RobotConfig& config() const { return cfg_; }
  [[nodiscard]] Reader& reader() { return reader_; }
  [[nodiscard]] Diagnostics& diag() { return reader_.diag(); }
  /// The backend block; null when it is missing or not a mapping (already reported).
  [[nodiscard]] MapReader* backend() { return backend_ ? &*backend_ : nullptr; }
  /// Each joint's entry, parallel to config().joints.
  [[nodiscard]] std::span<MapReader> joints() { return joints_; }

  /// Reports the keys nobody asked for; the config when the whole file was good.
  std::optional<RobotConfig> finish();

 private:
  explicit SetupReader(Diagnostics& diag, Document doc);
  void read();

  Document doc_;
  Reader reader_;
  RobotConfig cfg_;
  std::optional<MapReader> top_, backend_;
  std::vector<MapReader> joints_;
  const Node *rest_ = nullptr, *via_ = nullptr,
             *change_ = nullptr;  ///< safety.rest_pose / rest_via, read at finish()
  bool finished_ = false;
};

/// A ±1 (a joint's `direction`) under `key` of `m`, into `out` when good; other integers are
/// reported.
void read_direction(MapReader& m, std::string_view key, int& out);

/// Each mapping of the list under backend.`key` (e.g. sim_faults), with its path
/// ("backend.sim_faults[2]") and node; a missing key is no list, a non-list or a non-mapping
/// item is reported. The callback calls finish() on the reader when done with it.
void for_each_backend_item(
    SetupReader& setup, std::string_view key,
    const std::function<void(MapReader& item, const Node& node, const std::string& path)>& fn);

/// The index of the joint named `name`, or -1.
int joint_index(const RobotConfig& cfg, std::string_view name);

/// The supervisor's feedback timeout must come before the backend's own fault (`backend_key`,
/// e.g. "backend.silent_cycles", at `backend_cycles`), or it could never fire; reported at
/// safety.feedback_timeout_cycles.
void check_feedback_timeout_below(Diagnostics& diag, const RobotConfig& cfg, int backend_cycles,
                                  std::string_view backend_key);

}  // namespace sketchbot::config
