// Angle wrapping, each exactly as the Python expression it replaces rounds.
#pragma once

#include <cmath>

namespace parkzero::core {

inline constexpr double kPi = 3.141592653589793;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kHalfPi = 0.5 * kPi;

// fmod(a, b), which is exact: a itself when |a| < |b|, as nearly every angle here is, without
// the libm call (NaN takes the call).
inline double exact_fmod(double a, double b) {
    return std::fabs(a) < std::fabs(b) ? a : std::fmod(a, b);
}

// Python's float `a % b` (and numpy's np.mod): the fmod remainder moved to the sign of b.
inline double py_mod(double a, double b) {
    double m = exact_fmod(a, b);
    if (m != 0.0) {
        if ((b < 0.0) != (m < 0.0)) m += b;
    } else {
        m = std::copysign(0.0, b);
    }
    return m;
}

// To [-pi, pi] the way OMPL does (fmod based), so Reeds–Shepp feasibility tests match it.
inline double mod2pi_signed(double x) {
    double v = exact_fmod(x, kTwoPi);
    if (v < -kPi) {
        v += kTwoPi;
    } else if (v > kPi) {
        v -= kTwoPi;
    }
    return v;
}

// To (-pi, pi], as parkzero.vehicle.wrap_angle.
inline double wrap_angle(double a) {
    const double w = py_mod(a + kPi, kTwoPi) - kPi;
    return w <= -kPi ? w + kTwoPi : w;
}

}  // namespace parkzero::core
