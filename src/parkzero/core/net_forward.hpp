// The policy/value network's forward pass (parkzero.learning.net.PolicyValueNet) in float32 on the
// CPU, from the weights parkzero.learning.export takes out of a trained model: a planner evaluates
// its leaves here, without torch.
//
// The network: a stem convolution + ReLU, residual blocks (conv + ReLU, conv, plus the block's
// input or a strided 1x1 projection of it, ReLU), an adaptive average pool to pool x pool, then
// linear + ReLU to the hidden feature and two heads of linear + ReLU + linear: the policy logits
// and the value logit. Batch norm is folded into every convolution's weight and bias at export
// (eval mode: running statistics), so a convolution here is weight * input + bias.
//
// Priors are the softmax of the logits in double, values the sigmoid of the value logit in double,
// as NetworkEvaluator returns them. The sums run in another order than torch's, so outputs agree
// with torch to float rounding (tests/learning/test_export.py), not bit for bit.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace parkzero::core::net {

struct Conv {
    std::string name;  // as errors name the layer: "stem", "blocks.0.conv1", ...
    std::size_t in = 0, out = 0, kernel = 0, stride = 1, padding = 0;
    std::vector<float> weight;  // [out][in][kernel][kernel], batch norm folded in
    std::vector<float> bias;    // [out]
    // What forward reads, filled by pack: the weight as [kernel][kernel][in][lanes] and the bias as
    // [lanes], lanes = out rounded up to a whole vector of outputs, the extra lanes 0.
    std::vector<float> packed_weight, packed_bias;
};

struct Block {
    Conv conv1, conv2;
    bool projected = false;  // the skip is `skip` (a strided 1x1 conv), else the block's input
    Conv skip;
};

struct Linear {
    std::string name;
    std::size_t in = 0, out = 0;
    std::vector<float> weight_t;  // [in][out]: transposed, so the sum runs over independent outputs
    std::vector<float> bias;      // [out]
};

struct Network {
    std::size_t in_channels = 0;
    Conv stem;
    std::vector<Block> blocks;
    std::size_t pool = 1;
    Linear feature, policy_hidden, policy_out, value_hidden, value_out;
};

// Every layer's sizes against its neighbours' and every weight finite; std::invalid_argument
// naming the layer otherwise. Called once, when a network is built.
void validate(const Network& net);

// Fills every convolution's packed_weight and packed_bias; called once, after validate.
void pack(Network& net);

// The spatial size of the backbone's output for an input of h x w; std::invalid_argument if a
// block's skip does not come out at its convolutions' size.
void backbone_size(const Network& net, std::size_t h, std::size_t w, std::size_t& out_h,
                   std::size_t& out_w);

// input: float32 [batch, in_channels, h, w] (C order). Writes priors [batch, A] and values [batch];
// logits [batch, A] as well where not null.
void forward(const Network& net, const float* input, std::size_t batch, std::size_t h,
             std::size_t w, float* logits, double* priors, double* values);

}  // namespace parkzero::core::net
