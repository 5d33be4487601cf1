// The policy/value network's forward pass (net_forward.hpp).
//
// Activations are laid out channel-major across a chunk of the batch, [C][B][H][W], so one
// convolution of the chunk is one matrix product out[O][B*H*W] = W[O][C*k*k] x col[C*k*k][B*H*W],
// its columns (im2col) gathered once. Every sum runs over a weight index with independent outputs
// side by side: the linears' innermost loop over outputs is what GCC vectorises under
// -ffp-contract=off without -ffast-math (a reduction it would not), and the product holds its
// block of outputs in GCC's vector type (plain loops of that block it vectorised poorly).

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

// Columns of the stem's product a chunk of the batch holds, so its im2col buffer (C*k*k rows of
// these) stays in L2: one sample of the shipped net (16 x 16 after its stem; 8 samples a chunk,
// 1.4 MB of im2col, ran a fifth slower), several of a net with a smaller stem output.
constexpr std::size_t kChunkColumns = 256;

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

// GCC and Clang build the product and im2col twice, for AVX2 and for the baseline (SSE2 on
// x86-64), and pick one at load time: the wheel stays portable and uses AVX2 where the CPU has it.
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define PARKZERO_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PARKZERO_VECTOR_CLONES
#endif

// dst[x] = src[x * S] for x < n: a stride the compiler knows, so it can vectorise the loads.
template <std::size_t S>
inline void strided(const float* __restrict src, float* __restrict dst, std::size_t n) {
    for (std::size_t x = 0; x < n; ++x) dst[x] = src[x * S];
}

// The size of im2col's staging buffer: one input plane with its zero padding.
std::size_t stage_size(const Conv& cv, std::size_t h, std::size_t w) {
    return (h + 2 * cv.padding) * (w + 2 * cv.padding);
}

// col[(c*k + ky)*k + kx][(b*ho + oy)*wo + ox] = input (c, b) at (oy*s + ky - p, ox*s + kx - p),
// 0 in the padding. Plane (c, b) starts at in + c*cs + b*bs.
//
// A padded layer's planes are copied, one at a time, into the middle of `stage`, whose zero border
// is written once: then every row of col reads inside one plane, with no bounds to test. (Splitting
// the staged plane by stride phase, so those reads were contiguous, cost more than it saved.)
PARKZERO_VECTOR_CLONES void im2col(const Conv& cv, const float* in, std::size_t cs,
                                   std::size_t bs, std::size_t nb, std::size_t h, std::size_t w,
                                   std::size_t ho, std::size_t wo, float* col, float* stage) {
    const std::size_t k = cv.kernel, s = cv.stride, p = cv.padding, wp = w + 2 * p;
    const std::size_t cols = nb * ho * wo;
    if (p > 0) std::fill(stage, stage + (h + 2 * p) * wp, 0.0f);
    for (std::size_t c = 0; c < cv.in; ++c) {
        for (std::size_t b = 0; b < nb; ++b) {
            const float* plane = in + c * cs + b * bs;
            const float* padded = plane;
            std::size_t stride_y = w;
            if (p > 0) {
                for (std::size_t y = 0; y < h; ++y) {
                    std::copy(plane + y * w, plane + (y + 1) * w, stage + (y + p) * wp + p);
                }
                padded = stage;
                stride_y = wp;
            }
            for (std::size_t ky = 0; ky < k; ++ky) {
                for (std::size_t kx = 0; kx < k; ++kx) {
                    float* row = col + ((c * k + ky) * k + kx) * cols + b * ho * wo;
                    for (std::size_t oy = 0; oy < ho; ++oy) {
                        const float* src = padded + (oy * s + ky) * stride_y + kx;
                        float* dst = row + oy * wo;
                        switch (s) {  // the strides of the PolicyValueNet family, then any
                            case 1: strided<1>(src, dst, wo); break;
                            case 2: strided<2>(src, dst, wo); break;
                            case 4: strided<4>(src, dst, wo); break;
                            default:
                                for (std::size_t x = 0; x < wo; ++x) dst[x] = src[x * s];
                        }
                    }
                }
            }
        }
    }
}

// out[o][j] += sum_k w[o][k] * col[k][j] for o < rows, j < cols, out already holding the bias.
// A block of kRows x kBlock sums stays in registers through the whole k loop, as GCC's vector
// type of 8 floats (one AVX2 register, two SSE2 ones: the compiler lowers it to what the target
// has); col's block of depth x kBlock floats stays in L1 while every block of rows passes over
// it. Each sum is still a multiply then an add, in k order, as the scalar loop's. Rows and columns
// past the last whole block take the plain loop, whose innermost j loop GCC vectorises itself.
#if defined(__GNUC__)
using Vec = float __attribute__((vector_size(32)));
#define PARKZERO_VECTOR_TYPE 1
#endif
constexpr std::size_t kRows = 4, kBlock = 16;

