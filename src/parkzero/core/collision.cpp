#include "collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace parkzero::core::collision {
namespace {

// The obstacle boxes are culled against the footprint's box grown by this much, so that rounding
// in the box never culls an obstacle the exact test would find touching.
constexpr double kCullPadM = 1e-9;

// 2.3 skips a point whose Lipschitz bound from the circles is above -tol by this much: the bound
// and the point's own test differ by the rounding of node values and placed points (~1e-14 m).
constexpr double kLipschitzPadM = 1e-9;

// The prefilter's and the clearance bound's loops, built twice where GCC can pick at load time:
// for AVX2 machines (rint and floor become one instruction each, roundsd) and for any x86-64.
// Both round alike (IEEE operations, no contraction: setup.py), so the verdicts are the same.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define PARKZERO_HOT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PARKZERO_HOT_CLONES
#endif

// Per-thread buffers of a query, reused across queries (a search makes thousands, each of a few
// hundred poses): the open poses' indices, stage 2.2's bounds [open, k], the motions' cuts, and
// the verdicts first_hits reads.
struct Scratch {
    std::vector<std::size_t> idx;
    std::vector<double> centre_lower;
    std::vector<std::ptrdiff_t> cut;
    std::vector<std::size_t> motion;
    std::vector<std::int8_t> verdict;
};
// Not inlined: GCC would otherwise look the thread-local address up again (__tls_get_addr, in a
// shared library) at every loop that uses a buffer.
[[gnu::noinline]] Scratch& scratch() {
    thread_local Scratch buffers;
    return buffers;
}

// The yaws' cosines and sines, once per query.
struct Trig {
    std::vector<double> c, s;
    Trig(const double* poses, std::size_t n) : c(n), s(n) {
        for (std::size_t i = 0; i < n; ++i) {
            c[i] = std::cos(poses[3 * i + 2]);
            s[i] = std::sin(poses[3 * i + 2]);
        }
    }
};

// Which open poses a known hit makes irrelevant: per motion the position of its first known
// outside or hitting pose (prefix), or -1 once it has one (no prefix: the whole motion collides).
class Skip {
public:
    Skip(std::size_t n, std::size_t per_motion, bool prefix, std::int8_t* verdict,
         std::vector<std::ptrdiff_t>& cut, std::vector<std::size_t>& motion)
        : per_motion_(per_motion), prefix_(prefix), verdict_(verdict), cut_(cut),
          motion_(motion) {
        cut_.assign(per_motion ? n / per_motion : 0, static_cast<std::ptrdiff_t>(n));
        // i / per_motion for every pose, counted up (a division per test is dearer)
        motion_.resize(per_motion ? n : 0);
        for (std::size_t i = 0, m = 0, left = per_motion; i < motion_.size(); ++i) {
            motion_[i] = m;
            if (--left == 0) {
                ++m;
                left = per_motion;
            }
        }
    }

    void record_hit(std::size_t i) {
        if (per_motion_ == 0) return;
        std::ptrdiff_t& cut = cut_[motion_[i]];
        if (prefix_) {
            if (static_cast<std::ptrdiff_t>(i) < cut) cut = static_cast<std::ptrdiff_t>(i);
        } else {
            cut = -1;
        }
    }

    // Whether pose i's motion leaves it in play (survivors' test, less the verdict's).
    bool alive(std::size_t i) const {
        if (per_motion_ == 0) return true;
        const std::ptrdiff_t cut = cut_[motion_[i]];
        return prefix_ ? static_cast<std::ptrdiff_t>(i) < cut : cut >= 0;
    }

    // The open poses of a stage (idx [n], in order) that stay in play, compacted in place; the
    // others become kSkipped. Run after every hit of the stage is recorded. rows [n, width]
    // (if given) are compacted along with idx.
    std::size_t survivors(std::size_t* idx, std::size_t n, double* rows = nullptr,
                          std::size_t width = 0) const {
        std::size_t out = 0;
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t i = idx[j];
            if (verdict_[i] != kUndecided) continue;
            if (alive(i)) {
                if (rows && out != j) std::copy_n(rows + j * width, width, rows + out * width);
                idx[out++] = i;
            } else {
                verdict_[i] = kSkipped;
            }
        }
        return out;
    }

private:
    std::size_t per_motion_;
    bool prefix_;
    std::int8_t* verdict_;
    std::vector<std::ptrdiff_t>& cut_;
    std::vector<std::size_t>& motion_;  // [n] each pose's motion
};

