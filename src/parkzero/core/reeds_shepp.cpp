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

// One transform of the normalised goal: what the base formula sees, and how to map its word
// back. sin(-phi) = -sin(phi) and cos(-phi) = cos(phi) exactly in libm, so trig is done once.
// The goal's left (ll_*) and right (lr_*) turning circles' centres relative to the start's left
// one, with their distances and the left one's bearing: several formulas need the same ones, so
// each is computed once per transform (the same expressions, so the same bits).
struct Transformed {
    double x, y, phi, sphi;
    bool timeflip, reflect, backwards;
    double ll_xi, ll_eta, ll_rho, ll_theta;  // x - sin(phi), y - 1 + cos(phi)
    double lr_xi, lr_eta, lr_rho2, lr_rho;   // x + sin(phi), y - 1 - cos(phi)
};

// A base formula takes one transform of the normalised goal; false where the word is infeasible.
using Solver = bool (*)(const Transformed& in, Tuv& out);

// t and v of the CCCC formulas from their middle arcs u and v (v = -u in 8.7, u in 8.8): either
// way cos(v) is cos(u), to the bit (cos is even in libm, as transforms relies on).
void tau_omega(double u, double v, double xi, double eta, double phi, Tuv& out) {
    const double delta = mod2pi_signed(u - v);
    const double cu = std::cos(u), cdelta = std::cos(delta);
    const double a = std::sin(u) - std::sin(delta);
    const double b = cu - cdelta - 1.0;
    const double t1 = std::atan2(eta * a - xi * b, xi * a + eta * b);
    const double t2 = 2.0 * (cdelta - cu - cu) + 3.0;
    out.t = t2 < 0 ? mod2pi_signed(t1 + kPi) : mod2pi_signed(t1);
    out.v = mod2pi_signed(out.t - u + v - phi);
}

// Formula 8.1: L+ S+ L+.
bool lpsplp(const Transformed& in, Tuv& o) {
    o.u = in.ll_rho;
    o.t = in.ll_theta;
    if (!(o.t >= -kZero)) return false;
    o.v = mod2pi_signed(in.phi - o.t);
    return o.v >= -kZero;
}

// Formula 8.2: L+ S+ R+.
bool lpsprp(const Transformed& in, Tuv& o) {
    const double u1 = in.lr_rho2;
    if (!(u1 >= 4.0)) return false;
    o.u = std::sqrt(u1 - 4.0);
    o.t = mod2pi_signed(std::atan2(in.lr_eta, in.lr_xi) + std::atan2(2.0, o.u));
    o.v = mod2pi_signed(o.t - in.phi);
    return o.t >= -kZero && o.v >= -kZero;
}

// Formulas 8.3/8.4: L+ R- L(either gear).
bool lprml(const Transformed& in, Tuv& o) {
    const double u1 = in.ll_rho;
    if (!(u1 <= 4.0)) return false;
    o.u = -2.0 * std::asin(0.25 * u1);
    o.t = mod2pi_signed(in.ll_theta + 0.5 * o.u + kPi);
    o.v = mod2pi_signed(in.phi - o.t + o.u);
    return o.t >= -kZero && o.u <= kZero;
}

// Formula 8.7: L+ R+u L-u R-.
bool lpruplumrm(const Transformed& in, Tuv& o) {
    const double rho = 0.25 * (2.0 + in.lr_rho);
    if (!(rho <= 1.0)) return false;
    o.u = std::acos(rho);
    tau_omega(o.u, -o.u, in.lr_xi, in.lr_eta, in.phi, o);
    return o.t >= -kZero && o.v <= kZero;
}

// Formula 8.8: L+ R-u L-u R+.
bool lprumlumrp(const Transformed& in, Tuv& o) {
    const double xi = in.lr_xi, eta = in.lr_eta;
    const double rho = (20.0 - xi * xi - eta * eta) / 16.0;
    if (!(rho >= 0.0 && rho <= 1.0)) return false;
    o.u = -std::acos(rho);
    if (!(o.u >= -kHalfPi)) return false;
    tau_omega(o.u, o.u, xi, eta, in.phi, o);
    return o.t >= -kZero && o.v >= -kZero;
}

