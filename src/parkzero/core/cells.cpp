#include "cells.hpp"

#include <cmath>

#include "angles.hpp"

namespace parkzero::core::cells {
namespace {

std::int64_t keys_of(double x, double y, double yaw, double xy_m, std::int64_t nyaw) {
    // 21 bits a coordinate: +-1e6 cells, +-25 km on the finest grid.
    const auto ix = static_cast<std::int64_t>(std::floor(x / xy_m)) + (std::int64_t{1} << 20);
    const auto iy = static_cast<std::int64_t>(std::floor(y / xy_m)) + (std::int64_t{1} << 20);
    const double turns = py_mod(yaw, kTwoPi) / kTwoPi * static_cast<double>(nyaw);
    const std::int64_t iyaw = static_cast<std::int64_t>(std::floor(turns)) % nyaw;
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(ix) << 42) |
                                     (static_cast<std::uint64_t>(iy) << 21)) |
           iyaw;
}

}  // namespace

std::int64_t cell_key(const Discretisation& cells, const double* pose, double gear, bool tight) {
    auto with_gear = [&](std::int64_t key) {
        return cells.key_by_gear ? key * 2 + (gear > 0 ? 1 : 0) : key;
    };
    if (tight && cells.tight_factor != 1) {
        const double f = static_cast<double>(cells.tight_factor);
        return -1 - with_gear(keys_of(pose[0], pose[1], pose[2], cells.xy_m / f,
                                      cells.num_yaw_bins * cells.tight_factor));
    }
    return with_gear(keys_of(pose[0], pose[1], pose[2], cells.xy_m, cells.num_yaw_bins));
}

}  // namespace parkzero::core::cells
