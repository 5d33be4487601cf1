"""The compiled module; everything else is in pyproject.toml. `pip install -e .` (`make setup`)
builds it in place.

parkzero._core: the C++17 planning core (src/parkzero/core/: paths, collision, distance field),
bound with pybind11, which the build requirements in pyproject.toml bring.
"""

from glob import glob

from pybind11.setup_helpers import Pybind11Extension
from setuptools import setup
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
        Pybind11Extension(
            "parkzero._core",
            sources=sorted(glob("src/parkzero/core/*.cpp")),
            depends=sorted(glob("src/parkzero/core/*.hpp")),  # a header change rebuilds it
            cxx_std=17,
        ),
    ],
    cmdclass={"build_ext": _BuildExt},
)
