// Clean-up of polylines (any unit; the pipeline runs it in table metres).
#pragma once

#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

/// Douglas–Peucker: keeps the fewest points such that no dropped point is farther than `tol`
/// from the simplified line. Ends stay; a loop is split at its first point and at the point
/// farthest from it, and stays closed.
void simplify(Polylines& lines, double tol);

/// Removes polylines shorter than `min_length`; returns how many.
int drop_short(Polylines& lines, double min_length);

/// Bridges gaps narrower than `radius`: a free end of an open polyline that comes within
/// `radius` of another polyline (away from that one's own ends) is extended onto its nearest
/// point there, and that polyline is split at the point, so the two meet in a junction that
/// merging can draw through. Returns how many ends were bridged.
int bridge_gaps(Polylines& lines, double radius);

/// Joins open polylines into as few strokes as their junctions allow. The polylines are the
/// edges of a graph whose nodes are their ends, clustered within `radius`. A connected part with
/// 2k odd nodes needs k strokes (Euler): its odd nodes are paired by virtual links, an Euler
/// circuit is walked (Hierholzer; at each node the straightest unused edge first) and cut at the
/// links; a part with no odd node becomes one closed stroke. Before that, the postman's step:
/// while a part has more than two odd nodes, two of them are paired by their shortest path
/// through the part, shortest first and no longer than `retrace_max`, and the path's edges are
/// doubled (the pen draws them again instead of lifting; each pair saves a stroke). Loops and
/// the order of what is not joined are kept. Returns how many strokes fewer there are.
int merge_near_ends(Polylines& lines, double radius, double retrace_max = 0);

}  // namespace sketchbot::vision
