#include "expansion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "angles.hpp"

namespace parkzero::core::expansion {
namespace {

constexpr double kEps = 1e-9;                // motions._EPS
constexpr double kStraightCurvature = 1e-9;  // vehicle.kinematics._STRAIGHT_CURVATURE
constexpr std::size_t kPairwiseBlock = 128;  // numpy's PW_BLOCKSIZE

}  // namespace

double numpy_sum(const double* a, std::size_t n) {
    if (n < 8) {
        double res = 0.0;
        for (std::size_t i = 0; i < n; ++i) res += a[i];
        return res;
    }
    if (n <= kPairwiseBlock) {
        double r[8];
        for (std::size_t j = 0; j < 8; ++j) r[j] = a[j];
        std::size_t i = 8;
        for (; i < n - (n % 8); i += 8) {
            for (std::size_t j = 0; j < 8; ++j) r[j] += a[i + j];
        }
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) res += a[i];
        return res;
    }
    std::size_t n2 = n / 2;
    n2 -= n2 % 8;
    return numpy_sum(a, n2) + numpy_sum(a + n2, n - n2);
}

Arc arc(double kappa, double d) {
    const double dyaw = d * kappa;
    const double half = 0.5 * dyaw;
    return {dyaw, half, std::fabs(kappa) < kStraightCurvature ? d : 2.0 * std::sin(half) / kappa};
}

void advance(const double* pose, const Arc& step, double* out) {
    const double yaw_new = pose[2] + step.dyaw;
    const double mid = pose[2] + step.half;
    out[0] = pose[0] + step.chord * std::cos(mid);
    out[1] = pose[1] + step.chord * std::sin(mid);
    out[2] = wrap_angle(yaw_new);
}

void advance(const double* pose, double kappa, double d, double* out) {
    advance(pose, arc(kappa, d), out);
}

void move_samples(const double* local, std::size_t n, const double* pose, double* out) {
    const double c = std::cos(pose[2]), s = std::sin(pose[2]);
    for (std::size_t i = 0; i < n; ++i) {
        const double* l = local + 3 * i;
        out[3 * i] = pose[0] + c * l[0] - s * l[1];
        out[3 * i + 1] = pose[1] + s * l[0] + c * l[1];
        out[3 * i + 2] = wrap_angle(pose[2] + l[2]);
    }
}

void accumulate(collision::Counts& total, const collision::Counts& c) {
    total.free += c.free;
    total.outside += c.outside;
    total.hit += c.hit;
    total.exact += c.exact;
    total.skipped += c.skipped;
}