Counts count(const std::int8_t* verdict, std::size_t n) {
    Counts c;
    for (std::size_t i = 0; i < n; ++i) {
        switch (verdict[i]) {
            case kFree: ++c.free; break;
            case kOutside: ++c.outside; break;
            case kHit: ++c.hit; break;
            case kSkipped: ++c.skipped; break;
            default: break;  // kUndecided: counted by stage 3
        }
    }
    return c;
}

}  // namespace

// 2.1) one circle about the footprint centre holding the whole footprint, or its centre
//      certainly inside an obstacle: one lookup decides most poses away from obstacles.
inline Verdict World::centre_circle(double x, double y, double c, double s, double* one) const {
    const double free_one = fp_.bounding_radius + tol_, neg_tol = -tol_;
    double squared;
    const double value =
        field_.nearest_node(x + fp_.centre_offset * c, y + fp_.centre_offset * s, squared);
    if (one) *one = value - field_.gap_of(squared);
    // the gap only where it can decide (distance_field.hpp: value <= free_one is never free,
    // value >= -tol never a hit)
    if (value > free_one && value - field_.gap_of(squared) > free_one) return kFree;
    if (value < neg_tol && value + field_.gap_of(squared) < neg_tol) return kHit;
    return kUndecided;
}

// 2.2) k circles along the axis: free if every circle's clearance lower bound exceeds its
//      radius; hit if a centre is certainly inside an obstacle. Each circle's lower bound
//      value - gap of f at its centre lands in lower [k], for 2.3 (all k unless a hit), and
//      their least in *least (if given, and unless a hit).
inline Verdict World::axis_circles(double x, double y, double c, double s, double* lower,
                                   double* least) const {
    const double free_k = fp_.circle_radius + tol_, neg_tol = -tol_;
    const std::size_t num_circles = fp_.circle_offsets.size();
    bool all_free = true;
    double m = std::numeric_limits<double>::infinity();  // in the clearance bound's comparison
    for (std::size_t q = 0; q < num_circles; ++q) {
        const double off = fp_.circle_offsets[q];
        double value, gap;
        field_.nearest(x + c * off, y + s * off, value, gap);
        if (value + gap < neg_tol) return kHit;  // then not every circle is clear either
        lower[q] = value - gap;
        if (!(lower[q] > free_k)) all_free = false;
        if (lower[q] < m) m = lower[q];
    }
    if (least) *least = m;
    return all_free ? kFree : kUndecided;
}

// 2.3) a point of the outline certainly inside an obstacle (a boundary point strictly inside
//      means the areas overlap): the corners, then points along the edges (two passes), which
//      catch thin walls and curbs crossing the car that no axis point or corner is in.
//      A point is looked up only when the circles' bounds lower [k] leave it possible: f is
//      1-Lipschitz, so at a point p, value + gap >= f(p) >= (value_q - gap_q) - |p - c_q|
//      for every circle centre c_q (distance_field.hpp), taken at p's nearest centre; where
//      that is above -tol by kLipschitzPadM (far more than the rounding of the nodes' values
//      and of the placed points), p's own test cannot find it inside: the verdict is the same.
//      The points are grouped by their nearest centre, farthest first (World::outline_):
//      once a group's point passes that bound, its nearer ones do too (rounding is monotonic),
//      and the group's rest is not looked at.
inline bool World::outline_hit(const OutlinePass& pass, double x, double y, double c, double s,
                               const double* lower) const {
    const double neg_tol = -tol_, skip_above = neg_tol + kLipschitzPadM;
    const OutlinePoint* pts = pass.data();
    for (std::size_t p = 0; p < pass.size();) {
        const OutlinePoint& point = pts[p];
        if (lower[point.circle] - point.distance > skip_above) {
            p = point.group_end;  // and so the rest of its group
            continue;
        }
        const double lx = point.x, ly = point.y;
        // x + c * lx - s * ly and y + s * lx + c * ly, left to right as numpy does
        double px = x + c * lx;
        px = px - s * ly;
        double py = y + s * lx;
        py = py + c * ly;
        double squared;
        const double value = field_.nearest_node(px, py, squared);
        if (value < neg_tol && value + field_.gap_of(squared) < neg_tol) return true;
        ++p;
    }
    return false;
}

