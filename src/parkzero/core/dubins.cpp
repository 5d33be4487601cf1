#include "dubins.hpp"

#include <cmath>

#include "angles.hpp"

namespace parkzero::core::dubins {
namespace {

// Arcs this close to a full turn are snapped to zero: floating-point noise would add a 2*pi loop.
constexpr double kSnapRad = 1e-10;

// To [0, 2*pi), a hair below 2*pi snapped to 0.
double mod2pi_positive(double a) {
    const double v = py_mod(a, kTwoPi);
    return v > kTwoPi - kSnapRad ? 0.0 : v;
}

// The L-based formulas on the normalised goal; the R-based words solve the mirrored goal.
bool lsl(double x, double y, double phi, double* tuv) {
    const double xi = x - std::sin(phi), eta = y - 1.0 + std::cos(phi);
    tuv[1] = std::sqrt(xi * xi + eta * eta);
    tuv[0] = mod2pi_positive(std::atan2(eta, xi));
    tuv[2] = mod2pi_positive(phi - tuv[0]);
    return true;
}

bool lsr(double x, double y, double phi, double* tuv) {
    const double xi = x + std::sin(phi), eta = y - 1.0 - std::cos(phi);
    const double d2 = xi * xi + eta * eta;
    if (d2 < 4.0) return false;
    tuv[1] = std::sqrt(d2 - 4.0);
    tuv[0] = mod2pi_positive(std::atan2(eta, xi) + std::atan2(2.0, tuv[1]));
    tuv[2] = mod2pi_positive(tuv[0] - phi);
    return true;
}

// The first and last left circles' centres are d apart; the middle right circle touches both,
// so its arc u satisfies d = 4 sin(u/2). Dubins takes the long (u >= pi) branch.
bool lrl(double x, double y, double phi, double* tuv) {
    const double xi = x - std::sin(phi), eta = y - 1.0 + std::cos(phi);
    const double d = std::sqrt(xi * xi + eta * eta);
    if (d > 4.0) return false;
    tuv[1] = kTwoPi - 2.0 * std::asin(0.25 * d);
    tuv[0] = mod2pi_positive(std::atan2(eta, xi) + 0.5 * tuv[1]);
    tuv[2] = mod2pi_positive(phi - tuv[0] + tuv[1]);
    return true;
}

struct DubinsWord {
    const char* kinds;
    bool (*solve)(double, double, double, double*);
    bool mirrored;
};

const DubinsWord kWords[] = {
    {"LSL", lsl, false}, {"RSR", lsl, true}, {"LSR", lsr, false},
    {"RSL", lsr, true},  {"LRL", lrl, false}, {"RLR", lrl, true},
};

}  // namespace

std::vector<Word> all_words(const Pose& start, const Pose& goal, double radius_m) {
    std::vector<Word> words;
    words.reserve(6);
    enumerate_words(start, goal, radius_m, words);
    sort_by_length(words);
    return words;
}

void enumerate_words(const Pose& start, const Pose& goal, double radius_m,
                     std::vector<Word>& words) {
    const Pose p = normalise(start, goal, radius_m);
    words.clear();
    for (const DubinsWord& w : kWords) {
        double tuv[3];
        const bool ok = w.mirrored ? w.solve(p.x, -p.y, -p.yaw, tuv) : w.solve(p.x, p.y, p.yaw, tuv);
        if (ok) words.push_back(make_word(w.kinds, tuv, 3, radius_m));
    }
}

}  // namespace parkzero::core::dubins
