#include "path_shortcut.hpp"

#include <algorithm>
#include <cmath>

#include "path_cost.hpp"
#include "path_geometry.hpp"

namespace parkzero::core::shortcut {
namespace {

constexpr double kGain = 1e-9;  // a replacement must save more than rounding

bool is_anchor(const std::vector<double>& path, std::size_t j, std::size_t every) {
    const std::size_t k = path.size() / 4;
    return j == k - 1 || j % every == 0 || (j > 0 && path[4 * j + 3] != path[4 * (j + 1) + 3]);
}

// path[0..i] + the word's poses after its first + path[j + 1..], the word's part made a path by
// gears_from_geometry (as the tree's own candidates are). Returns the index of pose j's copy.
std::size_t splice(const std::vector<double>& path, std::size_t i, std::size_t j,
                   const analytic::Shot& shot, std::vector<double>& out) {
    std::vector<double> poses(&path[4 * i], &path[4 * i] + 3);  // the word starts at pose i
    for (std::size_t q = 1; q < shot.size(); ++q) {
        poses.insert(poses.end(), &shot.path[4 * q], &shot.path[4 * q] + 3);
    }
    const std::vector<double> word = paths::gears_from_geometry(poses);
    out.assign(path.begin(), path.begin() + 4 * static_cast<std::ptrdiff_t>(i + 1));
    out.insert(out.end(), word.begin() + 4, word.end());  // its first row is pose i
    const std::size_t at = out.size() / 4 - 1;
    out.insert(out.end(), path.begin() + 4 * static_cast<std::ptrdiff_t>(j + 1), path.end());
    if (out.size() >= 8) out[3] = out[7];  // pose 0 takes step 1's gear
    return at;
}

}  // namespace

std::size_t improve(const collision::World& world, const analytic::Connector& connector,
                    const Settings& settings, const CostModel& model, std::vector<double>& path,
                    double& cost, collision::Counts& counts) {
    if (settings.max_tries == 0 || path.size() < 12) return 0;
    const std::size_t every = std::max<std::size_t>(settings.anchor_every, 1);
    std::vector<double> terms, before;  // the path's step costs and their running sums
    auto charge = [&](const std::vector<double>& p, std::size_t first, std::size_t last) {
        terms.resize(last - first);
        costs::step_costs(world, p.data(), first, last, model.wheelbase_m, model.weights,
                          model.steer_change_eps_rad, model.slack_m, terms.data());
    };
    auto sums = [&] {
        const std::size_t steps = path.size() / 4 - 1;
        charge(path, 0, steps);
        before.assign(steps + 1, 0.0);
        for (std::size_t s = 0; s < steps; ++s) before[s + 1] = before[s] + terms[s];
    };
    const std::vector<double> original = path;
    std::vector<double> candidate;
    analytic::Shot shot;
    std::size_t tries = 0, i = 0;
    sums();
    const bool has_target = !std::isnan(settings.target_cost);
    while (tries < settings.max_tries) {
        // before.back(): the path's step costs summed, path_cost's total up to rounding
        if (has_target && before.back() <= settings.target_cost) break;
        const std::size_t k = path.size() / 4;
        if (i + every >= k - 1) break;
        bool replaced = false;
        // The stretch's possible ends, farthest first.
        for (std::size_t j = k - 1; j > i + every && tries < settings.max_tries; --j) {
            if (!is_anchor(path, j, every)) continue;
            const double* a = &path[4 * i];
            const double* b = &path[4 * j];
            // no word is shorter than the straight line: beyond the connector's reach, none
            if (!(std::hypot(b[0] - a[0], b[1] - a[1]) <= connector.max_length_m)) continue;
            ++tries;
            // The word's budget: the steps it replaces (i .. j - 1).
            shot = analytic::Shot{};
            if (!analytic::connect(world, connector, {a[0], a[1], a[2]}, analytic::kRootAction,
                                   {b[0], b[1], b[2]}, before[j] - before[i], shot, counts)) {
                continue;
            }
            // Those steps and the junction after them (step j) against the word's steps and
            // its junction with the rest.
            const std::size_t after = std::min(j + 1, k - 1);
            const std::size_t at = splice(path, i, j, shot, candidate);
            const std::size_t last = std::min(at + 1, candidate.size() / 4 - 1);
            charge(candidate, i, last);
            double new_cost = 0.0;
            for (double t : terms) new_cost += t;
            if (new_cost < before[after] - before[i] - kGain) {
                path.swap(candidate);
                sums();
                i = at;
                replaced = true;
                break;
            }
        }
        if (replaced) continue;
        // no cheaper word from pose i: on from the next anchor
        std::size_t next = i + 1;
        while (next < k - 1 && !is_anchor(path, next, every)) ++next;
        i = next;
    }
    const double total = costs::path_cost(world, path.data(), path.size() / 4, model.wheelbase_m,
                                          model.weights, model.steer_change_eps_rad, model.slack_m)
                             .total();
    if (total < cost) {
        cost = total;
    } else {
        path = original;
    }
    return tries;
}

analytic::Connector at_radius(const analytic::Connector& connector, double scale) {
    analytic::Connector out = connector;
    out.radius_m = connector.radius_m * scale;
    out.max_steer_rad = std::atan(std::tan(connector.max_steer_rad) / scale);  // tan = L / R
    return out;
}

std::size_t smooth(const collision::World& world, const analytic::Connector& connector,
                   const Settings& settings, const CostModel& model, std::vector<double>& path,
                   double& cost, collision::Counts& counts) {
    std::vector<analytic::Connector> passes;
    for (double scale : settings.radius_scales) passes.push_back(at_radius(connector, scale));
    auto met = [&] { return !std::isnan(settings.target_cost) && cost <= settings.target_cost; };
    Settings one = settings;  // improve's settings for one pass: the words left
    std::size_t tries = 0;
    for (bool lower = true; lower;) {
        lower = false;
        for (const analytic::Connector& pass : passes) {
            if (tries >= settings.max_tries || met()) return tries;
            one.max_tries = settings.max_tries - tries;
            const double before = cost;
            tries += improve(world, pass, one, model, path, cost, counts);
            lower = lower || cost < before;
        }
    }
    return tries;
}

}  // namespace parkzero::core::shortcut
