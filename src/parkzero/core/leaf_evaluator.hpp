// One planning search's leaf evaluation in the core, so that its whole loop runs here
// (Search::run) instead of a Python round per batch of leaves: the leaves' planes rendered
// (features::render) and the network's forward pass (net::forward), or untrained MCTS's
// uniform priors and one constant value. The numbers are the ones the Python round gets from
// parkzero.learning.net.NetworkEvaluator and parkzero.planning.mcts.evaluators.UniformEvaluator
// for the same leaves: the same node arrays (mcts_batch), planes and forward, in the same float
// types. The scene raster and route grid are copied in, so the evaluator owns what it reads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "features.hpp"
#include "mcts_tree.hpp"
#include "net_forward.hpp"

namespace parkzero::core::mcts {

class LeafEvaluator {
public:
    // Untrained MCTS's: priors 1 / num_actions, value `value`, for every leaf.
    LeafEvaluator(int num_actions, double value);
    // The network's on one scene (its raster and, with config.route, the route grid to the
    // target) for a search that aims at target [3]. The network's input planes must be
    // config's channels at config.grid_size (checked by the caller).
    LeafEvaluator(std::shared_ptr<const net::Network> network, const features::Config& config,
                  const features::Scene& scene, const std::optional<features::RouteGrid>& route,
                  const double* target);

    int num_actions() const { return num_actions_; }

    // priors [n, A] and values [n] of tree's nodes leaves[0 .. n).
    void evaluate(const Tree& tree, const std::int32_t* leaves, std::size_t n, double* priors,
                  double* values);

private:
    int num_actions_ = 0;
    double value_ = 0.5;
    std::shared_ptr<const net::Network> network_;  // none: uniform
    features::Config config_{};
    features::Scene scene_{};
    features::RouteGrid route_{};
    std::vector<std::uint8_t> raster_;  // scene_.raster.padded points here
    std::vector<double> distances_;     // route_.distance_yx_m points here
    double target_[3] = {0.0, 0.0, 0.0};
    // Per-call buffers, grown to the largest batch and kept.
    std::vector<const Tree*> trees_{nullptr};
    std::vector<std::int64_t> nodes_, zeros_;
    std::vector<double> pose_, parent_pose_, target_pose_, gear_, steer_, parent_gear_,
        parent_steer_;
    std::vector<float> planes_;
};

}  // namespace parkzero::core::mcts
