// The policy/value network's forward pass (net_forward.hpp).
//
// Each convolution is direct: no im2col (which cost more than the products themselves at these
// sizes: rows of 4 and 8 pixels gathered one short strided copy at a time). Activations are one
// sample's pixels, [H][W][lanes], each pixel's output channels side by side in whole vectors, so a
// tile of pixels x output channels keeps its sums in registers (GCC's vector type) while every
// input value it needs is broadcast into them. The linears' innermost loop over outputs is what
// GCC vectorises under -ffp-contract=off without -ffast-math (a reduction it would not).

#include "net_forward.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace parkzero::core::net {

namespace {

[[noreturn]] void fail(const std::string& layer, const std::string& what) {
    throw std::invalid_argument(layer + ": " + what);
}

void check_finite(const std::vector<float>& v, const std::string& layer, const char* which) {
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) {
            fail(layer, std::string(which) + " element " + std::to_string(i) + " is " +
                            std::to_string(v[i]) + ", not finite");
        }
    }
}

// A layer's weight and bias: the sizes its shape gives (weight_shape: "out 16 x in 19 x 3 x 3"),
// every value finite.
void check_values(const std::string& layer, const std::vector<float>& weight,
                  std::size_t weight_size, const std::string& weight_shape,
                  const std::vector<float>& bias, std::size_t out) {
    if (weight.size() != weight_size) {
        fail(layer, "weight holds " + std::to_string(weight.size()) + " values, not " +
                        weight_shape);
    }
    if (bias.size() != out) {
        fail(layer, "bias holds " + std::to_string(bias.size()) + " values, not " +
                        std::to_string(out));
    }
    check_finite(weight, layer, "weight");
    check_finite(bias, layer, "bias");
}

void check(const Conv& c) {
    if (c.in == 0 || c.out == 0 || c.kernel == 0 || c.stride == 0) {
        fail(c.name, "in/out channels, kernel and stride must be >= 1");
    }
    const std::string k = std::to_string(c.kernel);
    check_values(c.name, c.weight, c.out * c.in * c.kernel * c.kernel,
                 "out " + std::to_string(c.out) + " x in " + std::to_string(c.in) + " x " + k +
                     " x " + k,
                 c.bias, c.out);
}

void check(const Linear& l) {
    if (l.in == 0 || l.out == 0) fail(l.name, "in and out features must be >= 1");
    check_values(l.name, l.weight_t, l.in * l.out,
                 "out " + std::to_string(l.out) + " x in " + std::to_string(l.in), l.bias, l.out);
}

void expect_in(const std::string& layer, std::size_t got, std::size_t want, const char* what) {
    if (got != want) {
        fail(layer, "takes " + std::to_string(got) + " " + what + " but is fed " +
                        std::to_string(want));
    }
}

std::size_t conv_size(const Conv& c, std::size_t n) {
    if (n + 2 * c.padding < c.kernel) {
        fail(c.name, "input of " + std::to_string(n) + " cells is smaller than its kernel");
    }
    return (n + 2 * c.padding - c.kernel) / c.stride + 1;
}

// GCC and Clang build the convolution twice, for AVX2 + FMA (x86-64-v3: Haswell, Zen on) and for
// the baseline (SSE2 on x86-64), and pick one at load time: the wheel stays portable and uses the
// wide vectors where the CPU has them. Only here is contraction (multiply-add fused, one rounding)
// allowed over the extension's -ffp-contract=off: the network's contract is torch's outputs to
// 1e-5, not a numpy oracle's bits, and the fused sums ran 5% faster.
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define PARKZERO_VECTOR_CLONES \
    __attribute__((target_clones("arch=x86-64-v3", "default"), optimize("fp-contract=fast")))
#else
#define PARKZERO_VECTOR_CLONES
#endif
// The tiles are inlined into each clone of convolve, so they are built for its target (a function
// called from a clone is built for the baseline, its vectors spilled to memory: ten times slower).
#if defined(__GNUC__)
#define PARKZERO_INLINE inline __attribute__((always_inline))
#else
#define PARKZERO_INLINE inline
#endif

