"""The one compiled module, parkzero.collision._kernels; everything else is in pyproject.toml.

Plain C on the CPython API and the buffer protocol: a C compiler and the Python headers suffice
(no numpy at build time). `pip install -e .` (`make setup`) builds it in place.
"""

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# The kernel must round every step as its numpy reference does: no fused multiply-add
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
        Extension("parkzero.collision._kernels", sources=["src/parkzero/collision/_kernels.c"])
    ],
    cmdclass={"build_ext": _BuildExt},
)