PARKZERO_VECTOR_CLONES void product(const float* __restrict w, const float* __restrict col,
                                    float* __restrict out, std::size_t rows, std::size_t depth,
                                    std::size_t cols) {
    std::size_t whole_rows = 0, whole_cols = 0;
#ifdef PARKZERO_VECTOR_TYPE
    constexpr std::size_t lanes = sizeof(Vec) / sizeof(float), parts = kBlock / lanes;
    whole_rows = rows - rows % kRows;
    whole_cols = cols - cols % kBlock;
    for (std::size_t j0 = 0; j0 < whole_cols; j0 += kBlock) {
        for (std::size_t o = 0; o < whole_rows; o += kRows) {
            Vec acc[kRows][parts];
            for (std::size_t r = 0; r < kRows; ++r) {
                for (std::size_t q = 0; q < parts; ++q) {
                    std::memcpy(&acc[r][q], out + (o + r) * cols + j0 + q * lanes, sizeof(Vec));
                }
            }
            const float* wo = w + o * depth;
            for (std::size_t k = 0; k < depth; ++k) {
                Vec c[parts];
                for (std::size_t q = 0; q < parts; ++q) {
                    std::memcpy(&c[q], col + k * cols + j0 + q * lanes, sizeof(Vec));
                }
                for (std::size_t r = 0; r < kRows; ++r) {
                    const float a = wo[r * depth + k];
                    for (std::size_t q = 0; q < parts; ++q) acc[r][q] += a * c[q];
                }
            }
            for (std::size_t r = 0; r < kRows; ++r) {
                for (std::size_t q = 0; q < parts; ++q) {
                    std::memcpy(out + (o + r) * cols + j0 + q * lanes, &acc[r][q], sizeof(Vec));
                }
            }
        }
    }
#endif
    // The rest: rows past the last block of kRows (all columns), columns past the last kBlock.
    for (std::size_t o = 0; o < rows; ++o) {
        const std::size_t j_from = o < whole_rows ? whole_cols : 0;
        if (j_from == cols) continue;
        float* __restrict r = out + o * cols;
        for (std::size_t k = 0; k < depth; ++k) {
            const float a = w[o * depth + k];
            const float* __restrict c = col + k * cols;
            for (std::size_t j = j_from; j < cols; ++j) r[j] += a * c[j];
        }
    }
}

