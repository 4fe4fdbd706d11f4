// sketch-sim's --fault specs: KIND:joint=NAME,after=S,... for the MIT actuators and the
// CiA 402 drives (sketch_sim_faults.hpp).
#include "sketch_sim_faults.hpp"

#include <cstdlib>
#include <utility>

namespace sketchbot::tools {

namespace canopen = hal::canopen;
namespace mit = hal::mit;

namespace {

// The fields of a --fault SPEC: KIND[,joint=NAME][,after=N][,delay_ms=MS][,code=HEX].
struct FaultFields {
  std::string kind;
  int joint = -1;
  std::int64_t after = 0;
  std::int64_t delay_ns = 0;
  std::uint32_t code = 0x4310;
};

Result<FaultFields> parse_fault_fields(const std::string& spec, const config::RobotConfig& cfg,
                                       bool with_code) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = spec.find(',', start);
    parts.push_back(spec.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  FaultFields out;
  out.kind = parts[0];
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::size_t eq = parts[i].find('=');
    const std::string key = parts[i].substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : parts[i].substr(eq + 1);
    char* end = nullptr;
    if (key == "joint") {
      for (std::size_t j = 0; j < cfg.joints.size(); ++j) {
        if (cfg.joints[j].name == value) out.joint = static_cast<int>(j);
      }
      if (out.joint < 0) {
        return fail("--fault '" + spec + "': no joint named '" + value + "' in " + cfg.source_file);
      }
    } else if (key == "after") {
      const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0') {
        return fail("--fault '" + spec + "': after= needs a whole number of frames");
      }
      out.after = static_cast<std::int64_t>(n);
    } else if (key == "delay_ms") {
      const double ms = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(ms >= 0) || ms > 60000) {
        return fail("--fault '" + spec + "': delay_ms= needs milliseconds in [0, 60000]");
      }
      out.delay_ns = static_cast<std::int64_t>(ms * 1e6);
    } else if (key == "code" && with_code) {
      const unsigned long c = std::strtoul(value.c_str(), &end, 16);
      if (value.empty() || *end != '\0' || c > 0xFFFF) {
        return fail("--fault '" + spec + "': code= needs a 16-bit hexadecimal EMCY code");
      }
      out.code = static_cast<std::uint32_t>(c);
    } else {
      return fail("--fault '" + spec + "': unknown field '" + key + "' (joint, after, delay_ms" +
                  (with_code ? ", code)" : ")"));
    }
  }
  return out;
}

}  // namespace

// The kind of a fault by its word, or why not.
template <class Kind, std::size_t N>
Result<Kind> fault_kind(const std::string& spec, const std::string& word,
                        const std::pair<const char*, Kind> (&kinds)[N], const char* what) {
  std::string names;
  for (const auto& [name, k] : kinds) {
    if (word == name) return k;
    names += names.empty() ? name : std::string(", ") + name;
  }
  return fail("--fault '" + spec + "': unknown kind '" + word + "'" + what + " (" + names + ")");
}

Result<> parse_fault(const std::string& spec, const config::RobotConfig& cfg,
                     mit::sim::Fault& out) {
  auto fields = parse_fault_fields(spec, cfg, false);
  if (!fields) return Error{fields.error()};
  using mit::sim::FaultKind;
  static const std::pair<const char*, FaultKind> kKinds[] = {
      {"silent", FaultKind::silent},   {"stuck", FaultKind::stuck_encoder},
      {"garbage", FaultKind::garbage}, {"nan", FaultKind::nan},
      {"late", FaultKind::late},       {"wrong-id", FaultKind::wrong_id},
      {"bus-off", FaultKind::bus_off}};
  auto kind = fault_kind(spec, fields->kind, kKinds, "");
  if (!kind) return Error{kind.error()};
  out.kind = *kind;
  out.joint = fields->joint;
  out.active.from = fields->after;
  out.delay_ns = fields->delay_ns;
  if (out.kind != FaultKind::bus_off && out.joint < 0) {
    return fail("--fault '" + spec + "': " + fields->kind + " needs joint=NAME");
  }
  return ok();
}

// --fault for CiA 402 drives.
Result<> parse_drive_fault(const std::string& spec, const config::RobotConfig& cfg,
                           canopen::sim::Fault& out) {
  auto fields = parse_fault_fields(spec, cfg, true);
  if (!fields) return Error{fields.error()};
  using canopen::sim::FaultKind;
  static const std::pair<const char*, FaultKind> kKinds[] = {
      {"emcy", FaultKind::emcy},           {"blocked", FaultKind::blocked},
      {"silent", FaultKind::silent},       {"no-sdo-reply", FaultKind::no_sdo_reply},
      {"late-boot", FaultKind::late_boot}, {"boot-in-fault", FaultKind::boot_in_fault}};
  auto kind = fault_kind(spec, fields->kind, kKinds, " for CiA 402 drives");
  if (!kind) return Error{kind.error()};
  out.kind = *kind;
  out.drive = fields->joint;
  out.active.from = fields->after;
  out.delay_ns = fields->delay_ns;
  out.code = static_cast<std::uint16_t>(fields->code);
  if (out.drive < 0) return fail("--fault '" + spec + "': " + fields->kind + " needs joint=NAME");
  return ok();
}

}  // namespace sketchbot::tools
