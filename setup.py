"""The optional compiled core of robokit.ik.solve (robokit/ik/_lm.cpp); everything else is in pyproject.toml.

It is built against the Pinocchio, Boost and Eigen of the cmeel wheels that the build environment installs
(``pin`` and ``cmeel-eigen``, see [build-system] in pyproject.toml) and needs a C++17 compiler. Its compile
definitions, include directories and C++ standard are those Pinocchio's own CMake package exports
(``cmeel.prefix/lib/cmake/pinocchio``): a small CMake project (the ``cmake`` wheel of the build
environment, or a cmake on PATH) runs ``find_package(pinocchio)`` and writes what a target linked to
``pinocchio::pinocchio_default`` is compiled with. When the headers, CMake or the compiler are missing, or
the build fails, the install goes on without the core and solve() runs its Python loop:
robokit.ik.solver.COMPILED_CORE says which one is in use and why.

The compiled step of the simulator (robokit/simulation/_step.cpp: the rigid NCP step with Coal's collision
detection) is built the same way, for a consumer of ``pinocchio::pinocchio_collision`` (which links
``coal::coal``); without it robokit.simulation.Simulator runs its Python loop
(robokit.simulation._compiled.COMPILED_STEP says which one).

The compiled DDP loop of robokit.control.solve (robokit/control/_ddp.cpp: iLQR, FDDP and box-DDP on a robot's
forward dynamics) is built as the core of ik.solve is; without it control.solve runs its Python loop
(robokit.control._compiled.COMPILED_CORE says which one).
"""

from __future__ import annotations

import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

#: What CMake reports of a target linked to @TARGET@ (one "key=a;b;c" line each); ``libraries`` lists the
#: linker files of @TARGET@ and of the Pinocchio and Coal libraries it depends on (@LIBRARIES@).
_PROBE = """\
cmake_minimum_required(VERSION 3.16)
project(robokit_lm_flags LANGUAGES CXX)
find_package(pinocchio CONFIG REQUIRED)
file(WRITE "${CMAKE_BINARY_DIR}/probe.cpp" "int probe() { return 0; }\\n")
add_library(probe OBJECT "${CMAKE_BINARY_DIR}/probe.cpp")
target_link_libraries(probe PRIVATE @TARGET@)
file(GENERATE OUTPUT "${CMAKE_BINARY_DIR}/flags.txt" CONTENT
"definitions=$<JOIN:$<TARGET_PROPERTY:probe,COMPILE_DEFINITIONS>,;>
include_directories=$<JOIN:$<TARGET_PROPERTY:probe,INCLUDE_DIRECTORIES>,;>
compile_options=$<JOIN:$<TARGET_PROPERTY:probe,COMPILE_OPTIONS>,;>
cxx_standard=${CMAKE_CXX_STANDARD}
library=$<TARGET_LINKER_FILE:@TARGET@>
libraries=@LIBRARIES@
")
"""

#: Each extension → the CMake target of Pinocchio it is compiled and linked as a consumer of, and the imported
#: targets whose libraries it links (resolved at run time from the process: ``import pinocchio`` loads them).
_TARGETS: dict[str, tuple[str, tuple[str, ...]]] = {
    "robokit.ik._lm": ("pinocchio::pinocchio_default", ("pinocchio::pinocchio_default",)),
    "robokit.simulation._step": (
        "pinocchio::pinocchio_collision",
        ("pinocchio::pinocchio_collision", "pinocchio::pinocchio_default", "coal::coal"),
    ),
    "robokit.control._ddp": ("pinocchio::pinocchio_default", ("pinocchio::pinocchio_default",)),
}


def _cmeel_prefix() -> Path | None:
    """The cmeel.prefix directory that holds Pinocchio's CMake package, if any."""
    # pip's isolated build environment is on sys.path only
    roots = [
        *sys.path,
        sysconfig.get_paths()["purelib"],
        sysconfig.get_paths()["platlib"],
        *site.getsitepackages(),
    ]
    for root in dict.fromkeys(roots):
        prefix = Path(root) / "cmeel.prefix"
        if (prefix / "lib" / "cmake" / "pinocchio" / "pinocchioConfig.cmake").is_file():
            return prefix
    return None


def _cmake() -> str | None:
    """The cmake executable: the ``cmake`` wheel's, else one on PATH."""
    try:
        import cmake  # type: ignore[import-not-found]

        exe = Path(cmake.CMAKE_BIN_DIR) / "cmake"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    return shutil.which("cmake")


