#include "analytic_expansion.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "dubins.hpp"
#include "reeds_shepp.hpp"
#include "sampling.hpp"

namespace parkzero::core::analytic {
namespace {

constexpr std::size_t kCoarseStride = 5;  // the coarse pass checks every this-many-th pose
constexpr std::size_t kFirstRound = 32;  // the coarse check's first round: every 32nd coarse pose
constexpr double kSteerChangeEps = 1e-3;  // costs.STEER_CHANGE_EPS_RAD

double steer_of(const Connector& c, char kind) {
    return kind == 'L' ? c.max_steer_rad : kind == 'R' ? -c.max_steer_rad : 0.0;
}

// Whether one motion of n poses [n, 3] collides: first is its first known hit, or n.
void accumulate_hits(const collision::World& world, const double* poses, std::size_t n,
                     std::int64_t& first, collision::Counts& counts) {
    expansion::accumulate(counts, world.first_hits(poses, 1, n, false, &first));
}

// A coarse check's buffers, reused from word to word: a round's poses, their verdicts and trig,
// and the poses stages 1-2 leave open [.., 3].
struct CoarseScratch {
    std::vector<double> round, cs, sn, open;
    std::vector<std::int8_t> verdict;
};

// Whether a coarse pose of a word collides, as first_hits over all of them says (stages 1-2 at
// every pose, then the exact test of the poses they leave open, up to a hit), the poses sampled
// and put through stages 1-2 in rounds, spread out first: coarse poses 0, 32, 64, ..., then 16,
// 48, ..., then the odd multiples of 8, and so on halving, the odd ones last. A shot that collides
// mostly does so along a metre or more, which the early rounds seldom miss, so the later rounds'
// poses are never computed (of kFirstRound 8, 16 and 32, 32 costs an MCTS iteration the fewest
// instructions). The open poses (few) wait for the exact test until stages 1-2 have cleared every
// pose, as in first_hits. Each pose's verdict is its own, so the answer is first_hits'.
bool coarse_hit(const collision::World& world, const sampling::Rows& rows,
                collision::Counts& counts, CoarseScratch& b) {
    const std::size_t num_coarse = (rows.size() + kCoarseStride - 1) / kCoarseStride;
    b.open.clear();
    bool hit = false;
    for (std::size_t step = kFirstRound; !hit; step /= 2) {
        // the first round every step-th coarse pose, each later one those halfway between
        const std::size_t from = step == kFirstRound ? 0 : step;
        const std::size_t by = step == kFirstRound ? step : 2 * step;
        const std::size_t n = from < num_coarse ? (num_coarse - from + by - 1) / by : 0;
        b.round.resize(3 * n);
        for (std::size_t j = 0; j < n; ++j) {
            rows.at((from + j * by) * kCoarseStride, &b.round[3 * j]);
        }
        if (n > 0) {
            b.verdict.resize(n);
            b.cs.resize(n);
            b.sn.resize(n);
            expansion::accumulate(counts, world.prefilter(b.round.data(), n, n, false,
                                                          b.verdict.data(), b.cs.data(),
                                                          b.sn.data()));
            for (std::size_t i = 0; i < n && !hit; ++i) {
                hit = b.verdict[i] == collision::kOutside || b.verdict[i] == collision::kHit;
                if (b.verdict[i] == collision::kUndecided) {
                    b.open.insert(b.open.end(), &b.round[3 * i], &b.round[3 * i + 3]);
                }
            }
        }
        if (step == 1) break;
    }
    // the open poses never tested exactly count as skipped, as first_hits counts them
    const std::size_t num_open = b.open.size() / 3;
    std::size_t tested = 0;
    while (!hit && tested < num_open) {
        world.collides_exact(&b.open[3 * tested++], 1, &hit);
    }
    counts.exact += static_cast<std::int64_t>(tested);
    counts.skipped += static_cast<std::int64_t>(num_open - tested);
    return hit;
}

// connect's buffers, one set per thread, reused from shot to shot (a shot's handful of vectors
// would otherwise be allocated and freed every time, several times per MCTS iteration).
struct ShotScratch {
    std::vector<Word> words;
    std::vector<double> ranked_cost, poses, curvature, clear, rate;
    std::vector<std::size_t> order;
    std::vector<std::int8_t> gears;
    CoarseScratch coarse;
};

[[gnu::noinline]] ShotScratch& shot_scratch() {
    thread_local ShotScratch buffers;
    return buffers;
}

}  // namespace

double base_cost(const Connector& c, const Word& word, int node_action) {
    const Weights& w = c.weights;
    double eff = 0.0;
    // Junction included: at most one state before and one after the word's segments.
    int gears[Word::kMaxSegments + 2];
    double steers[Word::kMaxSegments + 2];
    std::size_t ng = 0, ns = 0;
    const bool node = node_action != kRootAction;
    if (c.forward) {
        // node (its arriving motion) -> word -> goal
        gears[ng++] = node ? c.drive_gear[node_action] : 0;
        steers[ns++] = node ? c.steer_rad[node_action] : 0.0;
    } else {
        // start (straight wheels) -> word -> node -> the motion the car drives out of it
        steers[ns++] = 0.0;
    }
    const std::size_t first_gear = ng;
    for (std::size_t i = 0; i < word.size; ++i) {
        const double ln = word.lengths_m[i];
        if (ln > sampling::kGearEpsM) {
            eff += w.forward_per_m * ln;
            gears[ng++] = 1;
        } else if (ln < -sampling::kGearEpsM) {
            eff += w.reverse_per_m * -ln;
            gears[ng++] = -1;
        } else {
            continue;  // formula noise: no segment
        }
        steers[ns++] = steer_of(c, word.kinds[i]);
    }
    if (ng == first_gear) return std::numeric_limits<double>::infinity();
    if (!c.forward && node) {
        gears[ng++] = c.drive_gear[node_action];
        steers[ns++] = c.steer_rad[node_action];
    }
    int changes = 0;
    for (std::size_t i = 1; i < ng; ++i) {
        if (gears[i - 1] && gears[i] && gears[i - 1] != gears[i]) ++changes;
    }
    double steer = 0.0;
    for (std::size_t i = 1; i < ns; ++i) {
        if (std::fabs(steers[i] - steers[i - 1]) > kSteerChangeEps) {
            steer += std::fabs(steers[i] - steers[i - 1]);
        }
    }
    return eff + w.gear_change * changes + w.steer_change_per_rad * steer;
}

bool connect(const collision::World& world, const Connector& c, const Pose& pose,
             int node_action, const Pose& target, double budget, Shot& out,
             collision::Counts& counts) {
    // A word is at least as long as the straight line: from farther than max_length_m none
    // qualifies, and enumerating them is skipped.
    if (!(std::hypot(pose.x - target.x, pose.y - target.y) <= c.max_length_m + 1e-6)) {
        return false;
    }
    const Pose& start = c.forward ? pose : target;
    const Pose& goal = c.forward ? target : pose;
    // all_words less the words too long for a shot: those dropped before the sort by length
    // (most of them; a stable sort keeps the rest in the order it gives them among all).
    ShotScratch& scratch = shot_scratch();
    std::vector<Word>& words = scratch.words;
    if (c.dubins) {
        dubins::enumerate_words(start, goal, c.radius_m, words);
    } else {
        reeds_shepp::enumerate_words(start, goal, c.radius_m, words);
    }
    words.erase(std::remove_if(words.begin(), words.end(),
                               [&](const Word& w) { return !(w.length_m <= c.max_length_m); }),
                words.end());
    sort_by_length(words);
    // Ranked by cost without safety (ties: enumeration order), the best few under the budget.
    std::vector<double>& ranked_cost = scratch.ranked_cost;
    ranked_cost.resize(words.size());
    for (std::size_t i = 0; i < words.size(); ++i) {
        ranked_cost[i] = base_cost(c, words[i], node_action);
    }
    std::vector<std::size_t>& order = scratch.order;
    order.resize(words.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    // A stable sort's first max_words, without ordering the rest (or the buffer a stable sort
    // allocates): ranked by cost, equal costs in the order the words come, a total order, so
    // the partial sort's first max_words are the stable sort's.
    const std::size_t kept = std::min(order.size(), c.max_words);
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(kept),
                      order.end(), [&](std::size_t a, std::size_t b) {
                          return ranked_cost[a] < ranked_cost[b] ||
                                 (!(ranked_cost[b] < ranked_cost[a]) && a < b);
                      });
    order.resize(kept);
    // In rank order, each word sampled and checked only when it can still win: its cost is its
    // base plus a safety term >= 0, so a word whose base is no less than the best free word's
    // full cost cannot beat it (ties go to the better-ranked word).
    bool found = false;
    sampling::Segment segs[Word::kMaxSegments];
    std::vector<double>&poses = scratch.poses, &curvature = scratch.curvature;
    std::vector<double>&clear = scratch.clear, &rate = scratch.rate;
    std::vector<std::int8_t>& gears = scratch.gears;
    for (std::size_t i : order) {
        const double base = ranked_cost[i];
        if (!(base < budget) || (found && !(base < out.cost))) continue;
        const Word& w = words[i];
        for (std::size_t s = 0; s < w.size; ++s) segs[s] = {w.kinds[s], w.lengths_m[s]};
        const sampling::Rows rows(start, segs, w.size, c.radius_m, c.spacing_m);
        const std::size_t n = rows.size();
        // Coarse first, then every pose: a word stops being looked at once one of its poses hits.
        // The coarse poses are sampled alone (the same rows of the full sampling, to the bit):
        // the full sampling is for the few words they leave free.
        if (coarse_hit(world, rows, counts, scratch.coarse)) continue;
        std::int64_t first = 0;
        poses.resize(3 * n);
        gears.resize(n);
        curvature.resize(n);
        sampling::sample(start, segs, w.size, c.radius_m, c.spacing_m, poses.data(), gears.data(),
                         curvature.data());
        accumulate_hits(world, poses.data(), n, first, counts);
        if (first < static_cast<std::int64_t>(n)) continue;
        // Safety: each pose after the start charges the step arriving at it; from the goal the
        // last pose is the node, which the tree already charged. A clearance at or above the
        // safety threshold rates 0 whatever its value, so the bound may stop once it proves that.
        clear.assign(n - 1, 0.0);
        world.clearance_lower_bound(&poses[3], n - 1, c.slack_m, clear.data(),
                                    c.weights.safety.threshold_m);
        const std::size_t charged = c.forward ? n - 1 : (n >= 2 ? n - 2 : 0);
        rate.assign(charged, 0.0);
        for (std::size_t q = 0; q < charged; ++q) {
            const double* p0 = &poses[3 * q];
            const double step = std::hypot(p0[3] - p0[0], p0[4] - p0[1]);
            rate[q] = expansion::safety_rate(clear[q], c.weights.safety) * step;
        }
        const double cost = base + expansion::numpy_sum(rate.data(), charged);
        if (found && !(cost < out.cost)) continue;
        found = true;
        out.cost = cost;
        out.path.resize(4 * n);
        for (std::size_t q = 0; q < n; ++q) {
            std::copy(&poses[3 * q], &poses[3 * q + 3], &out.path[4 * q]);
            out.path[4 * q + 3] = static_cast<double>(gears[q]);
        }
    }
    return found;
}

}  // namespace parkzero::core::analytic
