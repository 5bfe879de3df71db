"""Build the compiled closed loop (orthosis_cli/sim/_kernel.c); everything else is in pyproject.toml."""

import platform
import sys

from setuptools import Extension, setup

# x86-64 Linux (glibc): also the 4- and 8-lane builds, which call glibc's vector maths (libmvec) and are
# chosen at run time by what the CPU supports; elsewhere the portable one-lane build alone
lanes = sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")

setup(
    ext_modules=[
        Extension(
            "orthosis_cli.sim._kernel",
            sources=["orthosis_cli/sim/_kernel.c"],
            depends=["orthosis_cli/sim/_kernel_lanes.h"],
            # IEEE arithmetic as written: no fast-math, and no fused multiply-adds, so that a result does not
            # depend on the instruction set the library was built for
            extra_compile_args=["-O3", "-ffp-contract=off", "-fno-math-errno"],
            define_macros=[("ORTHOSIS_LIBMVEC", "1")] if lanes else [],
            libraries=(["mvec", "m"] if lanes else ["m"]),
        )
    ]
)
