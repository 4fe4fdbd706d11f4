// The simulated drive's object dictionary and its SDO server (drive_sim.hpp).
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "drive_sim_detail.hpp"

namespace sketchbot::hal::canopen::sim {

void DriveSimulator::build_dictionary(Drive& d) {
  const std::uint8_t n = d.spec.node;
  Entry absent_entry;  // what an absent object's add() returns: written to, then dropped
  auto add = [&](std::uint16_t index, std::uint8_t sub, std::uint8_t size, Access a,
                 std::uint32_t v, bool mappable = false) -> Entry* {
    if (d.entries == kEntries) std::abort();  // the table is sized for this dictionary
    const auto& absent = d.spec.absent_objects;
    if (std::find(absent.begin(), absent.end(), index) != absent.end()) return &absent_entry;
    Entry& e = d.od[d.entries++];
    e = Entry{index, sub, size, a, mappable, v, v};
    return &e;
  };
  add(0x1000, 0, 4, ro, d.spec.device_type);
  add(0x1001, 0, 1, ro, 0);
  add(0x1008, 0, 0, ro, 0);  // the device name, a visible string
  add(0x1016, 0, 1, ro, 1);
  add(0x1016, 1, 4, rw, 0);
  add(0x1017, 0, 2, rw, 0);
  add(0x1018, 0, 1, ro, 2);
  add(0x1018, 1, 4, ro, 0x00000000);  // vendor id: none registered
  add(0x1018, 2, 4, ro, 0x0000402D);  // product code
  for (int k = 0; k < 4; ++k) {
    const auto ku = static_cast<std::uint16_t>(k);
    Pdo& r = d.rpdo[static_cast<std::size_t>(k)];
    Pdo& t = d.tpdo[static_cast<std::size_t>(k)];
    // RPDO1 valid; RPDO2..4 valid too, as many drives ship them.
    r.cob = add(static_cast<std::uint16_t>(0x1400 + ku), 1, 4, rw, rpdo_id(k + 1, n));
    r.type = add(static_cast<std::uint16_t>(0x1400 + ku), 2, 1, rw, 255);
    r.count = add(static_cast<std::uint16_t>(0x1600 + ku), 0, 1, rw, 0);
    for (std::uint8_t s = 0; s < kMaxMapped; ++s) {
      r.map[s] =
          add(static_cast<std::uint16_t>(0x1600 + ku), static_cast<std::uint8_t>(s + 1), 4, rw, 0);
    }
    t.cob = add(static_cast<std::uint16_t>(0x1800 + ku), 1, 4, rw, tpdo_id(k + 1, n));
    t.type = add(static_cast<std::uint16_t>(0x1800 + ku), 2, 1, rw, 255);
    t.count = add(static_cast<std::uint16_t>(0x1A00 + ku), 0, 1, rw, 0);
    for (std::uint8_t s = 0; s < kMaxMapped; ++s) {
      t.map[s] =
          add(static_cast<std::uint16_t>(0x1A00 + ku), static_cast<std::uint8_t>(s + 1), 4, rw, 0);
    }
  }
  // The drive's own defaults: not what the host wants (see the header).
  d.rpdo[0].count->value = d.rpdo[0].count->initial = 1;
  d.rpdo[0].map[0]->value = d.rpdo[0].map[0]->initial = pdo_map_entry(0x6040, 0, 16);
  d.rpdo[1].count->value = d.rpdo[1].count->initial = 2;
  d.rpdo[1].map[0]->value = d.rpdo[1].map[0]->initial = pdo_map_entry(0x6040, 0, 16);
  d.rpdo[1].map[1]->value = d.rpdo[1].map[1]->initial = pdo_map_entry(0x607A, 0, 32);
  d.tpdo[0].count->value = d.tpdo[0].count->initial = 1;
  d.tpdo[0].map[0]->value = d.tpdo[0].map[0]->initial = pdo_map_entry(0x6041, 0, 16);
  d.tpdo[1].count->value = d.tpdo[1].count->initial = 2;
  d.tpdo[1].map[0]->value = d.tpdo[1].map[0]->initial = pdo_map_entry(0x6041, 0, 16);
  d.tpdo[1].map[1]->value = d.tpdo[1].map[1]->initial = pdo_map_entry(0x6064, 0, 32);
  add(0x6007, 0, 2, rw, 1);  // abort connection option: fault
  add(0x603F, 0, 2, ro, 0);
  add(0x6040, 0, 2, rw, 0, true);
  add(0x6041, 0, 2, ro, 0, true);
  add(0x605A, 0, 2, rw, 2);  // quick stop option: quick-stop ramp, then switch on disabled
  add(0x6060, 0, 1, rw, 1);  // profile position
  add(0x6061, 0, 1, ro, 1, true);
  add(0x6064, 0, 4, ro, 0, true);
  add(0x6065, 0, 4, rw, 0xFFFFFFFF);  // following error window: off
  add(0x6066, 0, 2, rw, 0);
  add(0x606C, 0, 4, ro, 0, true);
  add(0x6071, 0, 2, rw, 0, true);
  add(0x6072, 0, 2, rw, 1000);
  add(0x6076, 0, 4, ro,
      static_cast<std::uint32_t>(std::llround(d.spec.rated_torque_nm * 1000.0)));  // mN·m
  add(0x6077, 0, 2, ro, 0, true);
  add(0x607A, 0, 4, rw, 0, true);
  add(0x607D, 0, 1, ro, 2);
  add(0x607D, 1, 4, rw, 0x80000000);  // software position limits: the whole range
  add(0x607D, 2, 4, rw, 0x7FFFFFFF);
  add(0x607F, 0, 4, rw, 0xFFFFFFFF);
  add(0x60C2, 0, 1, ro, 2);
  add(0x60C2, 1, 1, rw, 1);
  add(0x60C2, 2, 1, rw, raw(-3, 1));
  add(0x60B1, 0, 4, rw, 0, true);  // velocity offset (CSP)
  add(0x60B2, 0, 2, rw, 0, true);  // torque offset (CSP, CST)
  add(0x6502, 0, 4, ro, d.spec.supported_modes);
}

DriveSimulator::Entry* DriveSimulator::find(Drive& d, std::uint16_t index,
                                            std::uint8_t sub) noexcept {
  for (std::size_t i = 0; i < d.entries; ++i) {
    if (d.od[i].index == index && d.od[i].sub == sub) return &d.od[i];
  }
  return nullptr;
}

const DriveSimulator::Entry* DriveSimulator::find(const Drive& d, std::uint16_t index,
                                                  std::uint8_t sub) const noexcept {
  for (std::size_t i = 0; i < d.entries; ++i) {
    if (d.od[i].index == index && d.od[i].sub == sub) return &d.od[i];
  }
  return nullptr;
}

std::uint32_t DriveSimulator::value(Drive& d, std::uint16_t index, std::uint8_t sub) noexcept {
  const Entry* e = find(d, index, sub);
  return e != nullptr ? e->value : 0;
}

bool DriveSimulator::object(std::size_t i, ObjectAddress o, std::uint32_t& v) const noexcept {
  const Entry* e = find(drives_[i], o.index, o.sub);
  if (e == nullptr) return false;
  v = e->value;
  return true;
}

bool DriveSimulator::set_object(std::size_t i, ObjectAddress o, std::uint32_t v) noexcept {
  Entry* e = find(drives_[i], o.index, o.sub);
  if (e == nullptr) return false;
  e->value = v;
  return true;
}

std::uint32_t DriveSimulator::sdo_write(Drive& d, Entry& e, std::uint32_t v,
                                        std::size_t len) noexcept {
  if (e.access == ro) return abort_code::read_only;
  if (e.size == 0 || len != e.size) return abort_code::length_mismatch;
  const std::uint16_t idx = e.index;
  // PDO communication and mapping rules (CiA 301 §7.5.2.35-38).
  for (int dir = 0; dir < 2; ++dir) {
    for (Pdo& p : dir == 0 ? d.rpdo : d.tpdo) {
      const bool valid = (p.cob->value & kPdoInvalid) == 0;
      if (&e == p.cob) {
        if (valid && (v & kPdoInvalid) == 0 &&
            (v & CAN_SFF_MASK) != (p.cob->value & CAN_SFF_MASK)) {
          return abort_code::bad_value;  // a valid PDO's id cannot change
        }
        if ((v & kPdoInvalid) == 0 && !resolve(d, p)) return abort_code::incompatible;
      } else if (&e == p.count) {
        if (valid) return abort_code::incompatible;  // remap only an invalid PDO
        if (v > kMaxMapped) return abort_code::pdo_too_long;
        std::size_t bits = 0;
        for (std::uint32_t s = 0; s < v; ++s) {
          const std::uint32_t m = p.map[s]->value;
          const Entry* t =
              find(d, static_cast<std::uint16_t>(m >> 16), static_cast<std::uint8_t>(m >> 8));
          if (t == nullptr || !t->mappable || (m & 0xFF) != t->size * 8u) {
            return abort_code::not_mappable;
          }
          bits += m & 0xFF;
        }
        if (bits > 64) return abort_code::pdo_too_long;
      } else {
        for (Entry* m : p.map) {
          if (&e != m) continue;
          if (valid || p.count->value != 0) return abort_code::incompatible;
          const Entry* t =
              find(d, static_cast<std::uint16_t>(v >> 16), static_cast<std::uint8_t>(v >> 8));
          if (v != 0 && (t == nullptr || !t->mappable || (v & 0xFF) != t->size * 8u)) {
            return abort_code::not_mappable;
          }
        }
      }
    }
  }
  if (idx == 0x6060) {
    const std::int8_t mode = as_i8(v);
    if (mode < 1 || mode > 31 || (d.spec.supported_modes & (1u << (mode - 1))) == 0) {
      return abort_code::bad_value;
    }
  }
  if (idx == 0x6007 && as_i16(v) > 3) return abort_code::bad_value;
  if (idx == 0x1016 && e.sub == 1) {
    d.host_seen_ns = -1;  // monitoring restarts at the next heartbeat
    d.heartbeat_lost = false;
  }
  e.value = v;
  return 0;
}

void DriveSimulator::handle_sdo(Drive& d, const Frame& f) noexcept {
  ++d.record.sdo_requests;
  const std::uint8_t n = d.spec.node;
  const SdoMessage m = decode_sdo_request(f);
  auto abort = [&](ObjectAddress o, std::uint32_t code) {
    send(sdo_abort(n, o, code, true));
    ++d.record.sdo_aborts_sent;
    d.sdo_upload = d.sdo_download = false;
  };
  const std::string& name = d.spec.device_name;
  switch (m.kind) {
    case SdoKind::upload_initiate: {
      Entry* e = find(d, m.object.index, m.object.sub);
      if (e == nullptr) {
        bool index_exists = false;
        for (std::size_t i = 0; i < d.entries; ++i) index_exists |= d.od[i].index == m.object.index;
        abort(m.object, index_exists ? abort_code::no_sub : abort_code::no_object);
        return;
      }
      if (e->size == 0) {  // the device name: segmented
        d.sdo_entry = e;
        d.sdo_upload = true;
        d.sdo_toggle = false;
        d.sdo_pos = 0;
        send(sdo_upload_initiate_segmented(n, m.object, static_cast<std::uint32_t>(name.size())));
        return;
      }
      if (e->index == 0x6041 || e->index == 0x6064 || e->index == 0x606C || e->index == 0x6077) {
        refresh_inputs(d);
      }
      std::uint8_t b[4];
      put_le(b, e->value, e->size);
      send(sdo_upload_expedited(n, m.object, std::span<const std::uint8_t>(b, e->size)));
      return;
    }
    case SdoKind::upload_segment_request: {
      if (!d.sdo_upload) {
        abort(m.object, abort_code::bad_command);
        return;
      }
      if (m.toggle != d.sdo_toggle) {
        abort(d.sdo_entry ? ObjectAddress{d.sdo_entry->index, d.sdo_entry->sub} : m.object,
              abort_code::toggle_bit);
        return;
      }
      const std::size_t left = name.size() - d.sdo_pos;
      const std::size_t k = left < 7 ? left : 7;
      const bool last = k == left;
      send(
          sdo_upload_segment(n, d.sdo_toggle,
                             std::span<const std::uint8_t>(
                                 reinterpret_cast<const std::uint8_t*>(name.data()) + d.sdo_pos, k),
                             last));
      d.sdo_pos += static_cast<std::uint32_t>(k);
      d.sdo_toggle = !d.sdo_toggle;
      if (last) d.sdo_upload = false;
      return;
    }
    case SdoKind::download_initiate: {
      Entry* e = find(d, m.object.index, m.object.sub);
      if (e == nullptr) {
        abort(m.object, abort_code::no_object);
        return;
      }
      if (m.expedited) {
        const std::uint32_t code = sdo_write(d, *e, get_le(m.data, m.length), m.length);
        if (code != 0) {
          abort(m.object, code);
        } else {
          send(sdo_download_initiate_ack(n, m.object));
        }
        return;
      }
      if (e->access == ro) {
        abort(m.object, abort_code::read_only);
        return;
      }
      if (m.size_indicated && m.size != e->size) {
        abort(m.object, abort_code::length_mismatch);
        return;
      }
      d.sdo_entry = e;
      d.sdo_download = true;
      d.sdo_toggle = false;
      d.sdo_pos = 0;
      d.sdo_size = m.size_indicated ? m.size : e->size;
      send(sdo_download_initiate_ack(n, m.object));
      return;
    }
    case SdoKind::download_segment: {
      if (!d.sdo_download || d.sdo_entry == nullptr) {
        abort(m.object, abort_code::bad_command);
        return;
      }
      const ObjectAddress o{d.sdo_entry->index, d.sdo_entry->sub};
      if (m.toggle != d.sdo_toggle) {
        abort(o, abort_code::toggle_bit);
        return;
      }
      if (d.sdo_pos + m.length > sizeof d.sdo_buf) {
        abort(o, abort_code::length_mismatch);
        return;
      }
      for (std::uint8_t i = 0; i < m.length; ++i) d.sdo_buf[d.sdo_pos + i] = m.data[i];
      d.sdo_pos += m.length;
      if (m.last) {
        d.sdo_download = false;
        const std::uint32_t code =
            d.sdo_pos > 4 ? abort_code::length_mismatch
                          : sdo_write(d, *d.sdo_entry, get_le(d.sdo_buf, d.sdo_pos), d.sdo_pos);
        if (code != 0) {
          abort(o, code);
          return;
        }
      }
      send(sdo_download_segment_ack(n, d.sdo_toggle));
      d.sdo_toggle = !d.sdo_toggle;
      return;
    }
    case SdoKind::abort:
      d.sdo_upload = d.sdo_download = false;
      return;
    default:
      abort(m.object, abort_code::bad_command);
      return;
  }
}

}  // namespace sketchbot::hal::canopen::sim
