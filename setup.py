"""Builds cpdip's Python extension (cpdip._cpdip) with CMake for `pip install .`.

The CMake build directory is build/pip (a full build of the library and the
module, Release), or CPDIP_CMAKE_BUILD_DIR when set: scripts/python.sh points
it at build/, which the README's commands have already built, so that nothing
is compiled twice. CMake finds the interpreter this runs under (the virtual
environment's base Python), pybind11 (Debian's pybind11-dev) and the
library's Debian packages (scripts/deps.sh)."""

import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.environ.get("CPDIP_CMAKE_BUILD_DIR") or os.path.join(HERE, "build", "pip")
        build_dir = os.path.abspath(build_dir)
        # the interpreter the environment was made from: the one whose headers
        # and extension suffix the module needs (a venv's python is a link to it)
        python = getattr(sys, "_base_executable", None) or sys.executable
        if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
            generator = ["-G", "Ninja"] if shutil.which("ninja") else []
            subprocess.run(["cmake", *generator, "-S", HERE, "-B", build_dir,
                            "-DCMAKE_BUILD_TYPE=Release", "-DCPDIP_PYTHON=ON",
                            "-DCPDIP_BUILD_TESTS=OFF", "-DCPDIP_BUILD_BENCH=OFF",
                            "-DCPDIP_PACKAGE_TEST=OFF", f"-DPython_EXECUTABLE={python}"],
                           check=True)
        subprocess.run(["cmake", "--build", build_dir, "--target", "cpdip_python", "-j",
                        os.environ.get("CPDIP_JOBS", "2")], check=True)
        built = os.path.join(build_dir, "python", "cpdip")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        suffix = os.path.basename(target)[len("_cpdip"):]
        source = os.path.join(built, "_cpdip" + suffix)
        if not os.path.exists(source):
            sys.exit(f"setup.py: CMake built no {source}: is {build_dir} configured for "
                     f"{python} with the Python module (CPDIP_PYTHON)?")
        shutil.copyfile(source, target)


os.makedirs(os.path.join(HERE, "build", "setuptools"), exist_ok=True)
setup(
    ext_modules=[CMakeExtension("cpdip._cpdip")],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": os.path.join("build", "setuptools")},
             "egg_info": {"egg_base": os.path.join("build", "setuptools")}},
)