PARKZERO_HOT_CLONES void World::stages(const double* poses, std::size_t n, const double* cs,
                                       const double* sn, std::size_t per_motion, bool prefix,
                                       std::int8_t* verdict, Lookups looked) const {
    Scratch& buffers = scratch();
    Skip skip(n, per_motion, prefix, verdict, buffers.cut, buffers.motion);
    std::vector<std::size_t>& idx = buffers.idx;
    idx.resize(n);
    // Each stage over the poses still open, which a hit of their motion takes out of play.
    auto decide = [&](std::size_t i, Verdict v) {
        if (v == kUndecided) return;
        verdict[i] = v;
        if (v != kFree) skip.record_hit(i);
    };

    // 1) bounds
    std::size_t open = 0;
    for (std::size_t i = 0; i < n; ++i) {
        verdict[i] = kUndecided;
        decide(i, inside_bounds(poses[3 * i], poses[3 * i + 1], cs[i], sn[i]) ? kUndecided
                                                                               : kOutside);
        idx[open++] = i;
    }
    open = skip.survivors(idx.data(), open);
    if (looked.one) {
        std::fill_n(looked.one, n, std::numeric_limits<double>::quiet_NaN());
        std::fill_n(looked.circles, n, std::numeric_limits<double>::quiet_NaN());
    }

    // 2.1) one circle
    for (std::size_t j = 0; j < open; ++j) {
        const std::size_t i = idx[j];
        decide(i, centre_circle(poses[3 * i], poses[3 * i + 1], cs[i], sn[i],
                                looked.one ? looked.one + i : nullptr));
    }
    open = skip.survivors(idx.data(), open);

    // 2.2) k circles, each pose's bounds kept for 2.3
    const std::size_t num_circles = fp_.circle_offsets.size();
    std::vector<double>& centre_lower = buffers.centre_lower;
    centre_lower.resize(open * num_circles);
    for (std::size_t j = 0; j < open; ++j) {
        const std::size_t i = idx[j];
        decide(i, axis_circles(poses[3 * i], poses[3 * i + 1], cs[i], sn[i],
                               &centre_lower[j * num_circles],
                               looked.circles ? looked.circles + i : nullptr));
    }
    // 2.3 reads the bounds of the poses still open (each went through the whole circle loop),
    // compacted along with them.
    open = skip.survivors(idx.data(), open, centre_lower.data(), num_circles);

    // 2.3) the outline points, a pass at a time
    for (const OutlinePass& pass : outline_) {
        if (open == 0) break;
        for (std::size_t j = 0; j < open; ++j) {
            const std::size_t i = idx[j];
            if (outline_hit(pass, poses[3 * i], poses[3 * i + 1], cs[i], sn[i],
                            &centre_lower[j * num_circles])) {
                decide(i, kHit);
            }
        }
        open = skip.survivors(idx.data(), open, centre_lower.data(), num_circles);
    }
    // what is still open stays kUndecided
}

PARKZERO_HOT_CLONES bool World::pose_collides(double x, double y, double c, double s,
                                              double* lower, Counts& counts, double* one,
                                              double* least) const {
    if (!inside_bounds(x, y, c, s)) {
        ++counts.outside;
        return true;
    }
    Verdict v = centre_circle(x, y, c, s, one);
    if (v == kUndecided) v = axis_circles(x, y, c, s, lower, least);
    if (v == kUndecided) {
        for (const OutlinePass& pass : outline_) {
            if (outline_hit(pass, x, y, c, s, lower)) {
                v = kHit;
                break;
            }
        }
    }
    switch (v) {
        case kFree: ++counts.free; return false;
        case kHit: ++counts.hit; return true;
        default: ++counts.exact; return meets_obstacle(x, y, c, s);
    }
}

