// Poses along a word (any sequence of constant-curvature segments) at a maximum spacing,
// integrated exactly per segment, segment junctions included.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "paths.hpp"

namespace parkzero::core::sampling {

// Segments at most this long are formula noise: they move the pose (the end stays exact) but
// emit no samples and no gear, so they cannot inject a one-pose gear or steering flip.
inline constexpr double kGearEpsM = 1e-9;

struct Segment {
    char kind;  // 'L', 'R' or 'S'
    double length_m;
};

// Curvature (1/m) of a segment kind; throws std::invalid_argument for an unknown kind.
double curvature(char kind, double radius_m);

// Rows sample() writes: the start pose plus ceil(|length| / spacing) per segment longer than
// kGearEpsM. Throws std::invalid_argument for an unknown kind or a non-finite length.
std::size_t rows(const Segment* segments, std::size_t count, double radius_m, double spacing_m);

// Writes rows() poses [x, y, yaw wrapped to (-pi, pi]], gears (+1/-1) and curvatures: the start
// first (the gear and curvature of the first non-noise segment), the end pose last.
void sample(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
            double spacing_m, double* poses, std::int8_t* gears, double* curvatures);

// The poses of sample()'s rows 0, stride, 2 stride, ... alone, the same to the bit, into poses
// [ceil(rows() / stride), 3]; returns how many. A goal shot checks these first, and most shots
// collide there: the other rows' arcs are never computed.
std::size_t sample_every(const Pose& start, const Segment* segments, std::size_t count,
                         double radius_m, double spacing_m, std::size_t stride, double* poses);

// What sample_every_in_stretches hands each stretch to: its poses [n, 3]; returns how many rows
// the next stretch holds, 0 to stop the walk.
using Take = std::function<std::size_t(const double* poses, std::size_t n)>;

// sample_every's poses, the same to the bit, in row order, computed stretch by stretch: the first
// `size` rows, then as many as take returns, each stretch handed to take (the last may be
// shorter); no row after a stretch on which take returns 0 is computed. A goal shot stops at its
// first stretch that collides. buffer holds the stretch.
void sample_every_in_stretches(const Pose& start, const Segment* segments, std::size_t count,
                               double radius_m, double spacing_m, std::size_t stride,
                               std::size_t size, const Take& take, std::vector<double>& buffer);

}  // namespace parkzero::core::sampling
