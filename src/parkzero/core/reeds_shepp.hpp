// Reeds–Shepp shortest paths for a car with a minimum turning radius, forward and reverse.
//
// The formulation follows Reeds & Shepp (1990) in the form of OMPL's ReedsSheppStateSpace: the
// goal is put in the start frame and scaled by 1/radius, then eight base formulas (families
// CSC, CCC, CCCC, CCSC, CCSCC) are evaluated under the timeflip / reflect / timeflip+reflect
// transforms, CCC and CCSC also "backwards": 44 evaluations that together cover every word of
// the sufficient family (C|C|C, C|CC and CC|C share one formula: the last arc's sign is free).
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "paths.hpp"

namespace parkzero::core::reeds_shepp {

// Every feasible word of the 44 evaluations, by driven length (ties in enumeration order).
std::vector<Word> all_words(const Pose& start, const Pose& goal, double radius_m);
// The same words into out (cleared first), in enumeration order, unsorted: a caller that keeps
// only some (a goal shot, the short ones) sorts only those, and keeps out from call to call.
void enumerate_words(const Pose& start, const Pose& goal, double radius_m, std::vector<Word>& out);

// The shortest driven length (m). Each family's length is summed as the planners' heuristic
// has always summed it (e.g. |t| + 2|u| + |v| for CCCC), which can differ from the word's
// segment-order sum in the last bit: the heuristic's values, and so the search, stay as they were.
// With `enough`: once a family's best so far is no longer than enough, that length (<= enough)
// instead, the remaining families unsolved. The shortest is no longer still, so a caller that
// takes max(h, length) with h >= enough gets h either way.
double shortest_length(const Pose& start, const Pose& goal, double radius_m,
                       double enough = -std::numeric_limits<double>::infinity());

}  // namespace parkzero::core::reeds_shepp
