#include "leaf_evaluator.hpp"

#include <algorithm>
#include <utility>

#include "mcts_batch.hpp"

namespace parkzero::core::mcts {

LeafEvaluator::LeafEvaluator(int num_actions, double value)
    : num_actions_(num_actions), value_(value) {}

LeafEvaluator::LeafEvaluator(std::shared_ptr<const net::Network> network,
                             const features::Config& config, const features::Scene& scene,
                             const std::optional<features::RouteGrid>& route,
                             const double* target)
    : num_actions_(static_cast<int>(network->policy_out.out)),
      network_(std::move(network)),
      config_(config),
      scene_(scene) {
    const features::Raster& r = scene.raster;
    raster_.assign(r.padded, r.padded + r.rows * r.cols);
    scene_.raster.padded = raster_.data();
    if (route) {
        distances_.assign(route->distance_yx_m, route->distance_yx_m + route->ny * route->nx);
        route_ = *route;
        route_.distance_yx_m = distances_.data();
    }
    std::copy_n(target, 3, target_);
}

void LeafEvaluator::evaluate(const Tree& tree, const std::int32_t* leaves, std::size_t n,
                             double* priors, double* values) {
    const auto a = static_cast<std::size_t>(num_actions_);
    if (!network_) {  // UniformEvaluator.evaluate: np.full(1.0 / A), np.full(value)
        std::fill(priors, priors + n * a, 1.0 / static_cast<double>(num_actions_));
        std::fill(values, values + n, value_);
        return;
    }
    // search.batch_of for one search: the leaves' and their parents' states, the target.
    nodes_.assign(leaves, leaves + n);
    zeros_.assign(n, 0);
    pose_.resize(3 * n), parent_pose_.resize(3 * n), target_pose_.resize(3 * n);
    gear_.resize(n), steer_.resize(n), parent_gear_.resize(n), parent_steer_.resize(n);
    for (std::size_t b = 0; b < n; ++b) std::copy_n(target_, 3, target_pose_.data() + 3 * b);
    trees_[0] = &tree;
    node_batch(trees_, zeros_.data(), nodes_.data(), n,
               {pose_.data(), parent_pose_.data(), gear_.data(), steer_.data(),
                parent_gear_.data(), parent_steer_.data()});
    // FeatureRenderer.render_into, then the network's forward pass on the planes.
    const std::size_t side = config_.grid_size;
    const std::size_t channels = config_.route ? features::kRouteChannels : features::kChannels;
    planes_.resize(n * channels * side * side);
    const features::Nodes batch{n,
                                zeros_.data(),
                                config_.route ? zeros_.data() : nullptr,
                                pose_.data(),
                                parent_pose_.data(),
                                target_pose_.data(),
                                gear_.data(),
                                steer_.data(),
                                parent_gear_.data(),
                                parent_steer_.data()};
    features::render(config_, &scene_, config_.route ? &route_ : nullptr, batch, planes_.data());
    net::forward(*network_, planes_.data(), n, side, side, nullptr, priors, values);
}

}  // namespace parkzero::core::mcts