namespace {

// Per-thread buffers of one expansion, reused by the next (an expansion is a few hundred poses,
// and a search makes thousands).
struct Scratch {
    std::vector<std::size_t> open;
    std::vector<double> stretch, stretch_cs, stretch_sn;  // first_hits_in_steps' stretch
    std::vector<double> stretch_one, stretch_circles;     // and its lookups
    std::vector<std::int64_t> hit, whole;
    std::vector<double> cs, sn, one, circles;  // [a, k], expand's
    // child_costs' weighed poses, their trig and lookups
    std::vector<double> poses, pose_cs, pose_sn, pose_one, pose_circles;
    std::vector<double> clear, rate;
    // expand's cut motions: their indices, bisection bounds, probes (poses, trig, lookups) and
    // each one's last free probe [cut, 7]: pose, cos, sin and the two lookups
    std::vector<std::size_t> cut, cut_of;
    std::vector<double> driven, lo, hi, probe, probe_cs, probe_sn, probe_one, probe_circles;
    std::vector<double> last_free;
};
// Not inlined, as collision.cpp's: one thread-local address lookup per call.
[[gnu::noinline]] Scratch& scratch() {
    thread_local Scratch buffers;
    return buffers;
}

// World::first_hits over motions [a, k, 3]. With prefix (the first colliding pose) each motion's
// poses are looked at in driving order up to it (World::free_prefixes); without (whether one
// collides: some hit, or k), a few leading poses first and then ever longer stretches of the
// motions still open, each stretch stage by stage: most motions from a node collide early, and
// their later poses are never tested. Per motion the answer is first_hits' (each pose's verdict
// is its own). The yaws' cosines and sines of every pose looked at land in cs and sn [a, k] (a
// motion's poses up to and with its first hit, or all k), and the field lookups made there in
// looked ([a, k] each), for the motions' clearance bound to reuse.
void first_hits_in_steps(const collision::World& world, const double* samples, std::size_t a,
                         std::size_t k, bool prefix, std::int64_t* first, double* cs, double* sn,
                         collision::Lookups looked, collision::Counts& counts) {
    if (prefix) {
        // the first hit: each motion's poses in driving order, up to it (World::free_prefixes)
        accumulate(counts, world.free_prefixes(samples, a, k, first, cs, sn, looked));
        return;
    }
    Scratch& buffers = scratch();
    std::vector<std::size_t>& open = buffers.open;
    open.resize(a);
    for (std::size_t i = 0; i < a; ++i) {
        open[i] = i;
        first[i] = static_cast<std::int64_t>(k);
    }
    std::vector<double>& stretch = buffers.stretch;
    std::vector<double>& stretch_cs = buffers.stretch_cs;
    std::vector<double>& stretch_sn = buffers.stretch_sn;
    std::vector<double>& stretch_one = buffers.stretch_one;
    std::vector<double>& stretch_circles = buffers.stretch_circles;
    std::vector<std::int64_t>& hit = buffers.hit;
    for (std::size_t lo = 0, len = 1; lo < k && !open.empty(); lo += len, len *= 2) {
        const std::size_t n = std::min(len, k - lo);
        stretch.resize(open.size() * n * 3);
        stretch_cs.resize(open.size() * n);
        stretch_sn.resize(open.size() * n);
        stretch_one.resize(open.size() * n);
        stretch_circles.resize(open.size() * n);
        for (std::size_t j = 0; j < open.size(); ++j) {
            const std::size_t row = open[j] * k + lo;
            const double* from = samples + row * 3;
            std::copy(from, from + n * 3, &stretch[j * n * 3]);
            for (std::size_t q = 0; q < n; ++q) {
                // one yaw for both: GCC makes the two calls one sincos
                const double yaw = from[3 * q + 2];
                cs[row + q] = stretch_cs[j * n + q] = std::cos(yaw);
                sn[row + q] = stretch_sn[j * n + q] = std::sin(yaw);
            }
        }
        hit.resize(open.size());
        accumulate(counts, world.first_hits(stretch.data(), stretch_cs.data(), stretch_sn.data(),
                                            open.size(), n, prefix, hit.data(),
                                            {stretch_one.data(), stretch_circles.data()}));
        std::size_t kept = 0;
        for (std::size_t j = 0; j < open.size(); ++j) {
            const std::size_t row = open[j] * k + lo;
            std::copy_n(&stretch_one[j * n], n, looked.one + row);
            std::copy_n(&stretch_circles[j * n], n, looked.circles + row);
            if (hit[j] < static_cast<std::int64_t>(n)) {
                first[open[j]] = static_cast<std::int64_t>(lo) + hit[j];
            } else {
                open[kept++] = open[j];
            }
        }
        open.resize(kept);
    }
}

// What a lazy expand's PoseMaker reads: sample p is arcs[p] driven from start.
struct Along {
    const double* start;
    const Arc* arcs;
};

void advance_along(const void* context, std::size_t p, double* out) {
    const Along& along = *static_cast<const Along*>(context);
    advance(along.start, along.arcs[p], out);
}

// Both expands: with arcs, samples is the buffer the samples are advanced into.
void expand_motions(const collision::World& world, const double* start, const Arc* arcs,
                    double* made, const double* samples, std::size_t a, std::size_t k,
                    const double* curvature, const double* distance, const CutRule& rule,
                    Motions& out, collision::Counts& counts) {
    out.k = k;
    out.actions.clear();
    out.driven.clear();
    out.num_poses.clear();
    out.poses.clear();
    out.cos.clear();
    out.sin.clear();
    out.one.clear();
    out.circles.clear();
    Scratch& buffers = scratch();
    std::vector<std::int64_t>& whole = buffers.whole;
    std::vector<double>& cs = buffers.cs;
    std::vector<double>& sn = buffers.sn;
    std::vector<double>& one = buffers.one;
    std::vector<double>& circles = buffers.circles;
    whole.resize(a);
    cs.resize(a * k);
    sn.resize(a * k);
    one.resize(a * k);
    circles.resize(a * k);
    if (arcs && rule.shortens) {
        const Along along{start, arcs};
        accumulate(counts, world.free_prefixes(made, {advance_along, &along}, a, k, whole.data(),
                                               cs.data(), sn.data(),
                                               {one.data(), circles.data()}));
    } else {
        // every sample may be read (the stretches of first_hits_in_steps): all made first
        for (std::size_t q = 0; arcs && q < a * k; ++q) advance(start, arcs[q], &made[3 * q]);
        first_hits_in_steps(world, samples, a, k, rule.shortens, whole.data(), cs.data(),
                            sn.data(), {one.data(), circles.data()}, counts);
    }
    // A living motion's row: its samples, their trig and lookups (filled for every pose it keeps).
    auto add_row = [&](std::size_t i) {
        out.poses.insert(out.poses.end(), samples + i * k * 3, samples + (i + 1) * k * 3);
        for (auto [to, from] : {std::pair{&out.cos, &cs}, std::pair{&out.sin, &sn},
                                std::pair{&out.one, &one}, std::pair{&out.circles, &circles}}) {
            to->insert(to->end(), from->begin() + i * k, from->begin() + (i + 1) * k);
        }
    };
    std::vector<double>& driven = buffers.driven;
    driven.resize(a);
    for (std::size_t i = 0; i < a; ++i) driven[i] = static_cast<double>(whole[i]);
    if (!rule.shortens) {
        // Whole steps only: a motion lives when no pose collides (first_hits says k).
        for (std::size_t i = 0; i < a; ++i) {
            if (whole[i] < static_cast<std::int64_t>(k)) continue;
            out.actions.push_back(static_cast<std::int64_t>(i));
            out.driven.push_back(static_cast<double>(k));
            out.num_poses.push_back(static_cast<std::int64_t>(k));
            add_row(i);
        }
        return;
    }
    // Bisect each cut motion between its last free sample and its first colliding one, every
    // cut motion's probe of one level in one query.
    std::vector<std::size_t>& cut = buffers.cut;
    std::vector<std::size_t>& cut_of = buffers.cut_of;  // motion -> its place in cut
    cut.clear();
    cut_of.assign(a, 0);
    for (std::size_t i = 0; i < a; ++i) {
        if (whole[i] < static_cast<std::int64_t>(k)) {
            cut_of[i] = cut.size();
            cut.push_back(i);
        }
    }
    const std::size_t nc = cut.size();
    const double kd = static_cast<double>(k);
    std::vector<double>&lo = buffers.lo, &hi = buffers.hi, &probe = buffers.probe;
    std::vector<double>&probe_cs = buffers.probe_cs, &probe_sn = buffers.probe_sn;
    std::vector<double>&probe_one = buffers.probe_one, &probe_circles = buffers.probe_circles;
    std::vector<double>& last_free = buffers.last_free;
    std::unique_ptr<bool[]> hit(new bool[nc + 1]);
    lo.resize(nc);
    hi.resize(nc);
    probe.resize(3 * nc);
    for (std::vector<double>* v : {&probe_cs, &probe_sn, &probe_one, &probe_circles}) {
        v->resize(nc);
    }
    last_free.resize(7 * nc);
    for (std::size_t j = 0; j < nc; ++j) {
        lo[j] = driven[cut[j]];
        hi[j] = driven[cut[j]] + 1.0;
    }
    for (int level = 0; level < rule.levels && nc > 0; ++level) {
        for (std::size_t j = 0; j < nc; ++j) {
            const double mid = 0.5 * (lo[j] + hi[j]);
            advance(start, curvature[cut[j]], distance[cut[j]] * (mid / kd), &probe[3 * j]);
        }
        accumulate(counts, world.collides(probe.data(), nc, hit.get(), probe_cs.data(),
                                          probe_sn.data(), {probe_one.data(), probe_circles.data()}));
        for (std::size_t j = 0; j < nc; ++j) {
            const double mid = 0.5 * (lo[j] + hi[j]);
            if (hit[j]) {
                hi[j] = mid;
                continue;
            }
            lo[j] = mid;
            double* keep = &last_free[7 * j];
            std::copy_n(&probe[3 * j], 3, keep);
            keep[3] = probe_cs[j];
            keep[4] = probe_sn[j];
            keep[5] = probe_one[j];
            keep[6] = probe_circles[j];
        }
    }
    for (std::size_t j = 0; j < nc; ++j) driven[cut[j]] = lo[j];
    const double piece_m = rule.step_m / kd;
    for (std::size_t i = 0; i < a; ++i) {
        const double whole_d = static_cast<double>(whole[i]);
        const bool refined = driven[i] > whole_d + kEps;
        if (!(driven[i] * piece_m >= rule.min_step_m - kEps)) continue;
        const std::int64_t num = whole[i] + (refined ? 1 : 0);
        out.actions.push_back(static_cast<std::int64_t>(i));
        out.driven.push_back(driven[i]);
        out.num_poses.push_back(num);
        const std::size_t row = out.size() - 1;
        add_row(i);
        double* p = &out.poses[row * k * 3];
        double* c = &out.cos[row * k];
        double* s = &out.sin[row * k];
        double* o = &out.one[row * k];
        double* r = &out.circles[row * k];
        if (refined) {
            // The refined end replaces the first colliding sample: the poses stay <= spacing apart.
            // It is the motion's last free probe (driven is that probe's fraction, and the same
            // advance of it gives the same pose), with that probe's trig and lookups.
            const std::size_t end = static_cast<std::size_t>(whole[i]);
            const double* keep = &last_free[7 * cut_of[i]];
            std::copy_n(keep, 3, p + 3 * end);
            c[end] = keep[3];
            s[end] = keep[4];
            o[end] = keep[5];
            r[end] = keep[6];
        }
        // Pad after the end with the end pose: later batched queries see no stray poses.
        for (std::size_t q = static_cast<std::size_t>(num); q < k; ++q) {
            std::copy(p + 3 * (num - 1), p + 3 * num, p + 3 * q);
            c[q] = c[num - 1];
            s[q] = s[num - 1];
            o[q] = o[num - 1];
            r[q] = r[num - 1];
        }
    }
}

}  // namespace

