"""The optional C kernels (meshcheck/core/_ckernels.c); everything else is in pyproject.toml.

The extension needs only a C compiler and the Python headers (no numpy at build time). It is
optional: without a compiler the install still succeeds and meshcheck runs the numpy path,
with the same answers. A binary wheel must hold it:
MESHCHECK_REQUIRE_C=1 (set by cibuildwheel, see pyproject.toml) makes a failed compile an
error instead.
"""

import os
import sys

from setuptools import Extension, setup

# -ffp-contract=off: no fused multiply-adds, so products and sums round as numpy's do
FLAGS = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off"]

setup(
    ext_modules=[
        Extension(
            "meshcheck.core._ckernels",
            ["meshcheck/core/_ckernels.c"],
            extra_compile_args=FLAGS,
            optional=os.environ.get("MESHCHECK_REQUIRE_C") != "1",
        )
    ]
)
