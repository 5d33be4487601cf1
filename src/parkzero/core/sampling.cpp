#include "sampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "angles.hpp"

namespace parkzero::core::sampling {
namespace {

std::int8_t gear_of(double length_m) { return std::signbit(length_m) ? -1 : 1; }

bool is_noise(const Segment& s) { return std::fabs(s.length_m) <= kGearEpsM; }

// More would not fit in memory anyway: refused before a size_t cast could overflow.
constexpr double kMaxSamples = 1e9;

std::size_t samples_of(const Segment& s, double spacing_m) {
    const double n = std::ceil(std::fabs(s.length_m) / spacing_m);
    if (!(n <= kMaxSamples)) {
        throw std::invalid_argument("a segment of " + std::to_string(s.length_m) +
                                    " m at spacing " + std::to_string(spacing_m) +
                                    " m needs more than 1e9 samples");
    }
    return n < 1.0 ? 1 : static_cast<std::size_t>(n);
}

}  // namespace

double curvature(char kind, double radius_m) {
    switch (kind) {
        case 'L':
            return 1.0 / radius_m;
        case 'R':
            return -1.0 / radius_m;
        case 'S':
            return 0.0;
        default:
            throw std::invalid_argument("unknown segment kind '" + std::string(1, kind) + "'");
    }
}

std::size_t rows(const Segment* segments, std::size_t count, double radius_m, double spacing_m) {
    std::size_t n = 1;
    for (std::size_t i = 0; i < count; ++i) {
        curvature(segments[i].kind, radius_m);  // refuses an unknown kind before anything is written
        if (!std::isfinite(segments[i].length_m)) {
            throw std::invalid_argument("segment length_m must be finite, got " +
                                        std::to_string(segments[i].length_m));
        }
        if (!is_noise(segments[i])) n += samples_of(segments[i], spacing_m);
    }
    return n;
}

Rows::Rows(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
           double spacing_m)
    : size_(rows(segments, count, radius_m, spacing_m)) {
    // The start pose takes the first real segment's gear and curvature (a straight forward
    // stand-in when there is none).
    Segment first{'S', 0.0};
    if (count > 0) first = segments[0];
    for (std::size_t i = 0; i < count; ++i) {
        if (!is_noise(segments[i])) {
            first = segments[i];
            break;
        }
    }
    start_ = {start.x, start.y, start.yaw, gear_of(first.length_m),
              curvature(first.kind, radius_m)};
    double x0 = start.x, y0 = start.y, th0 = start.yaw;
    // sin and cos of th0: a segment's end yaw is the next one's start yaw, to the bit
    double s0 = std::sin(th0), c0 = std::cos(th0);
    std::size_t row = 1;
    pieces_.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        const Segment& seg = segments[i];
        const double kappa = curvature(seg.kind, radius_m);
        if (!is_noise(seg)) {
            const std::size_t n = samples_of(seg, spacing_m);
            pieces_.push_back({row, n, seg.length_m, kappa, x0, y0, th0, c0, s0,
                               gear_of(seg.length_m)});
            row += n;
        }
        // Continue from the exact segment end (noise segments move it too); the unwrapped yaw
        // avoids wrap jumps inside arcs.
        if (kappa == 0.0) {
            x0 += seg.length_m * c0;
            y0 += seg.length_m * s0;
        } else {
            const double th1 = th0 + kappa * seg.length_m;
            const double s1 = std::sin(th1), c1 = std::cos(th1);
            x0 += (s1 - s0) / kappa;
            y0 -= (c1 - c0) / kappa;
            th0 = th1;
            s0 = s1;
            c0 = c1;
        }
    }
    // Trailing noise segments moved only the pose: the last row is the exact end.
    end_ = {x0, y0, th0};
}

void Rows::at(std::size_t row, double* pose, std::int8_t* gear, double* kappa) const {
    if (!(row < size_)) throw std::out_of_range("row " + std::to_string(row) + " of " +
                                                std::to_string(size_));
    // row 0 is the start, row r0 + k - 1 sample k of the piece starting at row r0
    double x = start_.x, y = start_.y, th = start_.yaw;
    std::int8_t g = start_.gear;
    double kap = start_.kappa;
    if (row > 0) {
        std::size_t p = 0;
        while (row >= pieces_[p].first_row + pieces_[p].n) ++p;
        const Piece& piece = pieces_[p];
        const std::size_t k = row - piece.first_row + 1;
        // k/n is exactly 1 at k = n: the segment end is hit exactly.
        const double sl =
            piece.length_m * (static_cast<double>(k) / static_cast<double>(piece.n));
        th = piece.th0 + piece.kappa * sl;
        if (piece.kappa == 0.0) {
            x = piece.x0 + sl * piece.c0;
            y = piece.y0 + sl * piece.s0;
        } else {
            x = piece.x0 + (std::sin(th) - piece.s0) / piece.kappa;
            y = piece.y0 - (std::cos(th) - piece.c0) / piece.kappa;
        }
        g = piece.gear;
        kap = piece.kappa;
    }
    if (row + 1 == size_) x = end_[0], y = end_[1], th = end_[2];
    pose[0] = x;
    pose[1] = y;
    pose[2] = wrap_angle(th);
    if (gear) *gear = g;
    if (kappa) *kappa = kap;
}

void sample(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
            double spacing_m, double* poses, std::int8_t* gears, double* curvatures) {
    const Rows rows(start, segments, count, radius_m, spacing_m);
    for (std::size_t r = 0; r < rows.size(); ++r) {
        rows.at(r, &poses[3 * r], &gears[r], &curvatures[r]);
    }
}

std::size_t sample_every(const Pose& start, const Segment* segments, std::size_t count,
                         double radius_m, double spacing_m, std::size_t stride, double* poses) {
    if (stride < 1) throw std::invalid_argument("the stride must be >= 1");
    const Rows rows(start, segments, count, radius_m, spacing_m);
    std::size_t written = 0;
    for (std::size_t r = 0; r < rows.size(); r += stride) rows.at(r, &poses[3 * written++]);
    return written;
}

}  // namespace parkzero::core::sampling
