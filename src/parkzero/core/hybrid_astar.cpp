#include "hybrid_astar.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

#include "reeds_shepp.hpp"

namespace parkzero::core::hybrid_astar {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kGoalEntry = -1;  // an open-list entry that is a complete path

struct Entry {
    double f;
    std::int64_t seq, node;
    // std::priority_queue pops its largest: the smallest (f, seq) first, as heapq.
    bool operator<(const Entry& o) const { return f > o.f || (f == o.f && seq > o.seq); }
};

struct Tree {
    std::vector<double> pose, g, h_m, driven;
    std::vector<std::int64_t> parent, action, key;
    std::vector<char> closed, h_done;
    std::int64_t add(const double* p, double g_, double h, std::int64_t par, std::int64_t act,
                     std::int64_t k, double drv) {
        pose.insert(pose.end(), p, p + 3);
        g.push_back(g_);
        h_m.push_back(h);
        parent.push_back(par);
        action.push_back(act);
        key.push_back(k);
        driven.push_back(drv);
        closed.push_back(0);
        h_done.push_back(0);
        return static_cast<std::int64_t>(g.size()) - 1;
    }
};

}  // namespace

Result search(const collision::World& world, const Settings& s, const Pose& root, double g0,
              double h0, std::int64_t root_key, const Pose& target) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    Result res;
    auto since = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
    // Phase timing: `lap(p)` charges the time since the last lap to phase p.
    auto last = t0;
    auto lap = [&](Phase p) {
        const auto now = Clock::now();
        res.phase_seconds[p] += std::chrono::duration<double>(now - last).count();
        last = now;
    };
    const std::size_t a = s.a, k = s.k;
    Tree tree;
    const double root_pose[3] = {root.x, root.y, root.yaw};
    tree.add(root_pose, g0, h0, -1, analytic::kRootAction, root_key, 0.0);
    tree.h_done[0] = 1;
    cells::CellMap cell;
    cell.set(root_key, 0);
    std::priority_queue<Entry> heap;
    heap.push({h0 * s.h_scale, 0, 0});
    std::int64_t seq = 1;
    double best_cost = kInf;
    std::int64_t best_node = -1;
    std::int64_t countdown = 0;
    res.stop_reason = "exhausted";
    std::vector<std::int64_t> expanded;
    auto live = [&](std::int64_t node) {
        if (tree.closed[node]) return false;
        return cell.find(tree.key[node]) == node;
    };
    // The node's h: the larger of its grid term and its Reeds–Shepp length; the length is solved
    // only until it is known to be no longer than the grid term (reeds_shepp.hpp), which is then h.
    auto full_h_m = [&](std::int64_t node) {
        const Pose p{tree.pose[3 * node], tree.pose[3 * node + 1], tree.pose[3 * node + 2]};
        const double grid_m = tree.h_m[node], r = s.connector.radius_m;
        return std::max(grid_m, s.forward ? reeds_shepp::shortest_length(p, target, r, grid_m)
                                          : reeds_shepp::shortest_length(target, p, r, grid_m));
    };
    std::vector<double> samples(a * k * 3), g_child, h_child, f_child;
    std::vector<std::int64_t> keys, pending, accept;
    std::vector<char> wanted;
    std::vector<Entry> held;
    expansion::Motions motions;
    analytic::Shot shot;
    while (!heap.empty()) {
        if (since() > s.time_limit_s) {
            res.stop_reason = "time_limit";
            break;
        }
        // 1) the best open entry; a goal entry on top means no open node can beat that path
        const Entry top = heap.top();
        heap.pop();
        const std::int64_t node = top.node;
        if (node == kGoalEntry) {
            res.stop_reason = "found";
            break;
        }
        if (!live(node)) continue;
        // 1.1) lazy heuristic: children enter with the grid term only (a lower bound of the full
        // h); the Reeds–Shepp term is added, for a batch of the best pending nodes, when one of
        // them reaches the top.
        if (!tree.h_done[node]) {
            last = Clock::now();
            pending.assign(1, node);
            held.clear();
            while (!heap.empty() && pending.size() < s.heuristic_batch &&
                   held.size() < s.heuristic_batch) {
                const Entry e = heap.top();
                heap.pop();
                if (e.node == kGoalEntry || (live(e.node) && tree.h_done[e.node])) {
                    held.push_back(e);
                } else if (live(e.node)) {
                    pending.push_back(e.node);
                }
            }
            for (const Entry& e : held) heap.push(e);
            for (std::int64_t id : pending) {
                const double h_new = full_h_m(id);
                tree.h_m[id] = h_new;
                tree.h_done[id] = 1;
                const double fn = tree.g[id] + h_new * s.h_scale;
                if (fn < best_cost) heap.push({fn, seq++, id});
            }
            lap(kHeuristic);
            continue;
        }
        if (static_cast<std::int64_t>(expanded.size()) >= s.max_expansions) {
            res.stop_reason = "max_expansions";
            break;
        }
        tree.closed[node] = 1;
        expanded.push_back(node);
        const double pose[3] = {tree.pose[3 * node], tree.pose[3 * node + 1],
                                tree.pose[3 * node + 2]};
        const double g = tree.g[node];
        const std::int64_t action = tree.action[node];

        // 2) analytic expansion: a goal shot periodically, at every node near the goal
        if (--countdown <= 0) {
            last = Clock::now();
            countdown = tree.h_m[node] <= s.analytic_near_goal_m ? 1 : s.analytic_every;
            if (analytic::connect(world, s.connector, {pose[0], pose[1], pose[2]},
                                  static_cast<int>(action), target, best_cost - g, shot,
                                  res.counts) &&
                g + shot.cost < best_cost) {
                best_cost = g + shot.cost;
                best_node = node;
                res.shot = shot;
                res.improvements.push_back(
                    {since(), best_cost, static_cast<std::int64_t>(expanded.size())});
                if (s.stop_at_first_connection) {
                    res.stop_reason = "found";
                    break;
                }
                heap.push({best_cost, seq++, kGoalEntry});
            }
            lap(kGoalShots);
        }

        // 3) expansion: every primitive at once, a colliding one cut back to its free prefix
        last = Clock::now();
        expansion::move_samples(s.local.data(), a * k, pose, samples.data());
        lap(kSamples);
        expansion::expand(world, pose, samples.data(), a, k, s.curvature.data(),
                          s.distance.data(), s.cut, motions, res.counts);
        lap(kMotions);
        const std::size_t m = motions.size();
        if (m == 0) continue;
        // A child the grid cannot lead to the target (inf h: inf f) or whose cell's state is
        // closed is dropped whatever its cost: its clearance is not looked up.
        h_child.resize(m);
        keys.resize(m);
        wanted.resize(m);
        for (std::size_t j = 0; j < m; ++j) {
            const double* end = motions.end(j);
            h_child[j] = s.grid.lookup(end[0], end[1]);
            keys[j] = cells::cell_key(s.cells, end, s.search_gear[motions.actions[j]],
                               motions.driven[j] < static_cast<double>(k));
            const std::int64_t holder = cell.find(keys[j]);
            wanted[j] = std::isfinite(h_child[j]) &&
                        !(holder != cells::CellMap::kEmpty && tree.closed[holder]);
        }
        lap(kOpenList);
        g_child.resize(m);
        expansion::child_costs(world, motions, g, &s.base_cost[(action + 1) * a], s.per_m.data(),
                               s.length_m.data(), s.safety, s.slack_m, g_child.data(),
                               wanted.data());
        lap(kCosts);
        f_child.resize(m);
        for (std::size_t j = 0; j < m; ++j) f_child[j] = g_child[j] + h_child[j] * s.h_scale;
        // 3.1) open-list update (admit_children): one state per cell, a cheaper arrival replaces
        // the holder; a child whose f cannot beat the best path is dropped, as is one whose
        // cell's state is closed or no worse; of siblings in one cell the cheapest wins.
        accept.clear();
        for (std::size_t j = 0; j < m; ++j) {
            if (!wanted[j] || !(f_child[j] < best_cost)) continue;
            // a sibling accepted into the same cell: at most A of them, looked through in turn
            const auto sibling = std::find_if(accept.begin(), accept.end(), [&](std::int64_t o) {
                return keys[o] == keys[j];
            });
            if (sibling != accept.end()) {
                if (g_child[*sibling] > g_child[j]) *sibling = static_cast<std::int64_t>(j);
                continue;
            }
            const std::int64_t holder = cell.find(keys[j]);
            if (holder != cells::CellMap::kEmpty &&
                (tree.closed[holder] || tree.g[holder] <= g_child[j])) {
                continue;
            }
            accept.push_back(static_cast<std::int64_t>(j));
        }
        for (std::int64_t j : accept) {
            const std::int64_t id =
                tree.add(motions.end(j), g_child[j], h_child[j], node, motions.actions[j],
                         keys[j], motions.driven[j]);
            cell.set(keys[j], id);  // the old holder's heap entry is now stale
            heap.push({f_child[j], seq++, id});
        }
        lap(kOpenList);
    }
    res.seconds = since();
    res.expansions = static_cast<std::int64_t>(expanded.size());
    res.visited.reserve(3 * expanded.size());
    for (std::int64_t id : expanded) {
        res.visited.insert(res.visited.end(), &tree.pose[3 * id], &tree.pose[3 * id + 3]);
    }
    res.found = best_node >= 0;
    if (res.found) {
        std::vector<std::int64_t> ids;
        for (std::int64_t id = best_node; id >= 0; id = tree.parent[id]) ids.push_back(id);
        std::reverse(ids.begin(), ids.end());
        for (std::int64_t id : ids) {
            res.lineage.insert(res.lineage.end(), &tree.pose[3 * id], &tree.pose[3 * id + 3]);
            res.lineage.push_back(static_cast<double>(tree.action[id]));
            res.lineage.push_back(tree.driven[id]);
        }
    }
    return res;
}

}  // namespace parkzero::core::hybrid_astar
