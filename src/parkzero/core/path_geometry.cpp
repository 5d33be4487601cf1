#include "path_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace parkzero::core::paths {

std::vector<double> gears_from_geometry(const std::vector<double>& poses) {
    const std::size_t k = poses.size() / 3;
    std::vector<double> out;
    out.reserve(4 * k);
    for (std::size_t i = 0; i < k; ++i) {
        const double* p = &poses[3 * i];
        if (i > 0 && !(std::hypot(p[0] - p[-3], p[1] - p[-2]) > 1e-9)) continue;
        out.insert(out.end(), {p[0], p[1], p[2], 1.0});
    }
    const std::size_t m = out.size() / 4;
    for (std::size_t i = 1; i < m; ++i) {
        const double* a = &out[4 * (i - 1)];
        const double along = (out[4 * i] - a[0]) * std::cos(a[2]) +
                             (out[4 * i + 1] - a[1]) * std::sin(a[2]);
        out[4 * i + 3] = along >= 0 ? 1.0 : -1.0;
    }
    if (m >= 2) out[3] = out[7];
    return out;
}

std::vector<double> reverse_path(const std::vector<double>& path) {
    const std::size_t k = path.size() / 4;
    std::vector<double> out(path.size());
    for (std::size_t i = 0; i < k; ++i) std::copy_n(&path[4 * (k - 1 - i)], 4, &out[4 * i]);
    if (k >= 2) {
        for (std::size_t i = 1; i < k; ++i) out[4 * i + 3] = -path[4 * (k - i) + 3];
        out[3] = out[7];
    }
    return out;
}

}  // namespace parkzero::core::paths
