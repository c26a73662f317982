"""The optional compiled core of robokit.ik.solve (robokit/ik/_lm.cpp); everything else is in pyproject.toml.

It is built against the Pinocchio, Boost and Eigen headers of the cmeel wheels that the build environment
installs (``pin`` and ``cmeel-eigen``, see [build-system] in pyproject.toml) and needs a C++17 compiler. When
the headers or the compiler are missing the build goes on without it (``optional=True``) and solve() runs its
Python loop: robokit.ik.solver.COMPILED_CORE says which one is in use and why.
"""

from __future__ import annotations

import site
import sys
import sysconfig
from pathlib import Path

from setuptools import Extension, setup


def _cmeel_prefix() -> Path | None:
    """The cmeel.prefix directory that holds Pinocchio's and Eigen's headers, if any."""
    # pip's isolated build environment is on sys.path only
    roots = [
        *sys.path,
        sysconfig.get_paths()["purelib"],
        sysconfig.get_paths()["platlib"],
        *site.getsitepackages(),
    ]
    for root in dict.fromkeys(roots):
        prefix = Path(root) / "cmeel.prefix"
        if (prefix / "include" / "pinocchio").is_dir() and (prefix / "include" / "eigen3").is_dir():
            return prefix
    return None


def _extensions() -> list[Extension]:
    prefix = _cmeel_prefix()
    if prefix is None:
        print("robokit: Pinocchio or Eigen headers not found, robokit.ik._lm is not built", file=sys.stderr)
        return []
    return [
        Extension(
            "robokit.ik._lm",
            sources=["robokit/ik/_lm.cpp"],
            include_dirs=[str(prefix / "include"), str(prefix / "include" / "eigen3")],
            library_dirs=[str(prefix / "lib")],
            # libraries resolved at run time from the process: `import pinocchio` has loaded them
            libraries=["pinocchio_default", f"boost_python{sys.version_info.major}{sys.version_info.minor}"],
            # the compile definitions that Pinocchio's CMake package exports (lib/cmake/pinocchio)
            define_macros=[
                ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
            ],
            # no fused multiply-add: the same rounding as the Python loop (restarts lower + span u, the steps)
            extra_compile_args=["-std=c++17", "-O3", "-ffp-contract=off", "-Wno-deprecated-declarations"],
            language="c++",
            optional=True,
        )
    ]


setup(ext_modules=_extensions())