// A vector of kLanes output channels: GCC's vector type (one AVX2 register, two SSE2 ones: the
// compiler lowers it to what the target has), elsewhere a plain array the compiler may vectorise.
constexpr std::size_t kLanes = 8;
#if defined(__GNUC__)
using Vec = float __attribute__((vector_size(kLanes * sizeof(float))));
#else
struct Vec {
    float v[kLanes];
    Vec& operator+=(const Vec& o) {
        for (std::size_t i = 0; i < kLanes; ++i) v[i] += o.v[i];
        return *this;
    }
    friend Vec operator*(float a, const Vec& x) {
        Vec r;
        for (std::size_t i = 0; i < kLanes; ++i) r.v[i] = a * x.v[i];
        return r;
    }
    float& operator[](std::size_t i) { return v[i]; }
};
#endif

std::size_t lanes_of(std::size_t channels) { return (channels + kLanes - 1) / kLanes * kLanes; }

// Where a convolution reads its input: value (c, y, x) of an h x w input at
// data[c * channel_stride + (y * w + x) * pixel_stride]. The caller's features are planes
// (channel_stride h*w, pixel_stride 1); the activations between layers are pixels of lanes(C)
// channels (channel_stride 1, pixel_stride lanes(C)), so a layer's store of a pixel is whole
// vectors and the next layer's reads of it are adjacent.
struct Input {
    const float* data;
    std::size_t channel_stride, pixel_stride, h, w;
};

// One zero the taps that fall in the padding read, at channel stride 0: adding its products (0
// times a finite weight) leaves a sum as it was, with no test in the innermost loop.
constexpr float kZero = 0.0f;

// kPixels output pixels of one row (ox0 onward) x kGroups vectors of output channels (g0 onward),
// their sums in registers through every tap and input channel: each input value read once is
// multiplied into kGroups vectors of weights, each vector of weights loaded once into kPixels
// sums. out[(oy*wo + ox)*lanes + o] = max(sum + residual at the same place, 0) (relu), or the sum
// plus the residual; residual may be null.
template <std::size_t kPixels, std::size_t kGroups>
PARKZERO_INLINE void conv_tile(const Conv& cv, const Input& in, std::size_t oy, std::size_t ox0,
                      std::size_t g0, std::size_t wo, const float* residual, bool relu,
                      float* out) {
    const std::size_t k = cv.kernel, s = cv.stride, p = cv.padding, lanes = cv.packed_bias.size();
    Vec acc[kPixels][kGroups];
    for (std::size_t g = 0; g < kGroups; ++g) {
        Vec b;
        std::memcpy(&b, cv.packed_bias.data() + (g0 + g) * kLanes, sizeof(Vec));
        for (std::size_t i = 0; i < kPixels; ++i) acc[i][g] = b;
    }
    for (std::size_t ky = 0; ky < k; ++ky) {
        // Signed: the padding's rows and columns lie before the input's first.
        const auto iy = static_cast<std::ptrdiff_t>(oy * s + ky) - static_cast<std::ptrdiff_t>(p);
        const bool row_in = iy >= 0 && iy < static_cast<std::ptrdiff_t>(in.h);
        for (std::size_t kx = 0; kx < k; ++kx) {
            const float* src[kPixels];
            std::size_t step[kPixels];
            for (std::size_t i = 0; i < kPixels; ++i) {
                const auto ix = static_cast<std::ptrdiff_t>((ox0 + i) * s + kx) -
                                static_cast<std::ptrdiff_t>(p);
                const bool inside = row_in && ix >= 0 && ix < static_cast<std::ptrdiff_t>(in.w);
                src[i] = inside ? in.data + (static_cast<std::size_t>(iy) * in.w +
                                             static_cast<std::size_t>(ix)) *
                                                in.pixel_stride
                                : &kZero;
                step[i] = inside ? in.channel_stride : 0;
            }
            const float* wt = cv.packed_weight.data() + (ky * k + kx) * cv.in * lanes + g0 * kLanes;
            for (std::size_t c = 0; c < cv.in; ++c) {
                Vec wv[kGroups];
                for (std::size_t g = 0; g < kGroups; ++g) {
                    std::memcpy(&wv[g], wt + c * lanes + g * kLanes, sizeof(Vec));
                }
                for (std::size_t i = 0; i < kPixels; ++i) {
                    const float a = src[i][c * step[i]];
                    for (std::size_t g = 0; g < kGroups; ++g) acc[i][g] += a * wv[g];
                }
            }
        }
    }
    for (std::size_t i = 0; i < kPixels; ++i) {
        for (std::size_t g = 0; g < kGroups; ++g) {
            const std::size_t at = (oy * wo + ox0 + i) * lanes + (g0 + g) * kLanes;
            Vec v = acc[i][g];
            if (residual != nullptr) {
                Vec r;
                std::memcpy(&r, residual + at, sizeof(Vec));
                v += r;
            }
            if (relu) {
                for (std::size_t q = 0; q < kLanes; ++q) v[q] = std::max(v[q], 0.0f);
            }
            std::memcpy(out + at, &v, sizeof(Vec));
        }
    }
}

