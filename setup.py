"""The compiled modules; everything else is in pyproject.toml. `pip install -e .` (`make setup`)
builds them in place.

parkzero.collision._kernels: plain C on the CPython API and the buffer protocol (no numpy at build
time). parkzero._core: the C++17 planning core (src/parkzero/core/), bound with pybind11, which
the build requirements in pyproject.toml bring.
"""

from glob import glob

from pybind11.setup_helpers import Pybind11Extension
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# The compiled code must round every step as its Python reference does: no fused multiply-add
# (floating-point contraction is GCC's default wherever the target has FMA, e.g. aarch64).
_NO_CONTRACTION = {"unix": ["-ffp-contract=off"], "mingw32": ["-ffp-contract=off"],
                   "msvc": ["/fp:precise"]}  # fmt: skip


class _BuildExt(build_ext):
    def build_extensions(self) -> None:
        flags = _NO_CONTRACTION.get(self.compiler.compiler_type, [])
        for ext in self.extensions:
            ext.extra_compile_args = [*ext.extra_compile_args, *flags]
        super().build_extensions()


setup(
    ext_modules=[
        Extension("parkzero.collision._kernels", sources=["src/parkzero/collision/_kernels.c"]),
        Pybind11Extension(
            "parkzero._core",
            sources=sorted(glob("src/parkzero/core/*.cpp")),
            depends=sorted(glob("src/parkzero/core/*.hpp")),  # a header change rebuilds it
            cxx_std=17,
        ),
    ],
    cmdclass={"build_ext": _BuildExt},
)
