"""Which specialisations an edit of one source file recompiles (issue 12, item 6).

    python tests/benchmarks/specialisation_files.py [--files equations/euler.py ...]

Builds the components of every combination of the built-in plugins as a run does
(scheme, integrator, particle kernels, the MLS fit), in 1D and 2D, with every geometry
and motion of V&BM, without compiling anything, and prints how many distinct
specialisations (compiled modules) exist and, for each file asked for, how many have it
in their key: an edit of that file recompiles those and leaves the others cached. The
specialisations a scheme makes on first use (initial volumes, divergence diagnostic,
geometry quality) are not built here.
"""

from __future__ import annotations

import argparse
import itertools
import os
from pathlib import Path

from sphfv.core import specialise
from sphfv.core.errors import ConfigError
from sphfv.core.interfaces import Domain
from sphfv.core.particles import ParticleKernels
from sphfv.core.registry import default_registry

ROOT = Path(specialise.__file__).resolve().parents[1]
FILES = ["equations/euler.py", "equations/tait.py", "equations/glm_mhd.py",
         "plugins/riemann.py", "plugins/kernels.py", "plugins/schemes/vila.py",
         "plugins/schemes/standard_sph.py", "reconstructions/mls_weno.py",
         "reconstructions/first_order.py", "core/pairs.py", "core/scratch.py",
         "timesteppers/space_time.py"]


def build_all() -> int:
    """Build every combination; returns how many were accepted."""
    registry = default_registry()
    get = registry.get
    built = 0
    variants = [("standard-sph", {})] + [
        ("vila", {"geometry": geometry, "motion": motion})
        for geometry in ("kernel", "closed") for motion in ("lagrangian", "eulerian", "shifted")]
    for equation_name, dimension, (scheme_name, scheme_values), reconstruction_name, \
            integrator_name in itertools.product(
                registry.names("equation"), (1, 2), variants, registry.names("reconstruction"),
                registry.names("integrator")):
        try:
            equation_class = get("equation", equation_name)
            equation = equation_class(None, dimension)
            reconstruction = get("reconstruction", reconstruction_name)()
            domain = Domain(dimension, None, None, (False,) * dimension)
            scheme_class = get("scheme", scheme_name)
            scheme = scheme_class(
                scheme_class.Parameters(**scheme_values), equation=equation,
                kernel=get("kernel", "cubic-spline")(), riemann=get("riemann", "rusanov")(),
                reconstruction=reconstruction, boundary=get("boundary", "free")(None, domain),
                dimension=dimension)
            get("integrator", integrator_name)().prepare(scheme)
            ParticleKernels(equation)
            if hasattr(reconstruction, "fit_module"):
                reconstruction.fit_module(dimension)
        except (ConfigError, ValueError, TypeError, NotImplementedError):
            continue                        # a combination the plugins refuse
        built += 1
    return built


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", nargs="*", default=FILES,
                        help="paths relative to the package root")
    arguments = parser.parse_args()
    built = build_all()
    modules = list(specialise._modules.values())
    print(f"{built} combinations, {len(modules)} specialisations")
    for name in arguments.files:
        path = os.path.realpath(ROOT / name)
        using = [m for m in modules if path in {os.path.realpath(f) for f in m.__key_files__}]
        templates = sorted({m.__name__.split(".")[1].rsplit("_", 1)[0] for m in using})
        print(f"{name:34s} {len(using):3d}  {', '.join(templates)}")


if __name__ == "__main__":
    main()
