#include "sampling.hpp"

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

void sample(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
            double spacing_m, double* poses, std::int8_t* gears, double* curvatures) {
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
    double x0 = start.x, y0 = start.y, th0 = start.yaw;
    std::size_t row = 0;
    auto emit = [&](double x, double y, double th, std::int8_t gear, double kappa) {
        poses[3 * row] = x;
        poses[3 * row + 1] = y;
        poses[3 * row + 2] = wrap_angle(th);
        gears[row] = gear;
        curvatures[row] = kappa;
        ++row;
    };
    emit(x0, y0, th0, gear_of(first.length_m), curvature(first.kind, radius_m));
    for (std::size_t i = 0; i < count; ++i) {
        const Segment& seg = segments[i];
        const double kappa = curvature(seg.kind, radius_m);
        const double s0 = std::sin(th0), c0 = std::cos(th0);
        if (!is_noise(seg)) {
            const std::size_t n = samples_of(seg, spacing_m);
            const std::int8_t gear = gear_of(seg.length_m);
            for (std::size_t k = 1; k <= n; ++k) {
                // k/n is exactly 1 at k = n: the segment end is hit exactly.
                const double sl = seg.length_m * (static_cast<double>(k) / static_cast<double>(n));
                const double th = th0 + kappa * sl;
                if (kappa == 0.0) {
                    emit(x0 + sl * c0, y0 + sl * s0, th, gear, kappa);
                } else {
                    emit(x0 + (std::sin(th) - s0) / kappa, y0 - (std::cos(th) - c0) / kappa, th,
                         gear, kappa);
                }
            }
        }
        // Continue from the exact segment end (noise segments move it too); the unwrapped yaw
        // avoids wrap jumps inside arcs.
        if (kappa == 0.0) {
            x0 += seg.length_m * c0;
            y0 += seg.length_m * s0;
        } else {
            const double th1 = th0 + kappa * seg.length_m;
            x0 += (std::sin(th1) - s0) / kappa;
            y0 -= (std::cos(th1) - c0) / kappa;
            th0 = th1;
        }
    }
    // Trailing noise segments moved only the pose: the last row is the exact end.
    --row;
    poses[3 * row] = x0;
    poses[3 * row + 1] = y0;
    poses[3 * row + 2] = wrap_angle(th0);
}

}  // namespace parkzero::core::sampling
