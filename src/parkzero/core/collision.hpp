// The collision world of one scenario: staged, batched checks of the car's footprint at poses
// (x_m, y_m, yaw_rad) of the rear-axle centre, and the distance-field clearance bound.
//
// Stages, each exact or conservative, so the answer is the exact footprint-against-obstacles one:
//   1) bounds (exact): the footprint's axis-aligned box outside the bounds is a collision;
//   2) distance-field prefilter (conservative both ways, decides only with `tol` to spare):
//      2.1) one circle holding the footprint is certainly clear, or its centre certainly inside;
//      2.2) k circles covering the footprint are all certainly clear, or a centre certainly inside;
//      2.3) a corner, then a point along an edge, is certainly inside an obstacle (looked up
//           only where 2.2's circle bounds leave that possible: the same verdict);
//   3) the exact test (collision_polygon.hpp) against the obstacle edges whose box meets the
//      footprint's (a coarse grid of the boxes finds them), and, unless the field puts the
//      footprint's centre outside every obstacle, the containment test, for the poses neither
//      stage decided.
// Stages 1-2 and the clearance bound are tests/collision/oracles.py's numpy reference operation
// for operation (no contraction: setup.py), so their verdicts and bounds equal it bit for bit.
// The yaws' cosines and sines are libm's (std::cos, std::sin), as numpy's are where it calls libm.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "collision_polygon.hpp"
#include "distance_field.hpp"

namespace parkzero::core::collision {

// Verdicts of stages 1-3: certainly free, outside the bounds, certainly colliding (stage 2),
// left open by stages 1-2, or not looked at because an earlier-known pose of its motion collides.
enum Verdict : std::int8_t { kFree = 0, kOutside = 1, kHit = 2, kUndecided = 3, kSkipped = 4 };

// Poses per outcome of one query: decided free, outside, hit by stages 1-2; exact tests run
// (stage 3); skipped (poses of a motion already known to collide, never tested exactly).
struct Counts {
    std::int64_t free = 0, outside = 0, hit = 0, exact = 0, skipped = 0;
};

// The footprint, in the rear-axle frame, and what the prefilter derives from it.
struct Footprint {
    double length, width;    // the (margin-grown) rectangle
    double centre_offset;    // rear axle -> rectangle centre, along the heading
    double bounding_radius;  // the one circle about the centre holding the rectangle
    double circle_radius;    // the k circles along the axis, centred at circle_offsets
    std::vector<double> circle_offsets;  // [k], k >= 1
    std::vector<double> corners;         // [4, 2]
    std::vector<double> edge_points;     // [P, 2], points along the edges, corners excluded
};

struct Bounds {
    double x_min, x_max, y_min, y_max;
};

// What stages 2.1 and 2.2 read of the field at a pose, for the clearance bound to reuse instead
// of reading it again (the same lookups, so the same bound, bit for bit): the field's lower bound
// value - gap at the footprint centre (one) and the least of it over the k circle centres
// (circles), each [n], NaN where the stage did not look (the bound then looks itself).
struct Lookups {
    double* one = nullptr;
    double* circles = nullptr;
};

// Makes pose p of a query's poses [.., 3] at out: a caller whose poses cost work to compute
// hands this instead, and a pose no check reaches is never made.
struct PoseMaker {
    void (*make)(const void* context, std::size_t p, double* out) = nullptr;
    const void* context = nullptr;
};

class World {
public:
    World(distance_field::Field field, Bounds bounds, Footprint footprint, double tol,
          std::vector<Polygon> obstacles);

    // Stages 1-2 for poses [n, 3] into verdict [n]. per_motion K > 0: the poses are n / K
    // motions of K consecutive poses in driving order, and a pose whose motion already has an
    // outside or hitting pose is dropped from the later stages (kSkipped); with prefix, only the
    // poses after the motion's first known one. K = 0: independent poses. Returns the counts.
    Counts prefilter(const double* poses, std::size_t n, std::size_t per_motion, bool prefix,
                     std::int8_t* verdict) const;
    // The same, the yaws' cosines and sines computed into cs and sn [n] (a caller that queries
    // often keeps them, instead of an allocation per query).
    Counts prefilter(const double* poses, std::size_t n, std::size_t per_motion, bool prefix,
                     std::int8_t* verdict, double* cs, double* sn) const;

    // Does the footprint at each pose [n, 3] leave the bounds or meet an obstacle (stages 1-3).
    Counts collides(const double* poses, std::size_t n, bool* out) const;
    // The same, the yaws' cosines and sines computed into cs and sn [n], and with `looked` (arrays
    // [n]) what stages 2.1-2.2 read at each pose.
    Counts collides(const double* poses, std::size_t n, bool* out, double* cs, double* sn,
                    Lookups looked = {}) const;

    // For motions [m, k, 3]: per motion, with prefix, the index of its first colliding pose (k:
    // none); without, the index of some colliding pose, or k (whether it collides, found with the
    // fewest tests). With prefix each pose goes through stages 1-3 in turn, in driving order,
    // up to the first hit (none after it is looked at); without, the poses go through each stage
    // together, and stage 3 runs, in driving order, only for a motion's open poses before its
    // first known hit, and stops at its first hit.
    Counts first_hits(const double* poses, std::size_t m, std::size_t k, bool prefix,
                      std::int64_t* first) const;
    // The same with the yaws' cosines cs [m * k] and sines sn [m * k] given (std::cos and
    // std::sin of the poses' yaws, which a caller that already has them need not recompute).
    // With `looked` (arrays [m * k]), also what stages 2.1-2.2 read at each pose.
    Counts first_hits(const double* poses, const double* cs, const double* sn, std::size_t m,
                      std::size_t k, bool prefix, std::int64_t* first,
                      Lookups looked = {}) const;