def pinocchio_flags(
    prefix: Path,
    cmake: str,
    target: str = "pinocchio::pinocchio_default",
    libraries: tuple[str, ...] = ("pinocchio::pinocchio_default",),
) -> dict[str, list[str]]:
    """Compile definitions, include directories, compile options, C++ standard and library of Pinocchio's
    CMake package under ``prefix``, as CMake evaluates them for a consumer of ``target``
    (pinocchio::pinocchio_default, or pinocchio::pinocchio_collision for the simulator's step), and the linker
    files of ``libraries``.

    Raises:
        RuntimeError: CMake failed (its output in the message).
    """
    files = ";".join(f"$<TARGET_LINKER_FILE:{lib}>" for lib in libraries)
    probe = _PROBE.replace("@TARGET@", target).replace("@LIBRARIES@", files)
    with tempfile.TemporaryDirectory(prefix="robokit-lm-flags-") as tmp:
        src, build = Path(tmp) / "src", Path(tmp) / "build"
        src.mkdir()
        (src / "CMakeLists.txt").write_text(probe)
        cxx = sysconfig.get_config_var("CXX")
        command = [cmake, "-S", str(src), "-B", str(build), f"-DCMAKE_PREFIX_PATH={prefix}"]
        if cxx and shutil.which(str(cxx).split()[0]):
            command.append(f"-DCMAKE_CXX_COMPILER={str(cxx).split()[0]}")
        run = subprocess.run(command, capture_output=True, text=True, check=False)
        if run.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed:\n{run.stdout}\n{run.stderr}")
        lines = (build / "flags.txt").read_text().splitlines()
    flags = {}
    for line in lines:
        key, _, value = line.partition("=")
        flags[key] = [v for v in value.split(";") if v]
    return flags


class _BuildCore(build_ext):
    """build_ext that takes the core's flags from Pinocchio's CMake package, and skips the core (with a
    message) when that or the compilation fails."""

    def build_extension(self, ext: Extension) -> None:
        prefix, cmake = _cmeel_prefix(), _cmake()
        try:
            if prefix is None:
                raise RuntimeError("Pinocchio's CMake package (cmeel.prefix/lib/cmake/pinocchio) not found")
            if cmake is None:
                raise RuntimeError("no cmake (neither the cmake wheel nor one on PATH)")
            target, libraries = _TARGETS[ext.name]
            flags = pinocchio_flags(prefix, cmake, target, libraries)
            ext.define_macros = [
                (name, value or None) for name, _, value in (d.partition("=") for d in flags["definitions"])
            ]
            ext.include_dirs = list(dict.fromkeys(flags["include_directories"]))
            standard = (flags["cxx_standard"] or ["17"])[0]
            # -g0: without the debug information that Python's own CFLAGS ask for (24 MB instead of ~1 MB)
            ext.extra_compile_args = [f"-std=c++{standard}", "-O3", "-g0", *flags["compile_options"]]
            files = [Path(f) for f in flags["libraries"]]
            ext.library_dirs = list(dict.fromkeys(str(f.parent) for f in files))
            # resolved at run time from the process: `import pinocchio` has loaded them
            names = [f.name.removeprefix("lib").split(".")[0] for f in files]
            ext.libraries = [*names, f"boost_python{sys.version_info.major}{sys.version_info.minor}"]
            super().build_extension(ext)
        except Exception as exc:  # the core is optional: any failure leaves the Python loop
            print(f"robokit: {ext.name} is not built ({exc}); {_FALLBACK[ext.name]}", file=sys.stderr)


#: What runs without each extension.
_FALLBACK = {
    "robokit.ik._lm": "solve() will run its Python loop",
    "robokit.simulation._step": "the simulator will run its Python loop",
    "robokit.control._ddp": "control.solve will run its Python loop",
}


setup(
    ext_modules=[
        Extension("robokit.ik._lm", sources=["robokit/ik/_lm.cpp"], language="c++", optional=True),
        Extension(
            "robokit.simulation._step",
            sources=["robokit/simulation/_step.cpp"],
            language="c++",
            optional=True,
        ),
        Extension(
            "robokit.control._ddp", sources=["robokit/control/_ddp.cpp"], language="c++", optional=True
        ),
    ],
    cmdclass={"build_ext": _BuildCore},
)
