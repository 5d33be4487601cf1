// parkzero._core's policy/value network (net_forward.hpp): PolicyValueNetwork, built by
// parkzero.learning.export from a trained model's weights and run by NetworkEvaluator. The
// weights are checked here once, with errors that name the layer; a forward pass runs without the
// GIL.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "bind_common.hpp"
#include "net_forward.hpp"

namespace py = pybind11;
namespace net = parkzero::core::net;

namespace {

using parkzero::core::bind::shape_of;

using Floats = py::array_t<float, py::array::c_style | py::array::forcecast>;

// layer's `what` as a float32 array of ndim dimensions.
Floats weights(const py::handle& obj, const std::string& layer, const char* what,
               py::ssize_t ndim) {
    Floats a = Floats::ensure(obj);
    if (!a) {
        PyErr_Clear();
        throw py::type_error(layer + ": " + what + " must be an array of floats");
    }
    if (a.ndim() != ndim) {
        throw py::value_error(layer + ": " + what + " must have " + std::to_string(ndim) +
                              " dimensions, got shape " + shape_of(a));
    }
    return a;
}

py::tuple tuple_of(const py::handle& obj, std::size_t size, const std::string& layer,
                   const char* layout) {
    if (!py::isinstance<py::tuple>(obj) || py::len(obj) != size) {
        throw py::value_error(layer + " must be a tuple " + layout);
    }
    return py::reinterpret_borrow<py::tuple>(obj);
}

std::size_t count(const py::handle& obj, const std::string& layer, const char* what,
                  py::ssize_t minimum) {
    const auto v = obj.cast<py::ssize_t>();
    if (v < minimum) {
        throw py::value_error(layer + ": " + what + " must be >= " + std::to_string(minimum) +
                              ", got " + std::to_string(v));
    }
    return static_cast<std::size_t>(v);
}

// (weight [out, in, k, k], bias [out], stride, padding)
net::Conv conv_of(const py::handle& obj, const std::string& name) {
    const py::tuple t =
        tuple_of(obj, 4, name, "(weight [out, in, k, k], bias [out], stride, padding)");
    const Floats w = weights(t[0], name, "weight", 4);
    const Floats b = weights(t[1], name, "bias", 1);
    if (w.shape(2) != w.shape(3)) {
        throw py::value_error(name + ": weight must have a square kernel, got shape " +
                              shape_of(w));
    }
    net::Conv c;
    c.name = name;
    c.out = static_cast<std::size_t>(w.shape(0));
    c.in = static_cast<std::size_t>(w.shape(1));
    c.kernel = static_cast<std::size_t>(w.shape(2));
    c.stride = count(t[2], name, "stride", 1);
    c.padding = count(t[3], name, "padding", 0);
    c.weight.assign(w.data(), w.data() + w.size());
    c.bias.assign(b.data(), b.data() + b.size());
    return c;
}

// (weight [out, in], bias [out]), stored transposed.
net::Linear linear_of(const py::handle& obj, const std::string& name) {
    const py::tuple t = tuple_of(obj, 2, name, "(weight [out, in], bias [out])");
    const Floats w = weights(t[0], name, "weight", 2);
    const Floats b = weights(t[1], name, "bias", 1);
    net::Linear l;
    l.name = name;
    l.out = static_cast<std::size_t>(w.shape(0));
    l.in = static_cast<std::size_t>(w.shape(1));
    l.weight_t.resize(l.in * l.out);
    for (std::size_t o = 0; o < l.out; ++o) {
        for (std::size_t i = 0; i < l.in; ++i) l.weight_t[i * l.out + o] = w.data()[o * l.in + i];
    }
    l.bias.assign(b.data(), b.data() + b.size());
    return l;
}

net::Network network_of(py::ssize_t in_channels, const py::handle& stem, const py::list& blocks,
                        py::ssize_t pool_size, const py::handle& feature,
                        const py::handle& policy_hidden, const py::handle& policy_out,
                        const py::handle& value_hidden, const py::handle& value_out) {
    net::Network n;
    n.in_channels = count(py::int_(in_channels), "input", "in_channels", 1);
    n.stem = conv_of(stem, "stem");
    for (std::size_t i = 0; i < blocks.size(); ++i) {
        const std::string name = "blocks." + std::to_string(i);
        const py::tuple t = tuple_of(blocks[i], 3, name, "(conv1, conv2, skip conv or None)");
        net::Block b;
        b.conv1 = conv_of(t[0], name + ".conv1");
        b.conv2 = conv_of(t[1], name + ".conv2");
        b.projected = !t[2].is_none();
        if (b.projected) b.skip = conv_of(t[2], name + ".skip");
        n.blocks.push_back(std::move(b));
    }
    n.pool = count(py::int_(pool_size), "pool", "pool_size", 1);
    n.feature = linear_of(feature, "feature");
    n.policy_hidden = linear_of(policy_hidden, "policy_head.0");
    n.policy_out = linear_of(policy_out, "policy_head.2");
    n.value_hidden = linear_of(value_hidden, "value_head.0");
    n.value_out = linear_of(value_out, "value_head.2");
    try {
        net::validate(n);
        net::pack(n);
    } catch (const std::invalid_argument& err) {
        throw py::value_error(err.what());
    }
    return n;
}

// An output array: the caller's (checked: dtype, shape, C order, writeable) or a new one.
template <typename T>
py::array_t<T> output(const py::object& given, const char* name, std::vector<py::ssize_t> shape) {
    if (given.is_none()) return py::array_t<T>(shape);
    auto* raw = given.ptr();
    if (!py::isinstance<py::array>(given) ||
        !py::reinterpret_borrow<py::array>(raw).dtype().is(py::dtype::of<T>())) {
        throw py::type_error(std::string(name) + " must be a " +
                             py::str(py::dtype::of<T>()).cast<std::string>() + " array");
    }
    auto a = py::reinterpret_borrow<py::array_t<T>>(raw);
    bool same = a.ndim() == static_cast<py::ssize_t>(shape.size());
    for (std::size_t i = 0; same && i < shape.size(); ++i) same = a.shape(i) == shape[i];
    if (!same) {
        throw py::value_error(std::string(name) + " must have shape " +
                              shape_of(py::array_t<T>(shape)) + ", got " + shape_of(a));
    }
    if (!(a.flags() & py::array::c_style) || !a.writeable()) {
        throw py::value_error(std::string(name) + " must be C-contiguous and writeable");
    }
    return a;
}

py::tuple forward(const net::Network& n, const py::array& features, const py::object& priors,
                  const py::object& values, const py::object& logits) {
    // The renderer's buffer is read in place: a wrong one is an error, not a silent copy.
    if (!features.dtype().is(py::dtype::of<float>())) {
        throw py::type_error("features must be a float32 array, got dtype " +
                             py::str(features.dtype()).cast<std::string>());
    }
    if (features.ndim() != 4 || features.shape(1) != static_cast<py::ssize_t>(n.in_channels) ||
        features.shape(2) < 1 || features.shape(3) < 1) {
        throw py::value_error("features must have shape [B, " + std::to_string(n.in_channels) +
                              ", H, W], got " + shape_of(features));
    }
    if (!(features.flags() & py::array::c_style)) {
        throw py::value_error("features must be C-contiguous");
    }
    const py::ssize_t b = features.shape(0);
    const auto a = static_cast<py::ssize_t>(n.policy_out.out);
    const auto h = static_cast<std::size_t>(features.shape(2));
    const auto w = static_cast<std::size_t>(features.shape(3));
    std::size_t bh = 0, bw = 0;
    try {
        net::backbone_size(n, h, w, bh, bw);
    } catch (const std::invalid_argument& err) {
        throw py::value_error(err.what());
    }
    auto p = output<double>(priors, "priors", {b, a});
    auto v = output<double>(values, "values", {b});
    py::array_t<float> l;
    float* lp = nullptr;
    if (!logits.is_none()) {
        l = output<float>(logits, "logits", {b, a});
        lp = l.mutable_data();
    }
    const auto* x = static_cast<const float*>(features.data());
    double* pp = p.mutable_data();
    double* vp = v.mutable_data();
    {
        py::gil_scoped_release release;
        net::forward(n, x, static_cast<std::size_t>(b), h, w, lp, pp, vp);
    }
    return py::make_tuple(p, v);
}

}  // namespace

void bind_net(py::module_& m) {
    // Held by shared_ptr: a search's core leaf evaluator (LeafEvaluator.network) shares it.
    py::class_<net::Network, std::shared_ptr<net::Network>>(m, "PolicyValueNetwork",
                             "parkzero.learning.net.PolicyValueNet's forward pass from exported "
                             "weights (parkzero.learning.export), batch norm folded in.")
        .def(py::init(&network_of), py::arg("in_channels"), py::arg("stem"), py::arg("blocks"),
             py::arg("pool_size"), py::arg("feature"), py::arg("policy_hidden"),
             py::arg("policy_out"), py::arg("value_hidden"), py::arg("value_out"))
        .def_property_readonly("in_channels", [](const net::Network& n) { return n.in_channels; })
        .def_property_readonly("num_actions",
                               [](const net::Network& n) { return n.policy_out.out; })
        .def("forward", &forward, py::arg("features"), py::arg("priors") = py::none(),
             py::arg("values") = py::none(), py::arg("logits") = py::none(),
             "(priors float64 [B, A], values float64 [B]) of features float32 [B, C, H, W]: "
             "softmax priors and sigmoid values, written into the given arrays where passed; "
             "logits (float32 [B, A]) too where passed.");
}