// One convolution of nb samples into out [cv.out][nb][ho][wo], ReLU'd if relu.
void convolve(const Conv& cv, const float* in, std::size_t cs, std::size_t bs, std::size_t nb,
              std::size_t h, std::size_t w, std::size_t ho, std::size_t wo, float* col,
              float* stage, float* out, bool relu) {
    const std::size_t cols = nb * ho * wo;
    im2col(cv, in, cs, bs, nb, h, w, ho, wo, col, stage);
    for (std::size_t o = 0; o < cv.out; ++o) {
        std::fill(out + o * cols, out + (o + 1) * cols, cv.bias[o]);
    }
    product(cv.weight.data(), col, out, cv.out, cv.in * cv.kernel * cv.kernel, cols);
    if (relu) {
        for (std::size_t i = 0; i < cv.out * cols; ++i) out[i] = std::max(out[i], 0.0f);
    }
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

// x [C][nb][h][w] -> feat [nb][C*m*m], in torch's flatten order (c, i, j).
void pool(const float* x, std::size_t channels, std::size_t nb, std::size_t h, std::size_t w,
          std::size_t m, float* feat) {
    for (std::size_t c = 0; c < channels; ++c) {
        for (std::size_t b = 0; b < nb; ++b) {
            const float* plane = x + (c * nb + b) * h * w;
            for (std::size_t i = 0; i < m; ++i) {
                const std::size_t y0 = bin_start(i, h, m), y1 = bin_end(i, h, m);
                for (std::size_t j = 0; j < m; ++j) {
                    const std::size_t x0 = bin_start(j, w, m), x1 = bin_end(j, w, m);
                    double sum = 0.0;
                    for (std::size_t y = y0; y < y1; ++y) {
                        for (std::size_t xx = x0; xx < x1; ++xx) sum += plane[y * w + xx];
                    }
                    feat[b * channels * m * m + (c * m + i) * m + j] =
                        static_cast<float>(sum / static_cast<double>((y1 - y0) * (x1 - x0)));
                }
            }
        }
    }
}

// The buffers of a forward pass, one set per thread, kept from call to call: allocating them
// afresh costs more than a small batch's whole pass (a buffer past malloc's mmap threshold comes
// back as fresh pages, every one of them faulted in again).
struct Workspace {
    std::vector<float> buffers[11];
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

void forward(const Network& net, const float* input, std::size_t batch, std::size_t h,
             std::size_t w, float* logits, double* priors, double* values) {
    if (batch == 0) return;
    std::size_t bh = 0, bw = 0;
    backbone_size(net, h, w, bh, bw);
    const std::size_t sh = conv_size(net.stem, h), sw = conv_size(net.stem, w);
    const std::size_t chunk = std::clamp<std::size_t>(kChunkColumns / (sh * sw), 1, batch);

    // The largest activation, im2col and staging buffer of any layer, for `chunk` samples.
    std::size_t act = net.stem.out * sh * sw;
    std::size_t col = net.stem.in * net.stem.kernel * net.stem.kernel * sh * sw;
    std::size_t stage = stage_size(net.stem, h, w);
    std::size_t ch = sh, cw = sw;
    for (const Block& b : net.blocks) {
        const std::size_t h1 = conv_size(b.conv1, ch), w1 = conv_size(b.conv1, cw);
        const std::size_t h2 = conv_size(b.conv2, h1), w2 = conv_size(b.conv2, w1);
        act = std::max({act, b.conv1.out * h1 * w1, b.conv2.out * h2 * w2});
        for (const Conv* c : {&b.conv1, &b.conv2, &b.skip}) {
            if (c == &b.skip && !b.projected) continue;
            const std::size_t in_h = c == &b.conv2 ? h1 : ch, in_w = c == &b.conv2 ? w1 : cw;
            col = std::max(col, c->in * c->kernel * c->kernel * conv_size(*c, in_h) *
                                    conv_size(*c, in_w));
            stage = std::max(stage, stage_size(*c, in_h, in_w));
        }
        ch = h2;
        cw = w2;
    }
    const std::size_t actions = net.policy_out.out;
    thread_local Workspace work;
    work.next = 0;
    float* x = work.take(act * chunk);
    float* y2 = work.take(act * chunk);
    float* y1 = work.take(act * chunk);
    float* skip_out = work.take(act * chunk);
    float* cols = work.take(col * chunk);
    float* staged = work.take(stage);
    float* feat = work.take(net.feature.in * chunk);
    float* hidden = work.take(net.feature.out * chunk);
    float* head = work.take(std::max(net.policy_hidden.out, net.value_hidden.out) * chunk);
    float* out_logits = work.take(actions * chunk);
    float* value = work.take(chunk);

    for (std::size_t b0 = 0; b0 < batch; b0 += chunk) {
        const std::size_t nb = std::min(chunk, batch - b0);
        const float* in = input + b0 * net.in_channels * h * w;
        convolve(net.stem, in, h * w, net.in_channels * h * w, nb, h, w, sh, sw, cols,
                 staged, x, true);
        std::size_t channels = net.stem.out;
        ch = sh;
        cw = sw;
        for (const Block& b : net.blocks) {
            const std::size_t plane = ch * cw;
            const std::size_t h1 = conv_size(b.conv1, ch), w1 = conv_size(b.conv1, cw);
            const std::size_t h2 = conv_size(b.conv2, h1), w2 = conv_size(b.conv2, w1);
            convolve(b.conv1, x, nb * plane, plane, nb, ch, cw, h1, w1, cols,
                     staged, y1, true);
            convolve(b.conv2, y1, nb * h1 * w1, h1 * w1, nb, h1, w1, h2, w2, cols,
                     staged, y2, false);
            const float* skip = x;
            if (b.projected) {
                convolve(b.skip, x, nb * plane, plane, nb, ch, cw, h2, w2, cols,
                         staged, skip_out, false);
                skip = skip_out;
            }
            float* sum = y2;
            const std::size_t n = b.conv2.out * nb * h2 * w2;
            for (std::size_t i = 0; i < n; ++i) sum[i] = std::max(sum[i] + skip[i], 0.0f);
            std::swap(x, y2);
            ch = h2;
            cw = w2;
            channels = b.conv2.out;
        }
        pool(x, channels, nb, ch, cw, net.pool, feat);
        dense(net.feature, feat, nb, hidden, true);
        dense(net.policy_hidden, hidden, nb, head, true);
        dense(net.policy_out, head, nb, out_logits, false);
        dense(net.value_hidden, hidden, nb, head, true);
        dense(net.value_out, head, nb, value, false);

        for (std::size_t b = 0; b < nb; ++b) {
            const float* l = out_logits + b * actions;
            double* p = priors + (b0 + b) * actions;
            // torch.softmax(logits.double()): exp(l - max) / sum.
            const double top = *std::max_element(l, l + actions);
            double sum = 0.0;
            for (std::size_t a = 0; a < actions; ++a) {
                p[a] = std::exp(static_cast<double>(l[a]) - top);
                sum += p[a];
            }
            for (std::size_t a = 0; a < actions; ++a) p[a] /= sum;
            values[b0 + b] = 1.0 / (1.0 + std::exp(-static_cast<double>(value[b])));
        }
        if (logits != nullptr) {
            std::copy(out_logits, out_logits + nb * actions, logits + b0 * actions);
        }
    }
}

}  // namespace parkzero::core::net
