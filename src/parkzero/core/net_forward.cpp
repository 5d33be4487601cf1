// The policy/value network's forward pass (net_forward.hpp).
//
// Activations are laid out channel-major across the batch, [C][B][H][W], so one convolution of a
// whole (chunk of a) batch is one matrix product out[O][B*H*W] = W[O][C*k*k] x col[C*k*k][B*H*W],
// its columns (im2col) gathered once, and the late, small layers still run long rows. The product
// and the linears sum over a weight index with the independent outputs innermost: that loop is
// what GCC vectorises under -ffp-contract=off without -ffast-math (a reduction it would not).

#include "net_forward.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace parkzero::core::net {

namespace {

// Columns of the stem's product a chunk of the batch holds: its im2col buffer (C*k*k rows of
// these) and activations stay in L2 while a larger batch goes through chunk by chunk.
constexpr std::size_t kChunkColumns = 2048;
// Columns of one pass of the product's inner loop: a tile of `out` rows stays in L1.
constexpr std::size_t kTileColumns = 256;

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

void check(const Conv& c) {
    if (c.in == 0 || c.out == 0 || c.kernel == 0 || c.stride == 0) {
        fail(c.name, "in/out channels, kernel and stride must be >= 1");
    }
    if (c.weight.size() != c.out * c.in * c.kernel * c.kernel) {
        fail(c.name, "weight holds " + std::to_string(c.weight.size()) + " values, not out " +
                         std::to_string(c.out) + " x in " + std::to_string(c.in) + " x " +
                         std::to_string(c.kernel) + " x " + std::to_string(c.kernel));
    }
    if (c.bias.size() != c.out) {
        fail(c.name, "bias holds " + std::to_string(c.bias.size()) + " values, not " +
                         std::to_string(c.out));
    }
    check_finite(c.weight, c.name, "weight");
    check_finite(c.bias, c.name, "bias");
}

void check(const Linear& l) {
    if (l.in == 0 || l.out == 0) fail(l.name, "in and out features must be >= 1");
    if (l.weight_t.size() != l.in * l.out) {
        fail(l.name, "weight holds " + std::to_string(l.weight_t.size()) + " values, not out " +
                         std::to_string(l.out) + " x in " + std::to_string(l.in));
    }
    if (l.bias.size() != l.out) {
        fail(l.name, "bias holds " + std::to_string(l.bias.size()) + " values, not " +
                         std::to_string(l.out));
    }
    check_finite(l.weight_t, l.name, "weight");
    check_finite(l.bias, l.name, "bias");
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

// col[(c*k + ky)*k + kx][(b*ho + oy)*wo + ox] = input (c, b) at (oy*s + ky - p, ox*s + kx - p),
// 0 in the padding. Plane (c, b) starts at in + c*cs + b*bs.
void im2col(const Conv& cv, const float* in, std::size_t cs, std::size_t bs, std::size_t nb,
            std::size_t h, std::size_t w, std::size_t ho, std::size_t wo, float* col) {
    const long k = static_cast<long>(cv.kernel), s = static_cast<long>(cv.stride),
               p = static_cast<long>(cv.padding), W = static_cast<long>(w),
               H = static_cast<long>(h), Wo = static_cast<long>(wo);
    const std::size_t cols = nb * ho * wo;
    for (std::size_t c = 0; c < cv.in; ++c) {
        for (long ky = 0; ky < k; ++ky) {
            for (long kx = 0; kx < k; ++kx) {
                float* row = col + ((c * cv.kernel + ky) * cv.kernel + kx) * cols;
                // Output columns [lo, hi) read inside the row: ox*s + kx - p in [0, W).
                const long lo = std::min(Wo, kx >= p ? 0 : (p - kx + s - 1) / s);
                const long last = W - 1 + p - kx;
                const long hi = std::max(lo, last < 0 ? 0 : std::min(Wo, last / s + 1));
                for (std::size_t b = 0; b < nb; ++b) {
                    const float* plane = in + c * cs + b * bs;
                    for (std::size_t oy = 0; oy < ho; ++oy) {
                        float* d = row + (b * ho + oy) * wo;
                        const long iy = static_cast<long>(oy) * s + ky - p;
                        if (iy < 0 || iy >= H) {
                            std::fill(d, d + wo, 0.0f);
                            continue;
                        }
                        const float* src = plane + iy * W + kx - p;
                        std::fill(d, d + lo, 0.0f);
                        for (long ox = lo; ox < hi; ++ox) d[ox] = src[ox * s];
                        std::fill(d + hi, d + Wo, 0.0f);
                    }
                }
            }
        }
    }
}

// out[o][j] += sum_k w[o][k] * col[k][j] for o < rows, j < cols, out already holding the bias.
// Four rows of out at a time share each load of col; the innermost loop runs over j, independent
// sums, so it vectorises (AVX2 where the CPU has it, SSE2 otherwise).
__attribute__((target_clones("avx2", "default"))) void product(
    const float* __restrict w, const float* __restrict col, float* __restrict out,
    std::size_t rows, std::size_t depth, std::size_t cols) {
    for (std::size_t j0 = 0; j0 < cols; j0 += kTileColumns) {
        const std::size_t n = std::min(kTileColumns, cols - j0);
        std::size_t o = 0;
        for (; o + 4 <= rows; o += 4) {
            float* __restrict r0 = out + o * cols + j0;
            float* __restrict r1 = r0 + cols;
            float* __restrict r2 = r1 + cols;
            float* __restrict r3 = r2 + cols;
            const float* w0 = w + o * depth;
            for (std::size_t k = 0; k < depth; ++k) {
                const float a0 = w0[k], a1 = w0[depth + k], a2 = w0[2 * depth + k],
                            a3 = w0[3 * depth + k];
                const float* __restrict c = col + k * cols + j0;
                for (std::size_t j = 0; j < n; ++j) {
                    const float v = c[j];
                    r0[j] += a0 * v;
                    r1[j] += a1 * v;
                    r2[j] += a2 * v;
                    r3[j] += a3 * v;
                }
            }
        }
        for (; o < rows; ++o) {
            float* __restrict r = out + o * cols + j0;
            for (std::size_t k = 0; k < depth; ++k) {
                const float a = w[o * depth + k];
                const float* __restrict c = col + k * cols + j0;
                for (std::size_t j = 0; j < n; ++j) r[j] += a * c[j];
            }
        }
    }
}

// One convolution of nb samples into out [cv.out][nb][ho][wo], ReLU'd if relu.
void convolve(const Conv& cv, const float* in, std::size_t cs, std::size_t bs, std::size_t nb,
              std::size_t h, std::size_t w, std::size_t ho, std::size_t wo, float* col,
              float* out, bool relu) {
    const std::size_t cols = nb * ho * wo;
    im2col(cv, in, cs, bs, nb, h, w, ho, wo, col);
    for (std::size_t o = 0; o < cv.out; ++o) std::fill(out + o * cols, out + (o + 1) * cols, cv.bias[o]);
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

// Scratch of one chunk: every buffer sized for the largest layer.
struct Scratch {
    std::vector<float> x, y1, y2, skip, col, feat, hidden, head, logits;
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

    // The largest activation and im2col buffer of any layer, for `chunk` samples.
    std::size_t act = net.stem.out * sh * sw, col = net.stem.in * net.stem.kernel *
                                                    net.stem.kernel * sh * sw;
    std::size_t ch = sh, cw = sw;
    for (const Block& b : net.blocks) {
        const std::size_t h1 = conv_size(b.conv1, ch), w1 = conv_size(b.conv1, cw);
        act = std::max(act, std::max(b.conv1.out, b.conv2.out) * h1 * w1);
        col = std::max(col, b.conv1.in * b.conv1.kernel * b.conv1.kernel * h1 * w1);
        const std::size_t h2 = conv_size(b.conv2, h1), w2 = conv_size(b.conv2, w1);
        col = std::max(col, b.conv2.in * b.conv2.kernel * b.conv2.kernel * h2 * w2);
        if (b.projected) col = std::max(col, b.skip.in * b.skip.kernel * b.skip.kernel * h2 * w2);
        ch = h2;
        cw = w2;
    }
    const std::size_t actions = net.policy_out.out;
    Scratch s;
    for (auto* v : {&s.x, &s.y1, &s.y2, &s.skip}) v->resize(act * chunk);
    s.col.resize(col * chunk);
    s.feat.resize(net.feature.in * chunk);
    s.hidden.resize(net.feature.out * chunk);
    s.head.resize(std::max(net.policy_hidden.out, net.value_hidden.out) * chunk);
    s.logits.resize(actions * chunk);
    std::vector<float> value(chunk);

    for (std::size_t b0 = 0; b0 < batch; b0 += chunk) {
        const std::size_t nb = std::min(chunk, batch - b0);
        const float* in = input + b0 * net.in_channels * h * w;
        convolve(net.stem, in, h * w, net.in_channels * h * w, nb, h, w, sh, sw, s.col.data(),
                 s.x.data(), true);
        std::size_t channels = net.stem.out;
        ch = sh;
        cw = sw;
        for (const Block& b : net.blocks) {
            const std::size_t plane = ch * cw;
            const std::size_t h1 = conv_size(b.conv1, ch), w1 = conv_size(b.conv1, cw);
            const std::size_t h2 = conv_size(b.conv2, h1), w2 = conv_size(b.conv2, w1);
            convolve(b.conv1, s.x.data(), nb * plane, plane, nb, ch, cw, h1, w1, s.col.data(),
                     s.y1.data(), true);
            convolve(b.conv2, s.y1.data(), nb * h1 * w1, h1 * w1, nb, h1, w1, h2, w2,
                     s.col.data(), s.y2.data(), false);
            const float* skip = s.x.data();
            if (b.projected) {
                convolve(b.skip, s.x.data(), nb * plane, plane, nb, ch, cw, h2, w2, s.col.data(),
                         s.skip.data(), false);
                skip = s.skip.data();
            }
            const std::size_t n = b.conv2.out * nb * h2 * w2;
            for (std::size_t i = 0; i < n; ++i) s.y2[i] = std::max(s.y2[i] + skip[i], 0.0f);
            std::swap(s.x, s.y2);
            ch = h2;
            cw = w2;
            channels = b.conv2.out;
        }
        pool(s.x.data(), channels, nb, ch, cw, net.pool, s.feat.data());
        dense(net.feature, s.feat.data(), nb, s.hidden.data(), true);
        dense(net.policy_hidden, s.hidden.data(), nb, s.head.data(), true);
        dense(net.policy_out, s.head.data(), nb, s.logits.data(), false);
        dense(net.value_hidden, s.hidden.data(), nb, s.head.data(), true);
        dense(net.value_out, s.head.data(), nb, value.data(), false);

        for (std::size_t b = 0; b < nb; ++b) {
            const float* l = s.logits.data() + b * actions;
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
            std::copy(s.logits.begin(), s.logits.begin() + nb * actions,
                      logits + b0 * actions);
        }
    }
}

}  // namespace parkzero::core::net