// Formula 8.9: L+ R-(pi/2) S- L-.
bool lprmsmlm(const Transformed& in, Tuv& o) {
    const double rho = in.ll_rho;
    if (!(rho >= 2.0)) return false;
    const double r = std::sqrt(rho * rho - 4.0);
    o.u = 2.0 - r;
    o.t = mod2pi_signed(in.ll_theta + std::atan2(r, -2.0));
    o.v = mod2pi_signed(in.phi - kHalfPi - o.t);
    return o.t >= -kZero && o.u <= kZero && o.v <= kZero;
}

// Formula 8.10: L+ R-(pi/2) S- R-.
bool lprmsmrm(const Transformed& in, Tuv& o) {
    const double rho = in.lr_rho;  // sqrt(eta^2 + xi^2): addition commutes exactly
    if (!(rho >= 2.0)) return false;
    o.t = std::atan2(in.lr_xi, -in.lr_eta);
    o.u = 2.0 - rho;
    o.v = mod2pi_signed(o.t + kHalfPi - in.phi);
    return o.t >= -kZero && o.u <= kZero && o.v <= kZero;
}

// Formula 8.11: L+ R-(pi/2) S- L-(pi/2) R+.
bool lprmslmrp(const Transformed& in, Tuv& o) {
    const double xi = in.lr_xi, eta = in.lr_eta;
    const double rho = in.lr_rho;
    if (!(rho >= 2.0)) return false;
    o.u = 4.0 - std::sqrt(rho * rho - 4.0);
    if (!(o.u <= kZero)) return false;
    o.t = mod2pi_signed(
        std::atan2((4.0 - o.u) * xi - 2.0 * eta, -2.0 * xi + (o.u - 4.0) * eta));
    o.v = mod2pi_signed(o.t - in.phi);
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

// Identity, timeflip, reflect, timeflip+reflect; then the same four "backwards" (reversing the
// word maps the goal into its own frame, mirrored: OMPL's xb/yb). Only the backwards families
// read the last four, so their circles are computed once the first of those is reached
// (shortest_length may stop before).
struct Transforms {
    Transformed rows[8];
    double cphi;
    std::size_t ready = 0;  // rows whose circles are computed

    void prepare(std::size_t n) {
        for (; ready < n; ++ready) {
            Transformed& r = rows[ready];
            r.ll_xi = r.x - r.sphi;
            r.ll_eta = r.y - 1.0 + cphi;
            r.ll_rho = std::sqrt(r.ll_xi * r.ll_xi + r.ll_eta * r.ll_eta);
            r.ll_theta = std::atan2(r.ll_eta, r.ll_xi);
            r.lr_xi = r.x + r.sphi;
            r.lr_eta = r.y - 1.0 - cphi;
            r.lr_rho2 = r.lr_xi * r.lr_xi + r.lr_eta * r.lr_eta;
            r.lr_rho = std::sqrt(r.lr_rho2);
        }
    }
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
    std::vector<Word> words;
    words.reserve(44);
    enumerate_words(start, goal, radius_m, words);
    sort_by_length(words);
    return words;
}

void enumerate_words(const Pose& start, const Pose& goal, double radius_m,
                     std::vector<Word>& words) {
    Transforms tf = transforms(normalise(start, goal, radius_m));
    words.clear();
    for (const Family& fam : kFamilies) {
        tf.prepare(rows_of(fam));
        for (std::size_t r = 0; r < rows_of(fam); ++r) {
            const Transformed& in = tf.rows[r];
            Tuv sol;
            if (!fam.solve(in, sol)) continue;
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
}

double shortest_length(const Pose& start, const Pose& goal, double radius_m, double enough) {
    Transforms tf = transforms(normalise(start, goal, radius_m));
    double best = std::numeric_limits<double>::infinity();
    for (const Family& fam : kFamilies) {
        tf.prepare(rows_of(fam));
        for (std::size_t r = 0; r < rows_of(fam); ++r) {
            const Transformed& in = tf.rows[r];
            Tuv sol;
            if (fam.solve(in, sol)) {
                best = std::min(best, fam.driven(sol));
            }
        }
        // the final minimum is <= best, and x * radius_m rounds monotonically
        if (best * radius_m <= enough) break;
    }
    return best * radius_m;
}

}  // namespace parkzero::core::reeds_shepp
