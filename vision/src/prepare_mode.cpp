// Automatic mode's choice and the faces of a photo (prepare_detail.hpp).
#include <chrono>
#include <cstdio>

#include "prepare_detail.hpp"
#include "sketchbot/vision/ink.hpp"

namespace sketchbot::vision {

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The faces of the picture: found in the source when there is one, in the picture's pixels.
Result<FaceSearch> search_faces(const cv::Mat& gray, const PrepareOptions& o) {
  if (o.face_source.empty() || o.face_source.cols == gray.cols) return detect_faces(gray, o.faces);
  auto found = detect_faces(o.face_source, o.faces);
  if (!found) return found;
  const double s = static_cast<double>(gray.cols) / o.face_source.cols;
  for (Face& f : found->faces) f = f.mapped(s);
  return found;
}

}  // namespace

Result<> choose_mode(const cv::Mat& gray, const PrepareOptions& o, Prepared& out) {
  out.mode = o.mode;
  if (o.mode == TraceMode::automatic || o.mode == TraceMode::ink) {
    out.ink = find_ink(gray, o.ink);
    if (o.mode == TraceMode::automatic) {
      out.mode =
          looks_like_line_art(*out.ink, &out.mode_reason) ? TraceMode::ink : TraceMode::centerline;
      if (out.mode == TraceMode::centerline && looks_like_bold_line_art(*out.ink, nullptr)) {
        std::string bold;
        looks_like_bold_line_art(*out.ink, &bold);
        out.mode = TraceMode::ink;
        out.filled = o.fill_ink != 0;
        out.mode_reason +=
            "; " + bold + (out.filled ? "; its wide ink is filled" : " (not filled)");
      }
    }
    if (o.mode == TraceMode::ink) out.filled = o.fill_ink == 1;
  }
  if (!(out.mode == TraceMode::centerline && o.mode == TraceMode::automatic) &&
      out.mode != TraceMode::portrait)
    return ok();
  // A photo: a portrait when it shows a face.
  const auto tf = std::chrono::steady_clock::now();
  auto found = o.faces_given ? Result<FaceSearch>(FaceSearch{*o.faces_given, "(given)"})
                             : search_faces(gray, o);
  out.ms.faces_ms = ms_since(tf);
  if (!found) {
    if (out.mode == TraceMode::portrait) return Error{found.error()};
    out.faces_note = "no face search: " + found.error();
    out.mode_reason += "; " + out.faces_note;
    return ok();
  }
  out.faces_searched = true;
  out.faces = std::move(found->faces);
  out.faces_note = found->source;
  if (o.mode == TraceMode::automatic) {
    if (!out.faces.empty()) {
      out.mode = TraceMode::portrait;
      out.mode_reason += "; " + std::to_string(out.faces.size()) +
                         (out.faces.size() == 1 ? " face" : " faces") + " found: a portrait";
    } else if (out.ink && out.ink->two_tone_share < kMinTwoToneShare) {
      // A photo (its greys spread, not two tones as a silhouette's): its tone, not its edges.
      out.mode = TraceMode::tone;
      char b[160];
      std::snprintf(b, sizeof b,
                    "; no face found; a photo (%.0f %% of it in the darkest or lightest quarter, "
                    "under %.0f %%): drawn as tone",
                    100 * out.ink->two_tone_share, 100 * kMinTwoToneShare);
      out.mode_reason += b;
    } else {
      out.mode_reason += "; no face found";
    }
  } else if (out.faces.empty()) {
    out.mode_reason = "no face found: drawn as tone";
  }
  return ok();
}

}  // namespace sketchbot::vision
