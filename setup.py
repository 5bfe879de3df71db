"""Build the compiled closed loop (orthosis_cli/sim/_kernel.c); everything else is in pyproject.toml."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "orthosis_cli.sim._kernel",
            sources=["orthosis_cli/sim/_kernel.c"],
            # IEEE arithmetic as written: no fast-math, and no fused multiply-adds, so that results do not
            # depend on the CPU the library was built for
            extra_compile_args=["-O3", "-ffp-contract=off", "-fno-math-errno"],
            libraries=["m"],
        )
    ]
)
