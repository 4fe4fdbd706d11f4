// Stroke order: what the pen does between strokes. Pen-up travel is the sum of the straight
// distances from the home position to the first stroke's start and from each stroke's end to
// the next one's start.
//
//   none     the order given (for border mode: the order findContours found them)
//   greedy   nearest neighbour from home: the next stroke is the one with an end (open) or a
//            vertex (closed, when seams are on: the loop is re-entered there) nearest to where
//            the pen is; an open stroke is reversed when its far end is the nearer. Ties: the
//            lower stroke index, then forwards before reversed, then the lower vertex.
//   two_opt  greedy, then 2-opt: reversing any run of consecutive strokes (each stroke flipped)
//            when that shortens the travel, first improvement, in index order, until a pass
//            improves nothing or `two_opt_budget` move evaluations are spent (a deterministic
//            bound on time); then each loop's seam is moved to the vertex nearest to both
//            neighbours, and the 2-opt repeats once on what that changed.
// After ordering, consecutive strokes whose gap is at most `join_radius` become one (the pen
// stays down across the gap: a lift saved).
#pragma once

#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

enum class OrderMethod { none, greedy, two_opt };
const char* to_string(OrderMethod m);

struct OrderOptions {
  OrderMethod method = OrderMethod::two_opt;
  cv::Point2d home{0, 0};
  bool seams = true;
  long long two_opt_budget = 4'000'000;
  double join_radius = 0;
};

struct OrderStats {
  double travel_given = 0;    ///< pen-up travel in the order given
  double travel_greedy = 0;   ///< after greedy (0 for none)
  double travel_final = 0;    ///< after everything, joins included
  long long evaluations = 0;  ///< 2-opt move evaluations
  int passes = 0;             ///< 2-opt passes
  bool budget_spent = false;  ///< 2-opt stopped on the budget, not on convergence
  int joins = 0;              ///< consecutive strokes joined across a gap
};

/// Pen-up travel of `lines` in their order, from `home`.
double pen_up_travel(const Polylines& lines, const cv::Point2d& home);

OrderStats order_strokes(Polylines& lines, const OrderOptions& o);

}  // namespace sketchbot::vision
