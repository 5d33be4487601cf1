"""The package layout and the one compiled module; the metadata is in pyproject.toml.

The layout: the code under src/, and the Hydra configs, which stay at the repository root in
conf/, as the package parkzero.conf. A wheel carries them inside parkzero/, an editable install
maps the import to conf/ itself, and both find them by importing it (cli.config.conf_dir).

The compiled module, parkzero._core: the C++17 planning core (src/parkzero/core/), bound with
pybind11, which the build requirements in pyproject.toml bring. `pip install -e .` (`make setup`)
builds it in place, `pip install .` into the wheel.
"""

from glob import glob

from pybind11.setup_helpers import Pybind11Extension
from setuptools import find_namespace_packages, setup
from setuptools.command.build_ext import build_ext

# The compiled code must round every step as its Python reference does: no fused multiply-add
# (floating-point contraction is GCC's default wherever the target has FMA, e.g. aarch64). The one
# exception is the network's convolution, whose oracle is torch to 1e-5: it turns contraction back
# on for itself alone (core/net_forward.cpp).
_NO_CONTRACTION = {"unix": ["-ffp-contract=off"], "mingw32": ["-ffp-contract=off"],
                   "msvc": ["/fp:precise"]}  # fmt: skip


class _BuildExt(build_ext):
    def build_extensions(self) -> None:
        flags = _NO_CONTRACTION.get(self.compiler.compiler_type, [])
        for ext in self.extensions:
            ext.extra_compile_args = [*ext.extra_compile_args, *flags]
        super().build_extensions()


# Folders of data (src/parkzero/models/, conf/'s config groups planner/, train/, ...) are listed as
# namespace packages, as setuptools expects of any folder whose files it ships.
_NOT_PACKAGES = ["__pycache__", "*.__pycache__"]
CONF_PACKAGES = [
    "parkzero.conf",
    *(f"parkzero.conf.{group}" for group in find_namespace_packages("conf", exclude=_NOT_PACKAGES)),
]

setup(
    packages=[*find_namespace_packages("src", exclude=_NOT_PACKAGES), *CONF_PACKAGES],
    package_dir={"": "src", "parkzero.conf": "conf"},
    package_data={
        "parkzero": ["py.typed"],
        "parkzero.models": ["*"],
        **{package: ["*.yaml"] for package in CONF_PACKAGES},
    },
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