// Output channels two vectors at a time (the shipped net's 16), then one.
template <std::size_t kPixels>
PARKZERO_INLINE void conv_pixels(const Conv& cv, const Input& in, std::size_t oy, std::size_t ox0,
                        std::size_t wo, const float* residual, bool relu, float* out) {
    const std::size_t groups = cv.packed_bias.size() / kLanes;
    std::size_t g = 0;
    for (; g + 2 <= groups; g += 2) {
        conv_tile<kPixels, 2>(cv, in, oy, ox0, g, wo, residual, relu, out);
    }
    if (g < groups) conv_tile<kPixels, 1>(cv, in, oy, ox0, g, wo, residual, relu, out);
}

// One sample's convolution, direct (no im2col: a tile's sums stay in registers while its input
// values are read in place), into out [ho][wo][lanes(cv.out)], the residual (same layout, or null)
// added and ReLU applied as the tile is stored. Pixels four at a time along a row (the shipped
// net's rows are 8 and 4 wide), then one.
PARKZERO_VECTOR_CLONES void convolve(const Conv& cv, const Input& in, std::size_t ho,
                                     std::size_t wo, const float* residual, bool relu,
                                     float* out) {
    for (std::size_t oy = 0; oy < ho; ++oy) {
        std::size_t ox = 0;
        for (; ox + 4 <= wo; ox += 4) conv_pixels<4>(cv, in, oy, ox, wo, residual, relu, out);
        for (; ox < wo; ++ox) conv_pixels<1>(cv, in, oy, ox, wo, residual, relu, out);
    }
}

// An activation of one sample, [h][w][lanes(channels)], as the next convolution reads it.
Input activation(const float* x, std::size_t channels, std::size_t h, std::size_t w) {
    return {x, 1, lanes_of(channels), h, w};
}

// y[b][:] = x[b][:] * W^T + bias for b < nb, ReLU'd if relu.
void dense(const Linear& l, const float* x, std::size_t nb, float* y, bool relu) {
    for (std::size_t b = 0; b < nb; ++b) {
        float* __restrict yb = y + b * l.out;
        std::copy(l.bias.begin(), l.bias.end(), yb);
        const float* xb = x + b * l.in;
        for (std::size_t i = 0; i < l.in; ++i) {
            const float v = xb[i];
            const float* __restrict wi = l.weight_t.data() + i * l.out;
            for (std::size_t o = 0; o < l.out; ++o) yb[o] += v * wi[o];
        }
        if (relu) {
            for (std::size_t o = 0; o < l.out; ++o) yb[o] = std::max(yb[o], 0.0f);
        }
    }
}

// torch.nn.AdaptiveAvgPool2d's bins: [floor(i*n/m), ceil((i+1)*n/m)).
std::size_t bin_start(std::size_t i, std::size_t n, std::size_t m) { return i * n / m; }
std::size_t bin_end(std::size_t i, std::size_t n, std::size_t m) {
    return ((i + 1) * n + m - 1) / m;
}

// One sample's x [h][w][lanes(channels)] -> feat [channels*m*m], in torch's flatten order (c,i,j).
void pool(const float* x, std::size_t channels, std::size_t h, std::size_t w, std::size_t m,
          float* feat) {
    const std::size_t lanes = lanes_of(channels);
    for (std::size_t c = 0; c < channels; ++c) {
        for (std::size_t i = 0; i < m; ++i) {
            const std::size_t y0 = bin_start(i, h, m), y1 = bin_end(i, h, m);
            for (std::size_t j = 0; j < m; ++j) {
                const std::size_t x0 = bin_start(j, w, m), x1 = bin_end(j, w, m);
                double sum = 0.0;
                for (std::size_t y = y0; y < y1; ++y) {
                    for (std::size_t xx = x0; xx < x1; ++xx) sum += x[(y * w + xx) * lanes + c];
                }
                feat[(c * m + i) * m + j] =
                    static_cast<float>(sum / static_cast<double>((y1 - y0) * (x1 - x0)));
            }
        }
    }
}

