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

/// Joins open polylines into as few strokes as their junctions allow. The polylines are the
/// edges of a graph whose nodes are their ends, clustered within `radius`. A connected part with
/// 2k odd nodes needs k strokes (Euler): its odd nodes are paired by virtual links, an Euler
/// circuit is walked (Hierholzer; at each node the straightest unused edge first) and cut at the
/// links; a part with no odd node becomes one closed stroke. Before that, while a part has more
/// than two odd nodes, edges between two odd nodes no longer than `retrace_max` are doubled,
/// shortest first (the pen goes there and back, pen down, instead of lifting). Loops and the
/// order of what is not joined are kept. Returns how many strokes fewer there are.
int merge_near_ends(Polylines& lines, double radius, double retrace_max = 0);

}  // namespace sketchbot::vision
