"""Builds the Python module through CMake for `pip install --no-build-isolation .`.

The extension _sphstream is the CMake target of python/CMakeLists.txt; this only runs CMake and
copies the built module into the wheel beside python/sphstream/*.py. With SPHSTREAM_BUILD_DIR
set to a configured build tree (scripts/test.sh: build/), it builds that tree's target instead
of configuring a fresh one, so an existing build is not compiled twice.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.environ.get("SPHSTREAM_BUILD_DIR")
        if build_dir:
            build_dir = Path(build_dir).resolve()
        else:
            build_dir = Path(self.build_temp).resolve() / "cmake"
            subprocess.check_call(["cmake", "-S", str(ROOT), "-B", str(build_dir),
                                   "-DCMAKE_BUILD_TYPE=Release", "-DSPHSTREAM_BUILD_TESTS=OFF",
                                   "-DSPHSTREAM_BUILD_BENCH=OFF",
                                   f"-DPython3_EXECUTABLE={sys.executable}"])
        jobs = str(os.cpu_count() or 2)
        subprocess.check_call(["cmake", "--build", str(build_dir), "--target", "_sphstream",
                               "-j", jobs])
        built = sorted((build_dir / "python" / "sphstream").glob("_sphstream*.so"))
        if not built:
            raise RuntimeError(f"{build_dir}: CMake built no _sphstream module "
                               "(is pybind11-dev installed?)")
        dest = Path(self.get_ext_fullpath(ext.name))
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(built[-1], dest)


setup(
    packages=["sphstream"],
    package_dir={"": "python"},
    ext_modules=[Extension("sphstream._sphstream", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
)