inline bool World::collides_at(const double* poses, std::size_t p, double c, double s,
                               double* lower, Counts& counts, Lookups looked) const {
    double *one = nullptr, *least = nullptr;
    if (looked.one) {
        one = looked.one + p;
        least = looked.circles + p;
        *one = *least = std::numeric_limits<double>::quiet_NaN();
    }
    return pose_collides(poses[3 * p], poses[3 * p + 1], c, s, lower, counts, one, least);
}

World::World(distance_field::Field field, Bounds bounds, Footprint footprint, double tol,
             std::vector<Polygon> obstacles)
    : field_(std::move(field)), bounds_(bounds), fp_(std::move(footprint)), tol_(tol),
      obstacles_(std::move(obstacles), fp_.bounding_radius) {
    if (field_.nx < 1 || field_.ny < 1 ||
        field_.values.size() != static_cast<std::size_t>(field_.nx * field_.ny)) {
        throw std::invalid_argument("the field must be a non-empty [ny, nx] grid");
    }
    if (!(std::isfinite(field_.resolution) && field_.resolution > 0.0)) {
        throw std::invalid_argument("the field's resolution must be finite and > 0");
    }
    if (fp_.circle_offsets.empty()) {
        throw std::invalid_argument("the footprint needs at least one circle");
    }
    if (fp_.corners.size() % 2 != 0 || fp_.edge_points.size() % 2 != 0) {
        throw std::invalid_argument("corners and edge points are [P, 2]");
    }
    field_.finish();
    // |p - c_q| in the body frame, where placing the footprint at a pose keeps it (a rotation
    // and a shift, up to rounding that kLipschitzPadM covers).
    const std::size_t num_circles = fp_.circle_offsets.size();
    const std::vector<double>* passes[2] = {&fp_.corners, &fp_.edge_points};
    for (std::size_t pass = 0; pass < 2; ++pass) {
        const std::vector<double>& points = *passes[pass];
        OutlinePass& out = outline_[pass];
        for (std::size_t p = 0; p < points.size() / 2; ++p) {
            OutlinePoint near{points[2 * p], points[2 * p + 1],
                              std::numeric_limits<double>::infinity(), 0, 0};
            for (std::size_t q = 0; q < num_circles; ++q) {
                const double d = std::hypot(near.x - fp_.circle_offsets[q], near.y);
                if (d < near.distance) near.circle = q, near.distance = d;
            }
            out.push_back(near);
        }
        std::stable_sort(out.begin(), out.end(), [](const OutlinePoint& a, const OutlinePoint& b) {
            return a.circle < b.circle || (a.circle == b.circle && a.distance > b.distance);
        });
        for (std::size_t p = out.size(); p-- > 0;) {
            const bool last = p + 1 == out.size() || out[p + 1].circle != out[p].circle;
            out[p].group_end = last ? p + 1 : out[p + 1].group_end;
        }
    }
}

// 1) bounds, from the footprint's axis-aligned box: the footprint and the bounds are convex, so
//    it is inside iff its corners are, i.e. iff this box is (equal up to rounding).
bool World::inside_bounds(double x, double y, double c, double s) const {
    const double ac = std::fabs(c), as = std::fabs(s);
    const double half_x = 0.5 * (fp_.length * ac + fp_.width * as);
    const double half_y = 0.5 * (fp_.length * as + fp_.width * ac);
    const double mid_x = x + fp_.centre_offset * c, mid_y = y + fp_.centre_offset * s;
    return mid_x - half_x >= bounds_.x_min && mid_x + half_x <= bounds_.x_max &&
           mid_y - half_y >= bounds_.y_min && mid_y + half_y <= bounds_.y_max;
}

bool World::meets_obstacle(double x, double y, double c, double s) const {
    const Rectangle r{x + fp_.centre_offset * c, y + fp_.centre_offset * s, c, s,
                      0.5 * fp_.length, 0.5 * fp_.width};
    const double ac = std::fabs(c), as = std::fabs(s);
    const double half_x = 0.5 * (fp_.length * ac + fp_.width * as) + kCullPadM;
    const double half_y = 0.5 * (fp_.length * as + fp_.width * ac) + kCullPadM;
    // A centre whose field bound is above tol lies outside every obstacle by more than the
    // crossing test's rounding: the rectangle can be inside none (the field is built from these
    // polygons), and the containment tests go.
    double squared;
    const double value = field_.nearest_node(r.cx, r.cy, squared);
    const bool centre_outside = value > tol_ && value - field_.gap_of(squared) > tol_;
    return obstacles_.meet(r, {r.cx - half_x, r.cx + half_x, r.cy - half_y, r.cy + half_y},
                           centre_outside);
}

