// Types shared by the analytic path families (Reeds–Shepp, Dubins) and their sampling.
//
// Poses are (x_m, y_m, yaw_rad) of the rear-axle centre. Segment lengths are signed metres
// (negative = reverse gear); an "L" arc turns counter-clockwise when driving forward.
//
// Every formula here is evaluated in the order its Python reference (tests/core/
// reeds_shepp_reference.py) evaluates it, with the same libm calls and no floating-point
// contraction (setup.py builds with -ffp-contract=off): the results are bit-identical to the
// reference, so a planner on the core makes the decisions it made on the reference.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace parkzero::core {

struct Pose {
    double x;
    double y;
    double yaw;
};

// A candidate path before the planner builds anything from it: up to five segment kinds ("L",
// "R", "S") with signed lengths in metres, and the driven length (sum of |length| in segment
// order, the order the reference sums in, so sorting by it orders as the reference does).
struct Word {
    static constexpr std::size_t kMaxSegments = 5;
    std::array<char, kMaxSegments> kinds{};
    std::array<double, kMaxSegments> lengths_m{};
    std::size_t size = 0;
    double length_m = 0.0;
};

// A word from normalised (unit-radius) segment lengths: scaled to metres, then summed.
inline Word make_word(const char* kinds, const double* lengths_norm, std::size_t size,
                      double radius_m) {
    Word w;
    w.size = size;
    for (std::size_t i = 0; i < size; ++i) {
        w.kinds[i] = kinds[i];
        w.lengths_m[i] = lengths_norm[i] * radius_m;
        w.length_m += std::fabs(w.lengths_m[i]);
    }
    return w;
}

// The goal in the start frame, scaled to a unit turning radius.
inline Pose normalise(const Pose& start, const Pose& goal, double radius_m) {
    const double dx = goal.x - start.x;
    const double dy = goal.y - start.y;
    const double c = std::cos(start.yaw);
    const double s = std::sin(start.yaw);
    return {(c * dx + s * dy) / radius_m, (-s * dx + c * dy) / radius_m, goal.yaw - start.yaw};
}

// Sorted by driven length; ties keep their enumeration order (a stable sort, as the reference).
inline void sort_by_length(std::vector<Word>& words) {
    std::stable_sort(words.begin(), words.end(),
                     [](const Word& a, const Word& b) { return a.length_m < b.length_m; });
}

}  // namespace parkzero::core