void expand(const collision::World& world, const double* start, const double* samples,
            std::size_t a, std::size_t k, const double* curvature, const double* distance,
            const CutRule& rule, Motions& out, collision::Counts& counts) {
    expand_motions(world, start, nullptr, nullptr, samples, a, k, curvature, distance, rule, out,
                   counts);
}

void expand(const collision::World& world, const double* start, const Arc* arcs, double* samples,
            std::size_t a, std::size_t k, const double* curvature, const double* distance,
            const CutRule& rule, Motions& out, collision::Counts& counts) {
    expand_motions(world, start, arcs, samples, samples, a, k, curvature, distance, rule, out,
                   counts);
}

double safety_rate(double clearance_m, const Safety& w) {
    const double shortfall = std::clamp(1.0 - clearance_m / w.threshold_m, 0.0, 1.0);
    return w.per_m * (shortfall * shortfall);
}

double driven_mean(const double* values, std::size_t k, double driven) {
    const double kd = static_cast<double>(k);
    if (driven >= kd) return numpy_sum(values, k) / kd;
    std::vector<double> weighted(k);
    for (std::size_t q = 0; q < k; ++q) {
        // 1, .., 1, the fraction, 0, ..: each pose weighted by the piece of motion it ends.
        const double weight = std::clamp(driven - static_cast<double>(q), 0.0, 1.0);
        weighted[q] = weight * values[q];
    }
    return numpy_sum(weighted.data(), k) / std::max(driven, 1e-12);
}

