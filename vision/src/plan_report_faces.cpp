#include "plan_report_faces.hpp"

#include <cmath>

#include "sketchbot/core/appendf.hpp"

namespace sketchbot::vision::report {

void json_faces(JsonWriter& j, const PlanResult& res) {
  const Prepared& p = res.main.prep;
  j.newline().key("faces");
  if (p.faces_searched || !p.faces_note.empty()) {
    j.begin_object().field("searched", p.faces_searched).field("note", p.faces_note);
    j.field_fixed("ms", p.ms.faces_ms, 3).key("found").begin_array();
    for (const auto& f : p.faces) {
      j.begin_object().field("kind", f.kind).key("box_px").begin_array();
      j.value(f.box.x).value(f.box.y).value(f.box.width).value(f.box.height).end_array();
      j.end_object();
    }
    j.end_array().end_object();
  } else {
    j.null();
  }
  j.newline().key("features");
  if (p.features.faces > 0) {
    const double m_per_px = std::sqrt(p.map.scale_x() * p.map.scale_y());
    j.begin_object().field("faces", p.features.faces).field("glasses", p.features.glasses);
    j.field("hair", p.features.hair)
        .field("hair_lines", p.features.hair_lines)
        .field("lines", p.features.lines);
    j.field_fixed("length_mm", p.features.length_px * m_per_px * 1e3, 1);
    j.field("strokes_first", p.first_strokes).end_object();
  } else {
    j.null();
  }
  j.newline().key("faces_read");
  if (const auto& fr = res.main.faces_read) {
    j.begin_object().field("read", fr->read).field("of", static_cast<int>(fr->faces.size()));
    j.field_fixed("ms", fr->ms, 1).key("faces").begin_array();
    for (const FaceRead& f : fr->faces) {
      j.begin_object().key("box_px").begin_array().value(f.box.x).value(f.box.y);
      j.value(f.box.width).value(f.box.height).end_array().field("read", f.read);
      j.field_fixed("landmark_error", f.landmark_error, 3).end_object();
    }
    j.end_array().end_object();
  } else {
    j.null();
  }
  j.newline().key("faces_witness");
  if (const auto& w = res.main.faces_witness) {
    j.begin_object()
        .field("detector", w->detector)
        .field("in_photo", static_cast<int>(w->photo.size()));
    j.field("read", w->read_count()).field("in_drawing", w->in_drawing);
    j.field_fixed("ms", w->ms, 1).key("faces").begin_array();
    for (std::size_t k = 0; k < w->photo.size(); ++k) {
      const cv::Rect& b = w->photo[k];
      j.begin_object().key("box_px").begin_array().value(b.x).value(b.y).value(b.width);
      j.value(b.height).end_array().field("read", static_cast<bool>(w->read[k])).end_object();
    }
    j.end_array().end_object();
  } else {
    j.null();
  }
  j.newline().key("framing");
  if (res.frame) {
    const Frame& f = *res.frame;
    j.begin_object().field("mode", to_string(f.mode)).field("cropped", f.cropped);
    j.key("crop_px").begin_array().value(f.crop.x).value(f.crop.y).value(f.crop.width);
    j.value(f.crop.height).end_array().field_fixed("face_share", f.face_share, 3);
    j.field("reason", f.reason).end_object();
  } else {
    j.null();
  }
}

void text_faces(std::string& t, const PlanResult& res) {
  const Prepared& p = res.main.prep;
  if (p.faces_searched || !p.faces_note.empty()) {
    appendf(t, "  faces       %zu found (%s)", p.faces.size(), p.faces_note.c_str());
    for (const auto& f : p.faces)
      appendf(t, "; %s %dx%d px at (%d, %d)", f.kind.c_str(), f.box.width, f.box.height, f.box.x,
              f.box.y);
    t += "\n";
  }
  if (res.frame) appendf(t, "  framing     %s\n", res.frame->reason.c_str());
  if (const auto& fr = res.main.faces_read) {
    appendf(t, "  faces read  %d of %zu %s in the drawing (our finder on it, 0.5 mm blur)",
            fr->read, fr->faces.size(), fr->faces.size() == 1 ? "face" : "faces");
    for (const FaceRead& f : fr->faces)
      if (f.read) appendf(t, "; landmarks off by %.2f of the eye distance", f.landmark_error);
    t += "\n";
  }
  if (const auto& w = res.main.faces_witness) {
    appendf(t,
            "  witness     %d of %zu %s of the photo found in the drawing too (Haar cascades, "
            "not our finder)\n",
            w->read_count(), w->photo.size(), w->photo.size() == 1 ? "face" : "faces");
  }
  if (p.features.faces > 0) {
    const double m_per_px = std::sqrt(p.map.scale_x() * p.map.scale_y());
    char hair[48] = "";
    if (p.features.hair > 0) std::snprintf(hair, sizeof hair, ", the hair of %d", p.features.hair);
    appendf(t, "  features    %d lines of %d %s%s%s, %.1f mm, drawn first (%d strokes)\n",
            p.features.lines, p.features.faces, p.features.faces == 1 ? "face" : "faces",
            p.features.glasses > 0 ? " (glasses too)" : "", hair,
            p.features.length_px * m_per_px * 1e3, p.first_strokes);
  }
}

}  // namespace sketchbot::vision::report