Counts World::prefilter(const double* poses, std::size_t n, std::size_t per_motion, bool prefix,
                        std::int8_t* verdict) const {
    std::vector<double> cs(n), sn(n);
    return prefilter(poses, n, per_motion, prefix, verdict, cs.data(), sn.data());
}

Counts World::prefilter(const double* poses, std::size_t n, std::size_t per_motion, bool prefix,
                        std::int8_t* verdict, double* cs, double* sn) const {
    if (per_motion > 0 && n % per_motion != 0) {
        throw std::invalid_argument("per_motion must divide the number of poses");
    }
    for (std::size_t i = 0; i < n; ++i) {
        const double yaw = poses[3 * i + 2];  // one yaw for both: one sincos
        cs[i] = std::cos(yaw);
        sn[i] = std::sin(yaw);
    }
    stages(poses, n, cs, sn, per_motion, prefix, verdict);
    return count(verdict, n);
}

Counts World::collides(const double* poses, std::size_t n, bool* out) const {
    std::vector<double> cs(n), sn(n);
    return collides(poses, n, out, cs.data(), sn.data());
}

PARKZERO_HOT_CLONES Counts World::collides(const double* poses, std::size_t n, bool* out,
                                           double* cs, double* sn, Lookups looked) const {
    std::vector<double>& lower = scratch().centre_lower;
    lower.resize(fp_.circle_offsets.size());
    Counts counts;
    for (std::size_t i = 0; i < n; ++i) {
        const double yaw = poses[3 * i + 2];  // one yaw for both: one sincos
        cs[i] = std::cos(yaw);
        sn[i] = std::sin(yaw);
        out[i] = collides_at(poses, i, cs[i], sn[i], lower.data(), counts, looked);
    }
    return counts;
}

Counts World::first_hits(const double* poses, std::size_t m, std::size_t k, bool prefix,
                         std::int64_t* first) const {
    const Trig t(poses, m * k);
    return first_hits(poses, t.c.data(), t.s.data(), m, k, prefix, first);
}

Counts World::free_prefixes(const double* poses, std::size_t m, std::size_t k,
                            std::int64_t* first, double* cs, double* sn, Lookups looked) const {
    return prefixes(poses, m, k, first, nullptr, nullptr, cs, sn, looked);
}

Counts World::free_prefixes(double* poses, const PoseMaker& maker, std::size_t m, std::size_t k,
                            std::int64_t* first, double* cs, double* sn, Lookups looked) const {
    return prefixes(poses, m, k, first, nullptr, nullptr, cs, sn, looked, maker, poses);
}

PARKZERO_HOT_CLONES Counts World::prefixes(const double* poses, std::size_t m, std::size_t k,
                                           std::int64_t* first, const double* cs_in,
                                           const double* sn_in, double* cs_out, double* sn_out,
                                           Lookups looked, const PoseMaker& maker,
                                           double* made) const {
    std::vector<double>& lower = scratch().centre_lower;
    lower.resize(fp_.circle_offsets.size());
    Counts counts;
    for (std::size_t j = 0; j < m; ++j) {
        std::size_t hit = k;
        for (std::size_t i = 0; i < k; ++i) {
            const std::size_t p = j * k + i;
            if (maker.make) maker.make(maker.context, p, made + 3 * p);
            double c, s;
            if (cs_in) {
                c = cs_in[p];
                s = sn_in[p];
            } else {
                const double yaw = poses[3 * p + 2];  // one yaw for both: one sincos
                c = cs_out[p] = std::cos(yaw);
                s = sn_out[p] = std::sin(yaw);
            }
            if (collides_at(poses, p, c, s, lower.data(), counts, looked)) {
                hit = i;
                break;
            }
        }
        // the poses after the first hit are never looked at
        if (hit < k) counts.skipped += static_cast<std::int64_t>(k - hit - 1);
        first[j] = static_cast<std::int64_t>(hit);
    }
    return counts;
}

