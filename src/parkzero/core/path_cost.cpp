#include "path_cost.hpp"

#include <cmath>
#include <vector>

#include "expansion.hpp"

namespace parkzero::core::costs {

using expansion::numpy_sum;

Step step_of(const double* a, const double* b, double wheelbase_m) {
    Step s;
    s.length_m = std::hypot(b[0] - a[0], b[1] - a[1]);
    // costs.path_steering: the heading change per metre, wrapped as np.angle(np.exp(1j x))
    // wraps it; a reversing car turns the other way for the same wheel angle.
    const double turn = b[2] - a[2];
    const double dyaw = std::atan2(std::sin(turn), std::cos(turn));
    double curvature = s.length_m > 1e-9 ? dyaw / std::fmax(s.length_m, 1e-12) : 0.0;
    if (b[3] < 0) curvature = curvature * -1.0;
    s.steer_rad = std::atan(curvature * wheelbase_m);
    return s;
}

void step_costs(const collision::World& world, const double* path, std::size_t first,
                std::size_t last, double wheelbase_m, const analytic::Weights& w,
                double steer_change_eps_rad, double slack_m, double* out) {
    if (last <= first) return;
    const std::size_t n = last - first;
    std::vector<double> poses(3 * n), clearance(n), length(n);
    double before = first > 0 ? step_of(path + 4 * (first - 1), path + 4 * first, wheelbase_m)
                                    .steer_rad
                              : 0.0;
    for (std::size_t i = first; i < last; ++i) {
        const double* a = path + 4 * i;
        const double* b = a + 4;
        const Step s = step_of(a, b, wheelbase_m);
        double c = (b[3] < 0 ? w.reverse_per_m : w.forward_per_m) * s.length_m;
        if (i > 0 && b[3] != a[3]) c += w.gear_change;
        const double change = std::fabs(s.steer_rad - before);
        if (change > steer_change_eps_rad) c += w.steer_change_per_rad * change;
        before = s.steer_rad;
        length[i - first] = s.length_m;
        out[i - first] = c;
        std::copy_n(b, 3, &poses[3 * (i - first)]);
    }
    world.clearance_lower_bound(poses.data(), n, slack_m, clearance.data());
    for (std::size_t i = 0; i < n; ++i) {
        out[i] += expansion::safety_rate(clearance[i], w.safety) * length[i];
    }
}

Breakdown path_cost(const collision::World& world, const double* path, std::size_t k,
                    double wheelbase_m, const analytic::Weights& w, double steer_change_eps_rad,
                    double slack_m) {
    Breakdown out;
    if (k < 2) return out;
    const std::size_t n = k - 1;  // steps
    std::vector<double> step(n), reverse_steps, steer(n), poses(3 * n), clearance(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double* a = path + 4 * i;
        const double* b = a + 4;
        const Step s = step_of(a, b, wheelbase_m);
        step[i] = s.length_m;
        if (b[3] < 0) reverse_steps.push_back(step[i]);
        steer[i] = s.steer_rad;
        if (i > 0 && b[3] != a[3]) ++out.gear_changes;
        poses[3 * i] = b[0];
        poses[3 * i + 1] = b[1];
        poses[3 * i + 2] = b[2];
    }
    out.length_m = numpy_sum(step.data(), n);
    out.reverse_length_m = numpy_sum(reverse_steps.data(), reverse_steps.size());
    out.efficiency = w.forward_per_m * (out.length_m - out.reverse_length_m) +
                     w.reverse_per_m * out.reverse_length_m;
    // The car starts with straight wheels, as the planners' roots do.
    std::vector<double> changes;
    for (std::size_t i = 0; i < n; ++i) {
        const double change = std::fabs(steer[i] - (i > 0 ? steer[i - 1] : 0.0));
        if (change > steer_change_eps_rad) changes.push_back(change);
    }
    out.steer_change_rad = numpy_sum(changes.data(), changes.size());
    out.comfort = w.gear_change * static_cast<double>(out.gear_changes) +
                  w.steer_change_per_rad * out.steer_change_rad;
    world.clearance_lower_bound(poses.data(), n, slack_m, clearance.data());
    for (std::size_t i = 0; i < n; ++i) {
        clearance[i] = expansion::safety_rate(clearance[i], w.safety) * step[i];
    }
    out.safety = numpy_sum(clearance.data(), n);
    return out;
}

}  // namespace parkzero::core::costs
