#include "reeds_shepp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "angles.hpp"

namespace parkzero::core::reeds_shepp {
namespace {

// Feasibility slack on the sign constraints of t/u/v; OMPL's value, so results agree with it.
constexpr double kZero = 10.0 * std::numeric_limits<double>::epsilon();

// One evaluation's (t, u, v). Names follow Reeds & Shepp: p/m = forward/backward, u = an arc
// that shares its length with a neighbour.
struct Tuv {
    double t;
    double u;
    double v;
};

// A base formula takes the normalised goal (x, y, phi) with sin(phi) and cos(phi), which every
// transform of one pair shares up to sign; false where the word is infeasible.
using Solver = bool (*)(double x, double y, double phi, double sphi, double cphi, Tuv& out);

// t and v of the CCCC formulas from their middle arcs u and v (v = -u in 8.7, u in 8.8).
void tau_omega(double u, double v, double xi, double eta, double phi, Tuv& out) {
    const double delta = mod2pi_signed(u - v);
    const double a = std::sin(u) - std::sin(delta);
    const double b = std::cos(u) - std::cos(delta) - 1.0;
    const double t1 = std::atan2(eta * a - xi * b, xi * a + eta * b);
    const double t2 = 2.0 * (std::cos(delta) - std::cos(v) - std::cos(u)) + 3.0;
    out.t = t2 < 0 ? mod2pi_signed(t1 + kPi) : mod2pi_signed(t1);
    out.v = mod2pi_signed(out.t - u + v - phi);
}

// Formula 8.1: L+ S+ L+.
bool lpsplp(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x - sphi, eta = y - 1.0 + cphi;
    o.u = std::sqrt(xi * xi + eta * eta);
    o.t = std::atan2(eta, xi);
    if (!(o.t >= -kZero)) return false;
    o.v = mod2pi_signed(phi - o.t);
    return o.v >= -kZero;
}

// Formula 8.2: L+ S+ R+.
bool lpsprp(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x + sphi, eta = y - 1.0 - cphi;
    const double u1 = xi * xi + eta * eta;
    if (!(u1 >= 4.0)) return false;
    o.u = std::sqrt(u1 - 4.0);
    o.t = mod2pi_signed(std::atan2(eta, xi) + std::atan2(2.0, o.u));
    o.v = mod2pi_signed(o.t - phi);
    return o.t >= -kZero && o.v >= -kZero;
}

// Formulas 8.3/8.4: L+ R- L(either gear).
bool lprml(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x - sphi, eta = y - 1.0 + cphi;
    const double u1 = std::sqrt(xi * xi + eta * eta);
    if (!(u1 <= 4.0)) return false;
    o.u = -2.0 * std::asin(0.25 * u1);
    o.t = mod2pi_signed(std::atan2(eta, xi) + 0.5 * o.u + kPi);
    o.v = mod2pi_signed(phi - o.t + o.u);
    return o.t >= -kZero && o.u <= kZero;
}

// Formula 8.7: L+ R+u L-u R-.
bool lpruplumrm(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x + sphi, eta = y - 1.0 - cphi;
    const double rho = 0.25 * (2.0 + std::sqrt(xi * xi + eta * eta));
    if (!(rho <= 1.0)) return false;
    o.u = std::acos(rho);
    tau_omega(o.u, -o.u, xi, eta, phi, o);
    return o.t >= -kZero && o.v <= kZero;
}

// Formula 8.8: L+ R-u L-u R+.
bool lprumlumrp(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x + sphi, eta = y - 1.0 - cphi;
    const double rho = (20.0 - xi * xi - eta * eta) / 16.0;
    if (!(rho >= 0.0 && rho <= 1.0)) return false;
    o.u = -std::acos(rho);
    if (!(o.u >= -kHalfPi)) return false;
    tau_omega(o.u, o.u, xi, eta, phi, o);
    return o.t >= -kZero && o.v >= -kZero;
}

// Formula 8.9: L+ R-(pi/2) S- L-.
bool lprmsmlm(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x - sphi, eta = y - 1.0 + cphi;
    const double rho = std::sqrt(xi * xi + eta * eta);
    if (!(rho >= 2.0)) return false;
    const double r = std::sqrt(rho * rho - 4.0);
    o.u = 2.0 - r;
    o.t = mod2pi_signed(std::atan2(eta, xi) + std::atan2(r, -2.0));
    o.v = mod2pi_signed(phi - kHalfPi - o.t);
    return o.t >= -kZero && o.u <= kZero && o.v <= kZero;
}

// Formula 8.10: L+ R-(pi/2) S- R-.
bool lprmsmrm(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x + sphi, eta = y - 1.0 - cphi;
    const double rho = std::sqrt(eta * eta + xi * xi);
    if (!(rho >= 2.0)) return false;
    o.t = std::atan2(xi, -eta);
    o.u = 2.0 - rho;
    o.v = mod2pi_signed(o.t + kHalfPi - phi);
    return o.t >= -kZero && o.u <= kZero && o.v <= kZero;
}

// Formula 8.11: L+ R-(pi/2) S- L-(pi/2) R+.
bool lprmslmrp(double x, double y, double phi, double sphi, double cphi, Tuv& o) {
    const double xi = x + sphi, eta = y - 1.0 - cphi;
    const double rho = std::sqrt(xi * xi + eta * eta);
    if (!(rho >= 2.0)) return false;
    o.u = 4.0 - std::sqrt(rho * rho - 4.0);
    if (!(o.u <= kZero)) return false;
    o.t = mod2pi_signed(
        std::atan2((4.0 - o.u) * xi - 2.0 * eta, -2.0 * xi + (o.u - 4.0) * eta));
    o.v = mod2pi_signed(o.t - phi);
    return o.t >= -kZero && o.v >= -kZero;
}

// A base formula, its segment kinds, how (t, u, v) map to normalised segment lengths, and its
// driven length in the heuristic's summation order (see shortest_length).
struct Family {
    Solver solve;
    const char* kinds;
    std::size_t size;
    bool backwards;
    void (*lengths)(const Tuv&, double* out);
    double (*driven)(const Tuv&);
};

// Segment lengths of each family from its (t, u, v).
void lengths_tuv(const Tuv& s, double* o) {
    o[0] = s.t;
    o[1] = s.u;
    o[2] = s.v;
}
void lengths_tu_mu_v(const Tuv& s, double* o) {
    o[0] = s.t;
    o[1] = s.u;
    o[2] = -s.u;
    o[3] = s.v;
}
void lengths_tuuv(const Tuv& s, double* o) {
    o[0] = s.t;
    o[1] = s.u;
    o[2] = s.u;
    o[3] = s.v;
}
void lengths_t_half_uv(const Tuv& s, double* o) {
    o[0] = s.t;
    o[1] = -kHalfPi;
    o[2] = s.u;
    o[3] = s.v;
}
void lengths_t_half_u_half_v(const Tuv& s, double* o) {
    o[0] = s.t;
    o[1] = -kHalfPi;
    o[2] = s.u;
    o[3] = -kHalfPi;
    o[4] = s.v;
}

// Driven lengths as the heuristic sums them.
double driven_tuv(const Tuv& s) { return std::fabs(s.t) + std::fabs(s.u) + std::fabs(s.v); }
double driven_t2uv(const Tuv& s) {
    return std::fabs(s.t) + 2.0 * std::fabs(s.u) + std::fabs(s.v);
}
double driven_tuv_half(const Tuv& s) { return driven_tuv(s) + kHalfPi; }
double driven_tuv_pi(const Tuv& s) { return driven_tuv(s) + kPi; }

const Family kFamilies[] = {
    {lpsplp, "LSL", 3, false, lengths_tuv, driven_tuv},
    {lpsprp, "LSR", 3, false, lengths_tuv, driven_tuv},
    {lprml, "LRL", 3, true, lengths_tuv, driven_tuv},
    {lpruplumrm, "LRLR", 4, false, lengths_tu_mu_v, driven_t2uv},
    {lprumlumrp, "LRLR", 4, false, lengths_tuuv, driven_t2uv},
    {lprmsmlm, "LRSL", 4, true, lengths_t_half_uv, driven_tuv_half},
    {lprmsmrm, "LRSR", 4, true, lengths_t_half_uv, driven_tuv_half},
    {lprmslmrp, "LRSLR", 5, false, lengths_t_half_u_half_v, driven_tuv_pi},
};

// One transform of the normalised goal: what the base formula sees, and how to map its word
// back. sin(-phi) = -sin(phi) and cos(-phi) = cos(phi) exactly in libm, so trig is done once.
struct Transformed {
    double x, y, phi, sphi;
    bool timeflip, reflect, backwards;
};

// Identity, timeflip, reflect, timeflip+reflect; then the same four "backwards" (reversing the
// word maps the goal into its own frame, mirrored: OMPL's xb/yb).
struct Transforms {
    Transformed rows[8];
    double cphi;
};

Transforms transforms(const Pose& p) {
    const double sphi = std::sin(p.yaw), cphi = std::cos(p.yaw);
    const double xb = p.x * cphi + p.y * sphi, yb = p.x * sphi - p.y * cphi;
    return {{{p.x, p.y, p.yaw, sphi, false, false, false},
             {-p.x, p.y, -p.yaw, -sphi, true, false, false},
             {p.x, -p.y, -p.yaw, -sphi, false, true, false},
             {-p.x, -p.y, p.yaw, sphi, true, true, false},
             {xb, yb, p.yaw, sphi, false, false, true},
             {-xb, yb, -p.yaw, -sphi, true, false, true},
             {xb, -yb, -p.yaw, -sphi, false, true, true},
             {-xb, -yb, p.yaw, sphi, true, true, true}},
            cphi};
}

std::size_t rows_of(const Family& fam) { return fam.backwards ? 8 : 4; }

char swap_lr(char k) { return k == 'L' ? 'R' : (k == 'R' ? 'L' : k); }

}  // namespace

std::vector<Word> all_words(const Pose& start, const Pose& goal, double radius_m) {
    const Transforms tf = transforms(normalise(start, goal, radius_m));
    std::vector<Word> words;
    words.reserve(44);
    for (const Family& fam : kFamilies) {
        for (std::size_t r = 0; r < rows_of(fam); ++r) {
            const Transformed& in = tf.rows[r];
            Tuv sol;
            if (!fam.solve(in.x, in.y, in.phi, in.sphi, tf.cphi, sol)) continue;
            double lengths[Word::kMaxSegments];
            char kinds[Word::kMaxSegments];
            fam.lengths(sol, lengths);
            std::copy(fam.kinds, fam.kinds + fam.size, kinds);
            if (in.backwards) {
                std::reverse(lengths, lengths + fam.size);
                std::reverse(kinds, kinds + fam.size);
            }
            for (std::size_t i = 0; i < fam.size; ++i) {
                if (in.reflect) kinds[i] = swap_lr(kinds[i]);
                if (in.timeflip) lengths[i] = -lengths[i];
            }
            words.push_back(make_word(kinds, lengths, fam.size, radius_m));
        }
    }
    sort_by_length(words);
    return words;
}

double shortest_length(const Pose& start, const Pose& goal, double radius_m, double enough) {
    const Transforms tf = transforms(normalise(start, goal, radius_m));
    double best = std::numeric_limits<double>::infinity();
    for (const Family& fam : kFamilies) {
        for (std::size_t r = 0; r < rows_of(fam); ++r) {
            const Transformed& in = tf.rows[r];
            Tuv sol;
            if (fam.solve(in.x, in.y, in.phi, in.sphi, tf.cphi, sol)) {
                best = std::min(best, fam.driven(sol));
            }
        }
        // the final minimum is <= best, and x * radius_m rounds monotonically
        if (best * radius_m <= enough) break;
    }
    return best * radius_m;
}

}  // namespace parkzero::core::reeds_shepp