// The buffers of a forward pass, one set per thread, kept from call to call: allocating them
// afresh costs more than a small batch's whole pass (a buffer past malloc's mmap threshold comes
// back as fresh pages, every one of them faulted in again).
struct Workspace {
    std::vector<float> buffers[9];
    std::size_t next = 0;

    float* take(std::size_t n) {
        std::vector<float>& v = buffers[next++];
        if (v.size() < n) v.resize(n);
        return v.data();
    }
};

}  // namespace

void validate(const Network& net) {
    check(net.stem);
    expect_in(net.stem.name, net.stem.in, net.in_channels, "input channels");
    std::size_t channels = net.stem.out;
    for (const Block& b : net.blocks) {
        check(b.conv1);
        check(b.conv2);
        expect_in(b.conv1.name, b.conv1.in, channels, "channels");
        expect_in(b.conv2.name, b.conv2.in, b.conv1.out, "channels");
        if (b.projected) {
            check(b.skip);
            expect_in(b.skip.name, b.skip.in, channels, "channels");
            expect_in(b.skip.name + " (its output)", b.skip.out, b.conv2.out,
                      "channels the block's convolutions give");
        } else {
            expect_in(b.conv2.name + " (its output, added to the block's input)", b.conv2.out,
                      channels, "channels of the block's input");
        }
        channels = b.conv2.out;
    }
    if (net.pool == 0) fail("pool", "output size must be >= 1");
    for (const Linear* l : {&net.feature, &net.policy_hidden, &net.policy_out, &net.value_hidden,
                            &net.value_out}) {
        check(*l);
    }
    expect_in(net.feature.name, net.feature.in, channels * net.pool * net.pool,
              "features (channels x pool x pool)");
    expect_in(net.policy_hidden.name, net.policy_hidden.in, net.feature.out, "features");
    expect_in(net.policy_out.name, net.policy_out.in, net.policy_hidden.out, "features");
    expect_in(net.value_hidden.name, net.value_hidden.in, net.feature.out, "features");
    expect_in(net.value_out.name, net.value_out.in, net.value_hidden.out, "features");
    if (net.value_out.out != 1) {
        fail(net.value_out.name, "must give one value, gives " + std::to_string(net.value_out.out));
    }
}

void backbone_size(const Network& net, std::size_t h, std::size_t w, std::size_t& out_h,
                   std::size_t& out_w) {
    h = conv_size(net.stem, h);
    w = conv_size(net.stem, w);
    for (const Block& b : net.blocks) {
        const std::size_t h2 = conv_size(b.conv2, conv_size(b.conv1, h));
        const std::size_t w2 = conv_size(b.conv2, conv_size(b.conv1, w));
        const std::size_t hs = b.projected ? conv_size(b.skip, h) : h;
        const std::size_t ws = b.projected ? conv_size(b.skip, w) : w;
        if (hs != h2 || ws != w2) {
            fail(b.conv1.name.substr(0, b.conv1.name.rfind('.')),
                 "its skip gives " + std::to_string(hs) + " x " + std::to_string(ws) +
                     " cells but its convolutions " + std::to_string(h2) + " x " +
                     std::to_string(w2));
        }
        h = h2;
        w = w2;
    }
    out_h = h;
    out_w = w;
}

void pack(Network& net) {
    std::vector<Conv*> convs{&net.stem};
    for (Block& b : net.blocks) {
        convs.push_back(&b.conv1);
        convs.push_back(&b.conv2);
        if (b.projected) convs.push_back(&b.skip);
    }
    for (Conv* c : convs) {
        const std::size_t lanes = lanes_of(c->out), k = c->kernel;
        c->packed_weight.assign(k * k * c->in * lanes, 0.0f);
        c->packed_bias.assign(lanes, 0.0f);
        std::copy(c->bias.begin(), c->bias.end(), c->packed_bias.begin());
        for (std::size_t o = 0; o < c->out; ++o) {
            for (std::size_t i = 0; i < c->in; ++i) {
                for (std::size_t t = 0; t < k * k; ++t) {
                    c->packed_weight[(t * c->in + i) * lanes + o] =
                        c->weight[(o * c->in + i) * k * k + t];
                }
            }
        }
    }
}

