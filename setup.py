"""The optional C kernels (meshcheck/core/ckernels/); everything else is in pyproject.toml.

The extension needs only a C compiler and the Python headers (no numpy at build time). It is
optional: without a compiler the install still succeeds and meshcheck runs the numpy path,
with the same answers. A binary wheel must hold it:
MESHCHECK_REQUIRE_C=1 (set by cibuildwheel, see pyproject.toml) makes a failed compile an
error instead.
"""

import os
import sys

from setuptools import Extension, setup

#: the kernels by domain (module.c holds the method table and the init); one shared header of
#: argument checks (kernel_args.h) and one of the kernels' declarations (kernels.h)
KERNEL_SOURCES = ("module", "mesh", "crossings", "thickness")

# -ffp-contract=off: no fused multiply-adds, so products and sums round as numpy's do
FLAGS = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off"]

setup(
    ext_modules=[
        Extension(
            "meshcheck.core._ckernels",
            [f"meshcheck/core/ckernels/{name}.c" for name in KERNEL_SOURCES],
            depends=["meshcheck/core/ckernels/kernel_args.h", "meshcheck/core/ckernels/kernels.h"],
            extra_compile_args=FLAGS,
            optional=os.environ.get("MESHCHECK_REQUIRE_C") != "1",
        )
    ]
)