void child_costs(const collision::World& world, const Motions& motions, double g,
                 const double* base_row, const double* per_m, const double* length_m,
                 const Safety& safety, double slack_m, double* out, const char* wanted) {
    const std::size_t k = motions.k;
    const double kd = static_cast<double>(k);
    // The rate at every pose with a weight in driven_mean (q < driven), in one query; the
    // padding after a cut motion's end weighs nothing and stays 0.
    Scratch& buffers = scratch();
    std::vector<std::size_t> weighed(motions.size());
    std::vector<double>& poses = buffers.poses;
    std::vector<double>& cs = buffers.pose_cs;
    std::vector<double>& sn = buffers.pose_sn;
    std::vector<double>& one = buffers.pose_one;
    std::vector<double>& circles = buffers.pose_circles;
    poses.clear();
    cs.clear();
    sn.clear();
    one.clear();
    circles.clear();
    for (std::size_t i = 0; i < motions.size(); ++i) {
        weighed[i] = wanted && !wanted[i]
                         ? 0
                         : std::min(k, static_cast<std::size_t>(std::ceil(motions.driven[i])));
        const double* from = &motions.poses[i * k * 3];
        poses.insert(poses.end(), from, from + weighed[i] * 3);
        cs.insert(cs.end(), &motions.cos[i * k], &motions.cos[i * k] + weighed[i]);
        sn.insert(sn.end(), &motions.sin[i * k], &motions.sin[i * k] + weighed[i]);
        one.insert(one.end(), &motions.one[i * k], &motions.one[i * k] + weighed[i]);
        circles.insert(circles.end(), &motions.circles[i * k],
                       &motions.circles[i * k] + weighed[i]);
    }
    // A clearance at or above the safety threshold rates 0 (safety_rate): beyond that the bound
    // need not be exact.
    std::vector<double>& clear = buffers.clear;
    clear.resize(cs.size());
    world.clearance_lower_bound(poses.data(), cs.data(), sn.data(), clear.size(), slack_m,
                                clear.data(), safety.threshold_m, one.data(), circles.data());
    std::vector<double>& rate = buffers.rate;
    rate.assign(motions.size() * k, 0.0);
    for (std::size_t i = 0, c = 0; i < motions.size(); ++i) {
        for (std::size_t q = 0; q < weighed[i]; ++q) rate[i * k + q] = safety_rate(clear[c++], safety);
    }
    for (std::size_t i = 0; i < motions.size(); ++i) {
        if (wanted && !wanted[i]) {
            out[i] = std::numeric_limits<double>::infinity();
            continue;
        }
        const auto a = static_cast<std::size_t>(motions.actions[i]);
        const double frac = motions.driven[i] / kd;
        const double length_child = length_m[a] * frac;
        const double base = base_row[a] - per_m[a] * length_m[a] * (1.0 - frac);
        out[i] = g + base + driven_mean(&rate[i * k], k, motions.driven[i]) * length_child;
    }
}

}  // namespace parkzero::core::expansion