Counts World::first_hits(const double* poses, const double* cs, const double* sn, std::size_t m,
                         std::size_t k, bool prefix, std::int64_t* first, Lookups looked) const {
    if (k == 0) {
        for (std::size_t j = 0; j < m; ++j) first[j] = 0;
        return {};
    }
    // The first hit: each pose in driving order, through every stage, up to the first that
    // collides; a later one is never looked at.
    if (prefix) return prefixes(poses, m, k, first, cs, sn, nullptr, nullptr, looked);
    // Some hit: every pose through each stage in turn, the cheap stages first, so that a hit a
    // cheap stage finds spares the motion's other poses the dearer ones.
    const std::size_t n = m * k;
    std::vector<std::int8_t>& verdict = scratch().verdict;
    verdict.resize(n);
    stages(poses, n, cs, sn, k, prefix, verdict.data(), looked);
    Counts counts = count(verdict.data(), n);
    for (std::size_t j = 0; j < m; ++j) {
        const std::int8_t* v = verdict.data() + j * k;
        std::size_t known = k;  // the first pose stages 1-2 found outside or hitting
        for (std::size_t i = 0; i < k; ++i) {
            if (v[i] == kOutside || v[i] == kHit) {
                known = i;
                break;
            }
        }
        // 3) the open poses, all before the first known hit (later ones were skipped; without
        // prefix a motion with an open pose has no known hit), in order, up to the first hit.
        std::size_t hit = known;
        std::int64_t open = 0, tested = 0;
        for (std::size_t i = 0; i < known; ++i) {
            if (v[i] != kUndecided) continue;
            ++open;
            if (hit != known) continue;  // found: the rest are never tested
            ++tested;
            const std::size_t p = j * k + i;
            if (meets_obstacle(poses[3 * p], poses[3 * p + 1], cs[p], sn[p])) hit = i;
        }
        counts.exact += tested;
        counts.skipped += open - tested;
        first[j] = static_cast<std::int64_t>(hit);
    }
    return counts;
}

void World::collides_exact(const double* poses, std::size_t n, bool* out) const {
    const Trig t(poses, n);
    for (std::size_t i = 0; i < n; ++i) {
        const double x = poses[3 * i], y = poses[3 * i + 1];
        out[i] = !inside_bounds(x, y, t.c[i], t.s[i]) || meets_obstacle(x, y, t.c[i], t.s[i]);
    }
}

void World::clearance_lower_bound(const double* poses, std::size_t n, double slack, double* out,
                                  double enough) const {
    const Trig t(poses, n);
    clearance_lower_bound(poses, t.c.data(), t.s.data(), n, slack, out, enough);
}

PARKZERO_HOT_CLONES void World::clearance_lower_bound(const double* poses, const double* cs,
                                                      const double* sn, std::size_t n,
                                                      double slack, double* out,
                                                      double enough, const double* known_one,
                                                      const double* known_circles) const {
    for (std::size_t i = 0; i < n; ++i) {
        const double x = poses[3 * i], y = poses[3 * i + 1], c = cs[i], s = sn[i];
        double value, gap;
        // the one circle about the footprint centre holding the whole footprint
        double centre = known_one ? known_one[i] : std::numeric_limits<double>::quiet_NaN();
        if (std::isnan(centre)) {
            field_.nearest(x + fp_.centre_offset * c, y + fp_.centre_offset * s, value, gap);
            centre = value - gap;
        }
        const double one = centre - fp_.bounding_radius;
        // max(circles, one) - slack >= one - slack (rounding is monotonic): enough already
        if (one - slack >= enough) {
            out[i] = one - slack;
            continue;
        }
        // every footprint point lies in one of the k circles: min over them of f(g) - |c - g|
        double lower = known_circles ? known_circles[i] : std::numeric_limits<double>::quiet_NaN();
        if (std::isnan(lower)) {
            lower = std::numeric_limits<double>::infinity();
            for (const double off : fp_.circle_offsets) {
                field_.nearest(x + c * off, y + s * off, value, gap);
                const double b = value - gap;
                if (b < lower) lower = b;
            }
        }
        double bound = lower - fp_.circle_radius;
        if (one > bound) bound = one;
        bound = bound - slack;
        out[i] = bound > 0.0 ? bound : 0.0;
    }
}

}  // namespace parkzero::core::collision
