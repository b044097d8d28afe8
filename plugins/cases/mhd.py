r"""MHD cases (paper section 3.3, NOTES.md's MHD section) for the ``glm-mhd`` equation.

- ``brio-wu`` (Brio & Wu 1988; not in the paper, the usual first MHD check): x in [0, 1],
  (rho, p, By) = (1, 1, 1) | (0.125, 0.1, -1) at x = 1/2, Bx = 0.75, gamma = 2,
  Heaviside–Lorentz units, t = 0.1, free ends.
- ``alfven-wave``: a circularly polarised Alfvén wave along x on the periodic unit
  interval, rho = 1, p = 0.1, B = (1, a sin 2 pi x, a cos 2 pi x),
  v = (0, -a sin 2 pi x, -a cos 2 pi x) (HL units): an exact nonlinear solution that
  travels at the Alfvén speed Bx / sqrt(rho) = 1 unchanged, for any amplitude a
  (Tóth 2000, section 6.1, in 1D). Particles move only across x, so the reference at a
  particle is the initial profile shifted by t.
- ``alfven-wave-3d`` (beyond the paper): the same wave along the diagonal of the
  periodic unit cube, phase ``2 pi (x + y + z - sqrt(3) t)``, one period by
  ``t_end = 1/sqrt(3)``.
- ``mhd-rotor`` (eq. 54, Balsara & Spicer 1999): rho = 10 and angular velocity 10 for
  r <= 0.1, rho = 1 at rest outside, p = 1, B = (2.5, 0, 0) in the Gaussian units of
  eq. (52), gamma = 1.4, t = 0.25, on the ring lattice of radius 0.6 with a free edge
  (the paper's 544,357 "equidistant particles placed with radial symmetry"). The paper
  prints no taper; we use Balsara & Spicer's linear one between r = 0.1 and 0.115
  (``f = (0.115 - r)/0.015``, ``rho = 1 + 9 f``, velocity scaled by f), which keeps
  the initial discontinuity resolvable; ``taper = false`` gives eq. (54) literally.
- ``orszag-tang`` (the standard non-relativistic form, NOTES.md): periodic [0, 2 pi]^2,
  gamma = 5/3, rho = gamma^2, p = gamma, v = (-sin y, sin x), B = (-sin y, sin 2x) in
  Heaviside–Lorentz units, compared at t = 0.5, 1, 1.5, 2.
- ``orszag-tang-paper``: eq. (55) as we read its garbled text,
  (rho, u, v, p, Bx, By) = (1, -sin y, sin x, 1, -B0 sin y, B0 sin 2x), w = Bz = 0,
  gamma = 4/3 (the relativistic variant of Zanotti et al. 2015 that the paper follows),
  B0 = 1 in Heaviside–Lorentz units (the paper does not give B0).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ...core.errors import ConfigError
from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles, PluginParameters
from .blast_waves import DISC_FILL, ring_lattice


def _require_mhd(case: str, equation) -> None:
    if equation.name != "glm-mhd":
        raise ConfigError(f"case {case} needs [equation] name = 'glm-mhd', not {equation.name!r}")


def _state(count: int, **given) -> dict[str, np.ndarray | float]:
    """All nine primitive fields, zero unless given."""
    names = ("rho", "vx", "vy", "vz", "p", "Bx", "By", "Bz", "psi")
    return {name: given.get(name, 0.0) for name in names}


def _lattice(dx: float, length: float, dimension: int):
    count = int(round(length / dx))
    width = length / count
    axis = (np.arange(count) + 0.5) * width
    grid = np.stack(np.meshgrid(*([axis] * dimension), indexing="ij"), -1).reshape(-1, dimension)
    return grid, np.full(grid.shape[0], width ** dimension)


class BrioWu(Case):
    """Brio–Wu MHD shock tube: the five waves of ideal MHD, gamma = 2, t = 0.1."""

    name = "brio-wu"
    dimension = 1

    def extent(self):
        """The unit interval the lattice fills (for the size check)."""
        return (1.0,)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 1.0 / 400},
                "equation": {"name": "glm-mhd", "gamma": 2.0, "units": "heaviside-lorentz"},
                "integrator": {"t_end": 0.1}}

    def particles(self, equation):
        _require_mhd(self.name, equation)
        positions, volumes = _lattice(self.dx, 1.0, 1)
        left = positions[:, 0] < 0.5
        return InitialParticles(positions, volumes, _state(
            positions.shape[0], rho=np.where(left, 1.0, 0.125), p=np.where(left, 1.0, 0.1),
            Bx=0.75, By=np.where(left, 1.0, -1.0)))

    def reference(self, equation, time, positions):
        from ..reference.mhd_1d import brio_wu_reference

        return brio_wu_reference(float(time), float(equation.parameters.gamma),
                                 positions[:, 0])


class AlfvenWave(Case):
    """Circularly polarised Alfvén wave along x: exact, travels at speed 1 unchanged."""

    name = "alfven-wave"
    dimension = 1

    class Parameters(PluginParameters):
        amplitude: float = Field(0.1, gt=0.0, description="a: transverse B and v amplitude")

    def extent(self):
        """The periodic unit interval, or cube (for the size check)."""
        return (1.0,) * self.dimension

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 1.0 / 64},
                "equation": {"name": "glm-mhd", "gamma": 5.0 / 3.0,
                             "units": "heaviside-lorentz"},
                "integrator": {"t_end": 1.0},
                "domain": {"periodic": True, "lower": [0.0], "upper": [1.0]}}

    def _profile(self, positions, time=0.0):
        a = self.parameters.amplitude
        phase = 2.0 * np.pi * (positions[:, 0] - time)
        return _state(positions.shape[0], rho=1.0, p=0.1, Bx=1.0, By=a * np.sin(phase),
                      Bz=a * np.cos(phase), vy=-a * np.sin(phase), vz=-a * np.cos(phase))

    def particles(self, equation):
        _require_mhd(self.name, equation)
        if equation.parameters.units != "heaviside-lorentz":
            raise ConfigError(f"case {self.name} is written in Heaviside-Lorentz units")
        positions, volumes = _lattice(self.dx, 1.0, self.dimension)
        return InitialParticles(positions, volumes, self._profile(positions))

    def reference(self, equation, time, positions):
        profile = self._profile(positions, time)
        return {k: np.broadcast_to(v, positions.shape[:1]) for k, v in profile.items()}


# The 3D wave's frame: n along the cube's diagonal, e1 and e2 across it (n = e1 x e2).
DIAGONAL = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
ACROSS = (np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0), np.array([1.0, 1.0, -2.0]) / np.sqrt(6.0))


class AlfvenWave3D(AlfvenWave):
    """Circularly polarised Alfvén wave along the diagonal of the periodic unit cube."""

    name = "alfven-wave-3d"
    dimension = 3

    @classmethod
    def defaults(cls):
        defaults = super().defaults()
        # 32^3 particles; the wavelength 1/sqrt(3) spans 18 spacings.
        defaults["case"]["dx"] = 1.0 / 32
        defaults["integrator"]["t_end"] = 1.0 / np.sqrt(3.0)
        defaults["domain"].update(lower=[0.0] * 3, upper=[1.0] * 3)
        return defaults

    def _profile(self, positions, time=0.0):
        """The wave of ``alfven-wave`` with x replaced by the distance along the
        diagonal: phase ``2 pi (x + y + z - sqrt(3) t)`` (wave vector 2 pi (1, 1, 1),
        so the cube is periodic for it), B = n + a (sin e1 + cos e2), v = -a (sin e1 +
        cos e2); v is normal to n, so a particle keeps its phase and the reference at
        its position is exact."""
        a = self.parameters.amplitude
        phase = 2.0 * np.pi * (positions.sum(axis=1) - np.sqrt(3.0) * time)
        across = np.sin(phase)[:, None] * ACROSS[0] + np.cos(phase)[:, None] * ACROSS[1]
        field = DIAGONAL + a * across
        velocity = -a * across
        return _state(positions.shape[0], rho=1.0, p=0.1,
                      **{f"B{c}": field[:, k] for k, c in enumerate("xyz")},
                      **{f"v{c}": velocity[:, k] for k, c in enumerate("xyz")})


class MHDRotor(Case):
    """MHD rotor (eq. 54): a dense disc spinning in a magnetised gas at rest, t = 0.25."""

    name = "mhd-rotor"
    dimension = 2

    class Parameters(PluginParameters):
        taper: bool = Field(True, description="Balsara & Spicer's linear taper on "
                                              "0.1 < r < 0.115 (not printed in the paper)")
        radius: float = Field(0.6, gt=0.115, description="radius of the particle disc")

    # For the size check: the disc fills DISC_FILL of its bounding square.
    fill = DISC_FILL

    def extent(self):
        """The bounding square of the particle disc."""
        return (2.0 * self.parameters.radius, 2.0 * self.parameters.radius)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 0.005},
                "equation": {"name": "glm-mhd", "gamma": 1.4, "units": "gaussian"},
                "integrator": {"t_end": 0.25}}

    def particles(self, equation):
        _require_mhd(self.name, equation)
        positions, volumes = ring_lattice(self.dx, self.parameters.radius)
        r = np.hypot(positions[:, 0], positions[:, 1])
        if self.parameters.taper:
            f = np.clip((0.115 - r) / 0.015, 0.0, 1.0)
        else:
            f = (r <= 0.1).astype(float)
        omega = 10.0 * f
        return InitialParticles(positions, volumes, _state(
            positions.shape[0], rho=1.0 + 9.0 * f, vx=-omega * positions[:, 1],
            vy=omega * positions[:, 0], p=1.0, Bx=2.5))


class OrszagTang(Case):
    """Orszag–Tang vortex, standard non-relativistic form, periodic [0, 2 pi]^2."""

    name = "orszag-tang"
    dimension = 2
    gamma = 5.0 / 3.0

    def extent(self):
        """The periodic square [0, 2 pi]^2 (for the size check)."""
        return (2.0 * np.pi, 2.0 * np.pi)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 2.0 * np.pi / 128},
                "equation": {"name": "glm-mhd", "gamma": cls.gamma,
                             "units": "heaviside-lorentz"},
                "integrator": {"t_end": 0.5},
                "domain": {"periodic": True, "lower": [0.0, 0.0],
                           "upper": [2.0 * np.pi, 2.0 * np.pi]}}

    def state(self, x, y, gamma):
        return dict(rho=gamma ** 2, p=gamma, vx=-np.sin(y), vy=np.sin(x), Bx=-np.sin(y),
                    By=np.sin(2.0 * x))

    def particles(self, equation):
        _require_mhd(self.name, equation)
        if equation.parameters.units != "heaviside-lorentz":
            raise ConfigError(f"case {self.name} is written in Heaviside-Lorentz units")
        positions, volumes = _lattice(self.dx, 2.0 * np.pi, 2)
        x, y = positions[:, 0], positions[:, 1]
        return InitialParticles(positions, volumes, _state(
            positions.shape[0], **self.state(x, y, float(equation.parameters.gamma))))


class OrszagTangPaper(OrszagTang):
    """Orszag–Tang as eq. (55) reads: rho = p = 1, gamma = 4/3, B0 = 1 (HL units)."""

    name = "orszag-tang-paper"
    gamma = 4.0 / 3.0

    def state(self, x, y, gamma):
        return dict(rho=1.0, p=1.0, vx=-np.sin(y), vy=np.sin(x), Bx=-np.sin(y),
                    By=np.sin(2.0 * x))


@hookimpl
def register_cases(register):
    register(BrioWu)
    register(AlfvenWave)
    register(AlfvenWave3D)
    register(MHDRotor)
    register(OrszagTang)
    register(OrszagTangPaper)
