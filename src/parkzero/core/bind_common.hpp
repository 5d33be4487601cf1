// What every bind_*.cpp hands back or says the same way: an array's shape in an error message, and
// a collision query's counts.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "collision.hpp"

namespace parkzero::core::bind {

// As Python prints a shape tuple: (3,), (2, 3).
inline std::string shape_of(const pybind11::array& a) {
    std::string s = "(";
    for (pybind11::ssize_t i = 0; i < a.ndim(); ++i) {
        s += (i ? ", " : "") + std::to_string(a.shape(i));
    }
    return s + (a.ndim() == 1 ? ",)" : ")");
}

// (free, outside, hit, exact tests, skipped), as CollisionWorld's stats read them.
inline pybind11::tuple counts_tuple(const collision::Counts& c) {
    return pybind11::make_tuple(c.free, c.outside, c.hit, c.exact, c.skipped);
}

}  // namespace parkzero::core::bind
