// Dubins shortest paths: forward-only words LSL, RSR, LSR, RSL, LRL, RLR.
#pragma once

#include <vector>

#include "paths.hpp"

namespace parkzero::core::dubins {

// The feasible words, by driven length (ties in the order above). LSL and RSR always are.
std::vector<Word> all_words(const Pose& start, const Pose& goal, double radius_m);
// The same words into out (cleared first), in the order above, unsorted (as
// reeds_shepp::enumerate_words).
void enumerate_words(const Pose& start, const Pose& goal, double radius_m, std::vector<Word>& out);

}  // namespace parkzero::core::dubins
