// Poses along a word (any sequence of constant-curvature segments) at a maximum spacing,
// integrated exactly per segment, segment junctions included.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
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
// [ceil(rows() / stride), 3]; returns how many.
std::size_t sample_every(const Pose& start, const Segment* segments, std::size_t count,
                         double radius_m, double spacing_m, std::size_t stride, double* poses);

// sample()'s rows one at a time, in any order, each the same to the bit: the segments' starts
// are worked out once, as sample() advances them, and a row from its segment's start alone. A
// goal shot checks a few spread-out rows first (most shots collide, and a few rows show it): the
// other rows are never computed.
class Rows {
public:
    // Throws as rows() does.
    Rows(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
         double spacing_m);
    std::size_t size() const { return size_; }  // rows()
    // Row `row`'s pose [x, y, yaw wrapped to (-pi, pi]] into pose [3], and its gear and
    // curvature where given; throws std::out_of_range for a row >= size().
    void at(std::size_t row, double* pose, std::int8_t* gear = nullptr,
            double* kappa = nullptr) const;

private:
    // A segment longer than noise: its rows [first_row, first_row + n) and where it starts.
    struct Piece {
        std::size_t first_row, n;
        double length_m, kappa, x0, y0, th0, c0, s0;
        std::int8_t gear;
    };
    struct Start {
        double x, y, yaw;
        std::int8_t gear;
        double kappa;
    };
    std::size_t size_;
    Start start_{};
    std::vector<Piece> pieces_;
    std::array<double, 3> end_{};  // the exact end (unwrapped yaw)
};

}  // namespace parkzero::core::sampling
