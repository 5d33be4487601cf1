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

namespace {

// sample()'s walk along the segments, computing only rows 0, stride, 2 stride, ...: each row is a
// function of its segment's start alone (which every segment end advances exactly, sampled or
// not), so a row comes out the same whatever the stride. emit(row, x, y, yaw, gear, kappa) for
// each computed row, in row order, until it returns false (the walk then ends there); then
// at(row, x, y, yaw) for the last row, which is the exact end.
template <class Emit, class End>
void walk(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
          double spacing_m, std::size_t stride, Emit&& emit, End&& at_end) {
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
    if (!emit(row++, x0, y0, th0, gear_of(first.length_m), curvature(first.kind, radius_m))) {
        return;
    }
    for (std::size_t i = 0; i < count; ++i) {
        const Segment& seg = segments[i];
        const double kappa = curvature(seg.kind, radius_m);
        const double s0 = std::sin(th0), c0 = std::cos(th0);
        if (!is_noise(seg)) {
            const std::size_t n = samples_of(seg, spacing_m);
            const std::int8_t gear = gear_of(seg.length_m);
            // sample k of the segment is row r0 + k - 1: the first on the stride, then every one
            const std::size_t r0 = row;
            for (std::size_t k = 1 + (stride - r0 % stride) % stride; k <= n; k += stride) {
                // k/n is exactly 1 at k = n: the segment end is hit exactly.
                const double sl = seg.length_m * (static_cast<double>(k) / static_cast<double>(n));
                const double th = th0 + kappa * sl;
                const std::size_t r = r0 + k - 1;
                const bool more =
                    kappa == 0.0
                        ? emit(r, x0 + sl * c0, y0 + sl * s0, th, gear, kappa)
                        : emit(r, x0 + (std::sin(th) - s0) / kappa,
                               y0 - (std::cos(th) - c0) / kappa, th, gear, kappa);
                if (!more) return;
            }
            row = r0 + n;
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
    at_end(row - 1, x0, y0, th0);
}

}  // namespace

void sample(const Pose& start, const Segment* segments, std::size_t count, double radius_m,
            double spacing_m, double* poses, std::int8_t* gears, double* curvatures) {
    auto put = [poses](std::size_t row, double x, double y, double th) {
        poses[3 * row] = x;
        poses[3 * row + 1] = y;
        poses[3 * row + 2] = wrap_angle(th);
    };
    walk(start, segments, count, radius_m, spacing_m, 1,
         [&](std::size_t row, double x, double y, double th, std::int8_t gear, double kappa) {
             put(row, x, y, th);
             gears[row] = gear;
             curvatures[row] = kappa;
             return true;
         },
         put);
}

std::size_t sample_every(const Pose& start, const Segment* segments, std::size_t count,
                         double radius_m, double spacing_m, std::size_t stride, double* poses) {
    if (stride < 1) throw std::invalid_argument("the stride must be >= 1");
    std::size_t written = 0;
    auto put = [&](std::size_t row, double x, double y, double th) {
        if (row % stride != 0) return;
        const std::size_t out = row / stride;
        poses[3 * out] = x;
        poses[3 * out + 1] = y;
        poses[3 * out + 2] = wrap_angle(th);
        written = std::max(written, out + 1);
    };
    walk(start, segments, count, radius_m, spacing_m, stride,
         [&](std::size_t row, double x, double y, double th, std::int8_t, double) {
             put(row, x, y, th);
             return true;
         },
         put);
    return written;
}

void sample_every_in_stretches(const Pose& start, const Segment* segments, std::size_t count,
                               double radius_m, double spacing_m, std::size_t stride,
                               std::size_t size, const Take& take, std::vector<double>& buffer) {
    if (stride < 1) throw std::invalid_argument("the stride must be >= 1");
    // walk emits the last row before at_end corrects it to the exact end: it is held back for
    // at_end, so that every row is handed over once, with sample_every's value.
    const std::size_t last = rows(segments, count, radius_m, spacing_m) - 1;
    buffer.clear();
    if (size < 1) throw std::invalid_argument("a stretch must hold >= 1 row");
    auto put = [&](std::size_t row, double x, double y, double th) {
        // walk computes only the rows on the stride, and the last
        if (row % stride == 0) buffer.insert(buffer.end(), {x, y, wrap_angle(th)});
        if (buffer.size() < 3 * size && row != last) return true;
        if (buffer.empty()) return false;  // the last row is off the stride: nothing left
        size = take(buffer.data(), buffer.size() / 3);
        buffer.clear();
        return size > 0;
    };
    walk(start, segments, count, radius_m, spacing_m, stride,
         [&](std::size_t row, double x, double y, double th, std::int8_t, double) {
             return row == last || put(row, x, y, th);
         },
         put);
}

}  // namespace parkzero::core::sampling