void forward(const Network& net, const float* input, std::size_t batch, std::size_t h,
             std::size_t w, float* logits, double* priors, double* values) {
    if (batch == 0) return;
    std::size_t bh = 0, bw = 0;
    backbone_size(net, h, w, bh, bw);
    const std::size_t sh = conv_size(net.stem, h), sw = conv_size(net.stem, w);

    // The largest activation of any layer, one sample's: the backbone runs a sample at a time, so
    // its activations stay in L1 from layer to layer; the linears then take the whole batch.
    std::size_t act = lanes_of(net.stem.out) * sh * sw;
    std::size_t ch = sh, cw = sw;
    for (const Block& b : net.blocks) {
        const std::size_t h1 = conv_size(b.conv1, ch), w1 = conv_size(b.conv1, cw);
        act = std::max(act, lanes_of(b.conv1.out) * h1 * w1);
        ch = conv_size(b.conv2, h1);
        cw = conv_size(b.conv2, w1);
        act = std::max(act, lanes_of(b.conv2.out) * ch * cw);
    }
    const std::size_t actions = net.policy_out.out;
    thread_local Workspace work;
    work.next = 0;
    float* x = work.take(act);
    float* y2 = work.take(act);
    float* y1 = work.take(act);
    float* skip_out = work.take(act);
    float* feat = work.take(net.feature.in * batch);
    float* hidden = work.take(net.feature.out * batch);
    float* head = work.take(std::max(net.policy_hidden.out, net.value_hidden.out) * batch);
    float* out_logits = work.take(actions * batch);
    float* value = work.take(batch);

    for (std::size_t b = 0; b < batch; ++b) {
        const Input planes{input + b * net.in_channels * h * w, h * w, 1, h, w};
        convolve(net.stem, planes, sh, sw, nullptr, true, x);
        std::size_t channels = net.stem.out;
        ch = sh;
        cw = sw;
        for (const Block& blk : net.blocks) {
            const Input in = activation(x, channels, ch, cw);
            const std::size_t h1 = conv_size(blk.conv1, ch), w1 = conv_size(blk.conv1, cw);
            const std::size_t h2 = conv_size(blk.conv2, h1), w2 = conv_size(blk.conv2, w1);
            const float* skip = x;
            if (blk.projected) {
                convolve(blk.skip, in, h2, w2, nullptr, false, skip_out);
                skip = skip_out;
            }
            convolve(blk.conv1, in, h1, w1, nullptr, true, y1);
            convolve(blk.conv2, activation(y1, blk.conv1.out, h1, w1), h2, w2, skip, true, y2);
            std::swap(x, y2);
            ch = h2;
            cw = w2;
            channels = blk.conv2.out;
        }
        pool(x, channels, ch, cw, net.pool, feat + b * net.feature.in);
    }
    dense(net.feature, feat, batch, hidden, true);
    dense(net.policy_hidden, hidden, batch, head, true);
    dense(net.policy_out, head, batch, out_logits, false);
    dense(net.value_hidden, hidden, batch, head, true);
    dense(net.value_out, head, batch, value, false);

    for (std::size_t b = 0; b < batch; ++b) {
        const float* l = out_logits + b * actions;
        double* p = priors + b * actions;
        // torch.softmax(logits.double()): exp(l - max) / sum.
        const double top = *std::max_element(l, l + actions);
        double sum = 0.0;
        for (std::size_t a = 0; a < actions; ++a) {
            p[a] = std::exp(static_cast<double>(l[a]) - top);
            sum += p[a];
        }
        for (std::size_t a = 0; a < actions; ++a) p[a] /= sum;
        values[b] = 1.0 / (1.0 + std::exp(-static_cast<double>(value[b])));
    }
    if (logits != nullptr) std::copy(out_logits, out_logits + batch * actions, logits);
}

}  // namespace parkzero::core::net