    // first_hits with prefix, the yaws' trig not known yet: its cosines and sines land in cs and
    // sn [m * k] for the poses looked at (each motion's up to and with its first hit; the rest
    // are left as they were), and with `looked` the lookups there.
    Counts free_prefixes(const double* poses, std::size_t m, std::size_t k, std::int64_t* first,
                         double* cs, double* sn, Lookups looked = {}) const;
    // The same with each pose made by maker into poses [m * k, 3] just before it is looked at:
    // the poses after a motion's first hit are never made (they keep what they held).
    Counts free_prefixes(double* poses, const PoseMaker& maker, std::size_t m, std::size_t k,
                         std::int64_t* first, double* cs, double* sn, Lookups looked = {}) const;

    // Stage 1 and stage 3 alone, for every pose [n, 3]: the exact answer without the prefilter
    // (what the tests set against fcl).
    void collides_exact(const double* poses, std::size_t n, bool* out) const;

    // A lower bound (m, >= 0) of the footprint's distance to the obstacles and bound walls: the
    // better of the k circles' and the one circle's field bound, less `slack`. `enough` as below.
    void clearance_lower_bound(const double* poses, std::size_t n, double slack, double* out,
                               double enough = std::numeric_limits<double>::infinity()) const;
    // The same with the yaws' cosines cs [n] and sines sn [n] given, as first_hits takes them.
    // A pose whose one-circle bound (less slack) already reaches `enough` (> 0) gets that
    // instead: the k circles could only raise it, and a caller that passes `enough` only needs
    // to know that the bound reaches it (the safety rate is 0 from its threshold on), so their
    // lookups go. known_one and known_circles (arrays [n], as first_hits fills a Lookups)
    // hold lookups already made.
    void clearance_lower_bound(const double* poses, const double* cs, const double* sn,
                               std::size_t n, double slack, double* out,
                               double enough = std::numeric_limits<double>::infinity(),
                               const double* known_one = nullptr,
                               const double* known_circles = nullptr) const;

    const distance_field::Field& field() const { return field_; }

private:
    // Stages 1-2 on the yaws' cosines cs [n] and sines sn [n]; verdict [n] ends kFree, kOutside,
    // kHit, kSkipped or kUndecided (the poses left open).
    // With `looked`, what 2.1 and 2.2 read (NaN where they did not).
    void stages(const double* poses, std::size_t n, const double* cs, const double* sn,
                std::size_t per_motion, bool prefix, std::int8_t* verdict,
                Lookups looked = {}) const;
    // Stages 2.1, 2.2 and 2.3 (one pass) for one pose (collision.cpp says what each decides).
    Verdict centre_circle(double x, double y, double c, double s, double* one) const;
    Verdict axis_circles(double x, double y, double c, double s, double* lower,
                         double* least) const;
    struct OutlinePoint;
    using OutlinePass = std::vector<OutlinePoint>;
    bool outline_hit(const OutlinePass& pass, double x, double y, double c, double s,
                     const double* lower) const;
    // Stages 1-3 for one pose, in turn, to its answer, tallied in counts (lower: [k] room for
    // 2.2's bounds; one, least: as Lookups', where given).
    bool pose_collides(double x, double y, double c, double s, double* lower, Counts& counts,
                       double* one = nullptr, double* least = nullptr) const;
    // pose_collides for pose p of poses [.., 3], its lookups (NaN where none) at looked's [p].
    bool collides_at(const double* poses, std::size_t p, double c, double s, double* lower,
                     Counts& counts, Lookups looked) const;
    // Per motion [m, k, 3], its first colliding pose (k: none), the poses in driving order up to
    // it: the yaws' trig read from cs_in and sn_in, or (cs_in null) computed into cs_out, sn_out;
    // with maker.make, each pose made into made (the poses' array) first.
    Counts prefixes(const double* poses, std::size_t m, std::size_t k, std::int64_t* first,
                    const double* cs_in, const double* sn_in, double* cs_out, double* sn_out,
                    Lookups looked, const PoseMaker& maker = {}, double* made = nullptr) const;
    // Stage 1 for one pose: is its footprint's axis-aligned box inside the bounds.
    bool inside_bounds(double x, double y, double c, double s) const;
    // Stage 3 for one pose inside the bounds: does the footprint meet an obstacle.
    bool meets_obstacle(double x, double y, double c, double s) const;

    distance_field::Field field_;
    Bounds bounds_;
    Footprint fp_;
    double tol_;
    Obstacles obstacles_;
    // 2.3's two passes (the corners, then the edge points): each pass's points grouped by their
    // nearest circle centre, each group farthest from it first; a point holds that distance and
    // where its group ends.
    struct OutlinePoint {
        double x, y, distance;
        std::size_t circle, group_end;
    };
    std::array<OutlinePass, 2> outline_;
};

}  // namespace parkzero::core::collision
