#include "sketchbot/config/setup_reader.hpp"

#include "sections.hpp"

namespace sketchbot::config {

SetupReader::SetupReader(Diagnostics& diag, Document doc) : doc_(std::move(doc)), reader_(diag) {}

SetupReader::~SetupReader() = default;

std::unique_ptr<SetupReader> SetupReader::load(const std::string& path, Diagnostics& diag) {
  auto doc = Document::load(path, diag);
  if (!doc) return nullptr;
  std::unique_ptr<SetupReader> s(new SetupReader(diag, std::move(*doc)));
  s->read();
  return s;
}

std::unique_ptr<SetupReader> SetupReader::parse(std::string_view yaml_text, Diagnostics& diag) {
  auto doc = Document::parse(yaml_text, diag);
  if (!doc) return nullptr;
  std::unique_ptr<SetupReader> s(new SetupReader(diag, std::move(*doc)));
  s->read();
  return s;
}

void SetupReader::read() {
  using namespace sections;
  cfg_.source_file = diag().file();
  top_.emplace(reader_, doc_.root());
  MapReader& top = *top_;
  if (!top.valid()) return;
  if (const Node* v = top.required("version")) {
    if (auto ver = reader_.integer(*v, "version"); ver && *ver != kConfigVersion) {
      reader_.error(*v, "version",
                    "unsupported config version " + std::to_string(*ver) + " (this build reads " +
                        std::to_string(kConfigVersion) + ")");
    }
  }
  top.string("name", cfg_.name);
  if (auto m = top.required_map("arm")) read_arm(*m, cfg_.arm);
  const Node* joints = top.required("joints");
  const Mark joints_mark = top.key_mark("joints");
  if (auto m = top.required_map("table")) read_table(*m, cfg_.table);
  if (auto m = top.required_map("calibration")) read_calibration(*m, cfg_.calibration);
  if (auto m = top.optional_map("loop")) read_loop(*m, cfg_.loop);
  if (auto m = top.required_map("backend")) {
    cfg_.backend.mark = top.key_mark("backend");
    backend_.emplace(std::move(*m));
  }
  if (auto m = top.optional_map("tool")) read_tool(*m, cfg_.tool);
  if (auto m = top.optional_map("motion")) read_motion(*m, cfg_.motion);
  if (auto m = top.optional_map("feedforward")) read_feedforward(*m, cfg_.feedforward);
  const Node *rest = nullptr, *via = nullptr, *change = nullptr;
  if (auto m = top.optional_map("safety")) read_safety(*m, cfg_.safety, rest, via, change);
  if (joints != nullptr) read_joints(reader_, *joints, joints_mark, cfg_, joints_);
  if (via != nullptr && rest == nullptr) {
    reader_.error(*via, "safety.rest_via", "waypoints need a safety.rest_pose to lead to");
  }
  rest_ = rest;
  via_ = via;
  change_ = change;
  // The model's rules need the whole list; on a list already wrong they would only repeat it.
  if (diag().ok() && !cfg_.joints.empty()) check_joint_roles(reader_, cfg_);
}

std::optional<RobotConfig> SetupReader::finish() {
  if (!finished_) {
    finished_ = true;
    // After the backend's own checks (a joint list out of chain order is said first).
    if (rest_ != nullptr && diag().ok() && !cfg_.joints.empty()) {
      sections::resolve_rest_pose(reader_, *rest_, via_, cfg_);
    }
    if (change_ != nullptr && diag().ok() && !cfg_.joints.empty()) {
      sections::resolve_pen_change_pose(reader_, *change_, cfg_);
    }
    if (top_) top_->finish();
    if (backend_) backend_->finish();
    for (MapReader& j : joints_) j.finish();
  }
  if (!diag().ok()) return std::nullopt;
  return cfg_;
}

void read_direction(MapReader& m, std::string_view key, int& out) {
  const Node* v = m.optional(key);
  if (v == nullptr) return;
  auto d = m.reader().integer(*v, m.path(key));
  if (!d) return;
  if (*d != 1 && *d != -1) {
    m.reader().error(*v, m.path(key), "expected 1 or -1, got " + describe(*v));
    return;
  }
  out = static_cast<int>(*d);
}

void for_each_backend_item(
    SetupReader& setup, std::string_view key,
    const std::function<void(MapReader& item, const Node& node, const std::string& path)>& fn) {
  MapReader* b = setup.backend();
  if (b == nullptr) return;
  const Node* list = b->optional(key);
  if (list == nullptr) return;
  Reader& r = setup.reader();
  const std::string base = "backend." + std::string(key);
  if (!r.list(*list, base)) return;
  for (std::size_t i = 0; i < list->items.size(); ++i) {
    const Node& item = *list->items[i];
    const std::string path = Reader::item_path(base, i);
    MapReader m(r, item, path, item.mark);
    if (m.valid()) fn(m, item, path);
  }
}

int joint_index(const RobotConfig& cfg, std::string_view name) {
  for (std::size_t k = 0; k < cfg.joints.size(); ++k) {
    if (cfg.joints[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

void check_feedback_timeout_below(Diagnostics& diag, const RobotConfig& cfg, int backend_cycles,
                                  std::string_view backend_key) {
  const int feedback = cfg.safety.feedback_timeout_cycles;
  if (feedback < backend_cycles) return;
  diag.error(cfg.safety.feedback_timeout_mark,
             "safety.feedback_timeout_cycles (" + std::to_string(feedback) + ") must be below " +
                 std::string(backend_key) + " (" + std::to_string(backend_cycles) +
                 "): otherwise the backend's fault always comes first and the supervisor's "
                 "feedback timeout can never fire");
}

}  // namespace sketchbot::config
