// A path's gears from its geometry and its driving order: planning/paths.py's
// gears_from_geometry and reverse_path, for the paths the core assembles (MCTS's candidates, a
// shortcut's splices). Paths are [K, 4] rows (x_m, y_m, yaw_rad, gear); gear k belongs to the
// step arriving at pose k.
#pragma once

#include <vector>

namespace parkzero::core::paths {

// Poses [K, 3] to a path [K', 4]: a pose no farther than 1e-9 m from the one before it dropped
// (segment junctions), each step's gear the sign of its motion along the heading before it
// (pose 0 takes step 1's).
std::vector<double> gears_from_geometry(const std::vector<double>& poses);

// A path searched from the goal, in driving order: poses reversed, every step's gear flipped.
std::vector<double> reverse_path(const std::vector<double>& path);

}  // namespace parkzero::core::paths
