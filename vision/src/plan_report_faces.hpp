// The faces' part of sketch-plan's statistics (plan_report.cpp): what was found, the
// features, whether the drawing reads as them, and the framing.
#pragma once

#include <string>

#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/vision/plan_job.hpp"

namespace sketchbot::vision::report {

/// The keys faces, features, faces_read and framing, into the object the caller has open.
void json_faces(JsonWriter& j, const PlanResult& res);
/// Their lines of the printed report.
void text_faces(std::string& t, const PlanResult& res);

}  // namespace sketchbot::vision::report
