"""Soil laws for the track-terrain contact, and the registry of shipped soils.

A soil is any object that satisfies :class:`SoilLaw`: it returns the normal pressure
under the track and the shear stress along it, together with their derivatives, so
that the track element can build a consistent Newton tangent. The package ships
:class:`BekkerSoil` (Bekker pressure-sinkage law with the Janosi-Hanamoto shear law,
Ma & Perkins 2005, Eq. 11-13) and a registry of parameter sets read from the data
files in ``models/soils/`` (one TOML file per soil)::

    from exudyn_twt.terramechanics import soils
    sand = soils.get("LETE sand")         # also "lete_sand", "lete-sand", "LETE SAND"
    soils.names()                          # canonical names of the shipped soils
    mine = soils.load("my_soil.toml")      # a user's own file, same format
    softer = sand.scaled(kphi=0.5)         # "LETE sand (kphi x 0.5)"
    dataclasses.replace(sand, n=0.9)       # "LETE sand (modified)": a changed shipped soil
                                           # never keeps the shipped name

All quantities are SI: lengths in m, pressures and stresses in Pa, angles in rad
(the data files store the friction angle in degrees as ``friction_angle_deg``).
"""
from __future__ import annotations

import dataclasses
import math
import re
import tomllib as _toml
from dataclasses import KW_ONLY, dataclass
from pathlib import Path
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from exudyn_twt.terramechanics import _soil_laws as _laws
from exudyn_twt.support._paths import models_dir


__all__ = [
    "SoilLaw",
    "BekkerSoil",
    "ReeceSoil",
    "ResultantShear",
    "get",
    "names",
    "load",
    "soils_dir",
]


@runtime_checkable
class SoilLaw(Protocol):
    """Interface the track element calls for the terrain contact.

    Attributes
    ----------
    name : str
        Human-readable name of the soil.

    Notes
    -----
    All methods work elementwise on numpy arrays (broadcasting allowed) and return
    new arrays of the broadcast shape. The sign convention of the shear stress is
    that of Janosi-Hanamoto as used by the element: ``tau`` opposes the shear
    displacement ``j`` (``tau < 0`` for ``j > 0``).
    """

    name: str

    def pressure(self, sinkage: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
        """Normal pressure and its sinkage derivative.

        Parameters
        ----------
        sinkage : numpy.ndarray
            Sinkage delta [m], positive into the soil.
        width : float
            Track (contact) width b [m], > 0.

        Returns
        -------
        p : numpy.ndarray
            Normal pressure [Pa]; 0 where ``sinkage <= 0``.
        dp_dsinkage : numpy.ndarray
            dp/d(delta) [Pa/m]; 0 where ``sinkage <= 0``.
        """
        ...

    def shear_stress(
        self, pressure: np.ndarray, shear_displacement: np.ndarray, sinkage: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Shear stress and its partial derivatives.

        Parameters
        ----------
        pressure : numpy.ndarray
            Normal pressure p [Pa] (normally the output of :meth:`pressure`).
        shear_displacement : numpy.ndarray
            Shear displacement j [m].
        sinkage : numpy.ndarray
            Sinkage delta [m].

        Returns
        -------
        tau : numpy.ndarray
            Shear stress [Pa].
        dtau_dpressure : numpy.ndarray
            d(tau)/dp [-].
        dtau_dj : numpy.ndarray
            d(tau)/dj [Pa/m].
        dtau_dsinkage : numpy.ndarray
            d(tau)/d(delta) [Pa/m], partial derivative at fixed pressure.
        """
        ...


class ResultantShear(NamedTuple):
    """Shear along the resultant slip and its partial derivatives
    (`_PowerLawSoil.resultant_shear_stress`); arrays of the broadcast input shape."""

    tau_x: np.ndarray
    """Longitudinal shear stress [Pa]."""
    tau_y: np.ndarray
    """Lateral shear stress [Pa]."""
    dtaux_dp: np.ndarray
    """d(tau_x)/dp [-]."""
    dtauy_dp: np.ndarray
    """d(tau_y)/dp [-]."""
    dtaux_djx: np.ndarray
    """d(tau_x)/d(j_x) [Pa/m]."""
    dtaux_djy: np.ndarray
    """d(tau_x)/d(j_y) [Pa/m] (equal to d(tau_y)/d(j_x))."""
    dtauy_djx: np.ndarray
    """d(tau_y)/d(j_x) [Pa/m]."""
    dtauy_djy: np.ndarray
    """d(tau_y)/d(j_y) [Pa/m]."""
    dtaux_dsinkage: np.ndarray
    """d(tau_x)/d(delta) [Pa/m] at fixed pressure (the cohesion ramp)."""
    dtauy_dsinkage: np.ndarray
    """d(tau_y)/d(delta) [Pa/m] at fixed pressure."""


_PARAMETERS = (
    "n",
    "kc",
    "kphi",
    "cohesion",
    "friction_angle",
    "shear_modulus",
    "onset_sinkage",
)


_REECE_PARAMETERS = (
    "n",
    "kc_prime",
    "kphi_prime",
    "cohesion",
    "friction_angle",
    "shear_modulus",
    "unit_weight",
    "onset_sinkage",
)


_UNLOAD_PARAMETERS = ("unload_k0", "unload_Au")
#: keyword parameters besides the law's own: Wong's repeated-loading pair and the vertical damping
_OPTIONAL_PARAMETERS = _UNLOAD_PARAMETERS + ("vertical_damping",)


def check_vertical_damping(value: Any) -> float:
    """A soil's ``vertical_damping`` R [Pa s/m] as a float (None: 0); ValueError naming it unless
    it is a finite real number >= 0 (docs/theory.md Sec. 17)."""
    value = 0.0 if value is None else value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
            or not (math.isfinite(float(value)) and float(value) >= 0.0):
        raise ValueError(f"vertical_damping must be a finite number >= 0 [Pa s/m], got {value!r}")
    return float(value)


def _check_unloading(k0: Any, Au: Any) -> None:
    """Validate Wong's repeated-loading pair (k_0 [N/m^3], A_u [N/m^4]): both or neither,
    finite and >= 0; the error names the bad parameter."""
    if (k0 is None) != (Au is None):
        missing = "unload_Au" if Au is None else "unload_k0"
        raise _ParameterError(missing, f"unload_k0 and unload_Au are given together (k_u = k_0 + A_u z_max); "
                                       f"{missing} is missing")
    for key, value, unit in (("unload_k0", k0, "N/m^3"), ("unload_Au", Au, "N/m^4")):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise _ParameterError(key, f"{key} must be a real number [{unit}], got {value!r}")
        if not (math.isfinite(float(value)) and float(value) >= 0.0):
            raise _ParameterError(key, f"{key} (unloading stiffness) must be finite and >= 0 [{unit}], "
                                       f"got {value!r}")


class _ParameterError(ValueError):
    """Invalid soil parameter; ``key`` names the parameter."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


def _check_width(width: float) -> float:
    try:
        b = float(width)
    except (TypeError, ValueError):
        raise ValueError(f"width must be a positive number in m, got {width!r}") from None
    if not (math.isfinite(b) and b > 0.0):
        raise ValueError(f"width must be a finite number > 0 in m, got {width!r}")
    return b


@dataclass(frozen=True)
class _PowerLawSoil:
    """What the shipped soil laws share: the keyword fields (name, onset sinkage, source,
    uncertain parameters, Wong's repeated-loading pair), validation, Janosi-Hanamoto shear,
    Wong's repeated loading, the compiled law (kind and constants slab,
    `exudyn_twt.terramechanics._soil_laws`) and the helpers. A subclass is a frozen dataclass
    that adds its positional parameters, names them in ``_PARAMS``, their checks in
    ``_checks`` and its coefficient in ``pressure_coefficient``."""

    _: KW_ONLY
    name: str = "custom"
    onset_sinkage: float = 2e-3
    source: str = ""
    uncertain: tuple[str, ...] = ()
    unload_k0: float | None = None
    unload_Au: float | None = None
    vertical_damping: float = 0.0

    _PARAMS = ()

    def __post_init__(self) -> None:
        self._validate()

    def _checks(self) -> tuple:
        return ()

    def _validate(self) -> None:
        for key in self._PARAMS:
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise _ParameterError(key, f"{key} must be a real number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise _ParameterError(key, f"{key} must be finite, got {value!r}")
            object.__setattr__(self, key, value)
        checks = (
            ("n", self.n > 0.0, "must be > 0"),
            *self._checks(),
            ("cohesion", self.cohesion >= 0.0, "must be >= 0 [Pa]"),
            (
                "friction_angle",
                0.0 <= self.friction_angle < 0.5 * math.pi,
                "must satisfy 0 <= friction_angle < pi/2 [rad]",
            ),
            ("shear_modulus", self.shear_modulus > 0.0, "must be > 0 [m]"),
            ("onset_sinkage", self.onset_sinkage > 0.0, "must be > 0 [m]"),
        )
        for key, ok, what in checks:
            if not ok:
                raise _ParameterError(key, f"{key} {what}, got {getattr(self, key)!r}")
        self._check_coefficients()
        _check_unloading(self.unload_k0, self.unload_Au)
        for key in _UNLOAD_PARAMETERS:
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, float(value))
        try:
            object.__setattr__(self, "vertical_damping", check_vertical_damping(self.vertical_damping))
        except ValueError as exc:
            raise _ParameterError("vertical_damping", str(exc)) from None
        if not isinstance(self.name, str):
            raise ValueError(f"name must be a string, got {self.name!r}")
        if not isinstance(self.source, str):
            raise ValueError(f"source must be a string, got {self.source!r}")
        if isinstance(self.uncertain, str):
            raise ValueError(
                f"uncertain must be a sequence of parameter names, got the string "
                f"{self.uncertain!r}"
            )
        uncertain = tuple(self.uncertain)
        known = self._PARAMS + _OPTIONAL_PARAMETERS
        for key in uncertain:
            if key not in known:
                raise ValueError(
                    f"uncertain lists unknown parameter {key!r}; "
                    f"known parameters: {', '.join(known)}"
                )
        object.__setattr__(self, "uncertain", uncertain)
        shipped = _shipped_soil(self.name)
        if shipped is not None and _differs(self, shipped):
            object.__setattr__(self, "name", f"{shipped.name} (modified)")

    def _check_coefficients(self) -> None:
        pass

    # ------------------------------------------------------------------ helpers
    @property
    def friction_angle_deg(self) -> float:
        """Internal friction angle phi [deg]."""
        return math.degrees(self.friction_angle)

    @property
    def tan_phi(self) -> float:
        """tan(phi) [-], the friction coefficient of the shear law."""
        return math.tan(self.friction_angle)

    def pressure_coefficient(self, width: float) -> float:
        """k [N/m^(n+2)] of ``p = k delta^n`` at track width b [m]."""
        raise NotImplementedError

    def compiled_law(self, width: float) -> tuple[int, np.ndarray]:
        """The pressure law as the compiled path takes it at track width b [m]: its kind
        (`exudyn_twt.terramechanics._soil_laws.KIND_POWER`) and constants slab (k, n, delta_0 and the onset
        quadratic's a, c2)."""
        return _laws.KIND_POWER, _laws.power_slab(self.pressure_coefficient(width), self.n, self.onset_sinkage)

    def with_onset(self, delta_0: float):
        """Return a copy with onset (regularisation) sinkage ``delta_0`` [m]."""
        return dataclasses.replace(self, onset_sinkage=delta_0)

    def scaled(self, *, name: str | None = None, **factors: float):
        """A copy with parameters multiplied by factors, e.g. ``soil.scaled(kphi=0.5, cohesion=2)``.

        Parameters
        ----------
        name : str, optional
            Name of the new soil; default the old name with the factors,
            ``"LETE sand (kphi x 0.5, cohesion x 2)"``.
        **factors : float
            Finite factors >= 0 [-] by parameter (the law's parameters, e.g. ``n``, ``kc``,
            ``kphi``, ``cohesion``, ``friction_angle`` (the angle in rad, not its tangent),
            ``shear_modulus``, ``onset_sinkage``, ``unload_k0``, ``unload_Au``, ``vertical_damping``).

        Returns
        -------
        BekkerSoil or ReeceSoil
            Validated as any soil (a factor that makes a parameter invalid, e.g. ``n=0``,
            raises ValueError naming it).
        """
        known = self._PARAMS + _OPTIONAL_PARAMETERS
        changes: dict[str, float] = {}
        for key, factor in factors.items():
            if key not in known:
                raise ValueError(f"scaled: unknown soil parameter {key!r}; known: {', '.join(known)}")
            if isinstance(factor, bool) or not isinstance(factor, (int, float, np.number)) \
                    or not (math.isfinite(float(factor)) and float(factor) >= 0.0):
                raise ValueError(f"scaled: factor for {key} must be a finite number >= 0, got {factor!r}")
            value = getattr(self, key)
            if value is None:
                raise ValueError(f"scaled: soil {self.name!r} has no {key} to scale")
            changes[key] = value * float(factor)
        if name is None:
            name = self.name if not factors else \
                f"{self.name} ({', '.join(f'{k} x {float(f):g}' for k, f in factors.items())})"
        return dataclasses.replace(self, name=name, **changes)

    # --------------------------------------------------------------- the laws
    def pressure(self, sinkage: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
        """Normal pressure p [Pa] and dp/d(sinkage) [Pa/m], elementwise
        (`exudyn_twt.terramechanics._soil_laws.power_pressure`).

        Parameters
        ----------
        sinkage : array_like
            Sinkage delta [m] (positive into the soil).
        width : float
            Track width b [m], > 0.

        Returns
        -------
        p : numpy.ndarray
            Pressure [Pa], 0 where ``sinkage <= 0`` (NaN where sinkage is NaN).
        dp_dsinkage : numpy.ndarray
            Slope dp/d(delta) [Pa/m], 0 where ``sinkage <= 0``.
        """
        kind, slab = self.compiled_law(width)
        d = np.asarray(sinkage, dtype=float)
        p, dp = _laws.pressure_array(kind, np.ascontiguousarray(d).ravel(), slab)
        return p.reshape(d.shape), dp.reshape(d.shape)

    def shear_stress(
        self, pressure: np.ndarray, shear_displacement: np.ndarray, sinkage: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Janosi-Hanamoto shear stress and its partial derivatives, elementwise
        (`exudyn_twt.terramechanics._soil_laws.janosi_hanamoto`).

        Parameters
        ----------
        pressure : array_like
            Normal pressure p [Pa].
        shear_displacement : array_like
            Shear displacement j [m].
        sinkage : array_like
            Sinkage delta [m] (drives the cohesion ramp).

        Returns
        -------
        tau : numpy.ndarray
            Shear stress [Pa], ``-sgn(j) (c h(delta) + p tan(phi)) (1 - exp(-|j|/K))``.
        dtau_dpressure : numpy.ndarray
            d(tau)/dp [-].
        dtau_dj : numpy.ndarray
            d(tau)/dj [Pa/m] (slope ``-(c h + p tan(phi))/K`` at j = 0).
        dtau_dsinkage : numpy.ndarray
            d(tau)/d(delta) [Pa/m] at fixed pressure (from the cohesion ramp only).
        """
        p, j, d = np.broadcast_arrays(np.asarray(pressure, dtype=float),
                                      np.asarray(shear_displacement, dtype=float),
                                      np.asarray(sinkage, dtype=float))
        out = _laws.shear_array(np.ascontiguousarray(p).ravel(), np.ascontiguousarray(j).ravel(),
                                np.ascontiguousarray(d).ravel(), self.cohesion, math.tan(self.friction_angle),
                                1.0 / self.shear_modulus, self.onset_sinkage)
        return tuple(v.reshape(p.shape) for v in out)

    def resultant_shear_stress(
        self, pressure: np.ndarray, jx: np.ndarray, jy: np.ndarray, sinkage: np.ndarray
    ) -> ResultantShear:
        """Janosi-Hanamoto shear along the resultant slip (spec three-d.md Sec. 3; Wong, *Theory
        of Ground Vehicles*, ch. 7), elementwise (`exudyn_twt.terramechanics._soil_laws.resultant_shear`).

        ``tau = -(c h(delta) + p tan(phi)) (1 - exp(-|j|/K)) j/|j|`` with
        ``|j| = sqrt(j_x^2 + j_y^2)``: the magnitude is :meth:`shear_stress` of |j|, the
        direction opposes the resultant shear displacement, so a track slipping sideways
        loses longitudinal traction. At ``jy = 0`` tau_x and its derivatives are
        :meth:`shear_stress`'s bitwise.

        Parameters
        ----------
        pressure : array_like
            Normal pressure p [Pa].
        jx, jy : array_like
            Longitudinal and lateral shear displacement [m].
        sinkage : array_like
            Sinkage delta [m] (cohesion ramp, as :meth:`shear_stress`).

        Returns
        -------
        ResultantShear
            tau_x, tau_y [Pa] and their derivatives by p [-], j_x, j_y [Pa/m] and by the sinkage
            at fixed pressure [Pa/m], arrays of the broadcast shape. At j = 0 the Jacobian by j
            is ``-(c h + p tan(phi))/K`` times the identity (the limit, no 0/0).
        """
        p, jxa, jya, d = np.broadcast_arrays(np.asarray(pressure, dtype=float), np.asarray(jx, dtype=float),
                                             np.asarray(jy, dtype=float), np.asarray(sinkage, dtype=float))
        out = _laws.resultant_shear_array(
            np.ascontiguousarray(p).ravel(), np.ascontiguousarray(jxa).ravel(), np.ascontiguousarray(jya).ravel(),
            np.ascontiguousarray(d).ravel(), self.cohesion, math.tan(self.friction_angle),
            1.0 / self.shear_modulus, self.onset_sinkage)
        return ResultantShear(*(row.reshape(p.shape) for row in out))

    @property
    def has_repeated_loading(self) -> bool:
        """True if the soil carries Wong's repeated-loading parameters (k_0, A_u)."""
        return self.unload_k0 is not None

    def repeated_loading_pressure(
        self, sinkage: np.ndarray, width: float, max_sinkage: np.ndarray,
        unload_k0: float | None = None, unload_Au: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pressure of soil loaded before to ``max_sinkage`` (Wong's repeated loading).

        Parameters
        ----------
        sinkage : array_like
            Sinkage delta [m], positive into the soil, from the original surface.
        width : float
            Track width b [m], > 0.
        max_sinkage : array_like
            Largest sinkage z_max [m] reached before at the same terrain points (0 for
            virgin soil); broadcast against ``sinkage``.
        unload_k0, unload_Au : float, optional
            Override the soil's k_0 [N/m^3] and A_u [N/m^4]; required if the soil has none.

        Returns
        -------
        p : numpy.ndarray
            Pressure [Pa].
        dp_dsinkage : numpy.ndarray
            dp/d(delta) [Pa/m] at fixed z_max.
        dp_dmax : numpy.ndarray
            dp/d(z_max) [Pa/m] at fixed delta.

        Notes
        -----
        With the virgin law p_v (:meth:`pressure`), ``p_max = p_v(z_max)`` and the
        unloading/reloading stiffness ``k_u = max(k_0 + A_u z_max, p_max / z_max)``:

        - ``delta >= z_max``: virgin, ``p = p_v(delta)``;
        - ``z_e < delta < z_max``: reload line, ``p = p_max - k_u (z_max - delta)``;
        - ``delta <= z_e = z_max - p_max / k_u``: ``p = 0`` (the rut left by the rebound).

        The lower bound ``p_max / z_max`` (the secant through the origin) keeps the
        rebound inside the original surface (z_e >= 0) where Wong's linear fit of k_u,
        made for plate sinkages of several cm, would be softer than that; the law is
        then continuous with p = 0 at delta = 0. Every branch is differentiated exactly.
        """
        k0 = self.unload_k0 if unload_k0 is None else unload_k0
        Au = self.unload_Au if unload_Au is None else unload_Au
        if k0 is None or Au is None:
            raise ValueError(f"soil {self.name!r} has no repeated-loading parameters: give unload_k0 [N/m^3] "
                             f"and unload_Au [N/m^4] (models/soils/README.md)")
        try:
            _check_unloading(k0, Au)
        except _ParameterError as exc:
            raise ValueError(str(exc)) from None
        d, zm = np.broadcast_arrays(np.asarray(sinkage, dtype=float), np.asarray(max_sinkage, dtype=float))
        shape = d.shape
        d = np.ascontiguousarray(d).ravel()
        zm = np.ascontiguousarray(zm).ravel()
        pv, dpv = self.pressure(d, width)
        pm, dpm = self.pressure(zm, width)
        p, dp, dz = _reload_law(d, zm, pv, dpv, pm, dpm, float(k0), float(Au), self.onset_sinkage)
        return p.reshape(shape), dp.reshape(shape), dz.reshape(shape)




@dataclass(frozen=True)
class BekkerSoil(_PowerLawSoil):
    """Bekker pressure-sinkage law with Janosi-Hanamoto shear (Ma & Perkins Eq. 11-13).

    Parameters
    ----------
    n : float
        Sinkage exponent [-], > 0.
    kc : float
        Cohesive modulus of deformation k_c [N/m^(n+1)], >= 0.
    kphi : float
        Frictional modulus of deformation k_phi [N/m^(n+2)], >= 0; ``kc + kphi > 0``.
    cohesion : float
        Cohesion c [Pa], >= 0.
    friction_angle : float
        Internal friction angle phi [rad], 0 <= phi < pi/2.
    shear_modulus : float
        Shear deformation modulus K [m], > 0.
    name : str, optional (keyword only)
        Name of the soil, default ``"custom"``. A soil named like a shipped soil (see
        :func:`names`) whose parameters differ from the shipped ones (e.g. made with
        ``dataclasses.replace(soils.get("LETE sand"), kphi=...)``) is renamed
        ``"<shipped name> (modified)"``, so that results never show a shipped name for
        other numbers; :meth:`scaled` names the change instead.
    onset_sinkage : float, optional (keyword only)
        Regularisation length delta_0 [m], > 0, default 2e-3 m (see Notes).
    source : str, optional (keyword only)
        Where the numbers come from.
    uncertain : tuple of str, optional (keyword only)
        Names of the parameters whose values are uncertain (estimates), a subset of
        ``n, kc, kphi, cohesion, friction_angle, shear_modulus, onset_sinkage,
        unload_k0, unload_Au, vertical_damping``.
    unload_k0 : float or None, optional (keyword only)
        Repeated loading (Wong): unloading/reloading stiffness at zero previous sinkage
        k_0 [N/m^3], >= 0; None (default) if the soil has no repeated-loading data.
    unload_Au : float or None, optional (keyword only)
        Repeated loading (Wong): growth of the unloading/reloading stiffness with the
        largest previous sinkage A_u [N/m^4], >= 0; ``k_u = k_0 + A_u z_max``. Give both
        or neither. Used only by :meth:`repeated_loading_pressure` (soil memory).
    vertical_damping : float, optional (keyword only)
        The soil's vertical damping R [Pa s/m], >= 0, default 0: a pressure ``R dz/dt``
        added while the soil is pressed at sinkage rate dz/dt (Chrono SCM's ``damping_R``;
        docs/theory.md Sec. 17). It acts in the track segment's dynamic solves
        (`_soil_laws.viscous_pressure`), not in :meth:`pressure`, which is the static law.

    Notes
    -----
    Pressure. For sinkage delta > 0 and track width b,
    ``p = (kc/b + kphi) delta^n`` and ``p = 0`` for ``delta <= 0``.

    For ``n < 1`` the slope of Bekker's law is infinite at delta = 0, which stalls
    Newton at every contact onset. Below the onset sinkage delta_0 the law is then
    replaced by the quadratic ``p = a delta + c2 delta^2`` with
    ``a = (2 - n) P0 / delta_0`` and ``c2 = (n - 1) P0 / delta_0^2``,
    ``P0 = (kc/b + kphi) delta_0^n``, which matches value and slope of Bekker's law at
    delta_0 (the law is C1 there) and is increasing on (0, delta_0) (its slope falls
    linearly from ``(2 - n) P0/delta_0`` to ``n P0/delta_0``). The slope jumps from 0
    to the finite value ``a`` at delta = 0, like a penalty contact.

    For ``n >= 1`` no regularisation is applied: the slope ``n k delta^(n-1)`` is
    finite at delta = 0 (it tends to 0 for ``n > 1``, so the law is C1 at the onset;
    for ``n = 1`` it has a finite kink of slope ``kc/b + kphi``, as a linear penalty
    contact). Newton does not stall in either case.

    Shear. ``tau = -sgn(j) (c h(delta) + p tan(phi)) (1 - exp(-|j|/K))`` where
    ``h`` is a cohesion ramp: 0 for ``delta <= 0``, ``3x^2 - 2x^3`` with
    ``x = delta/delta_0`` for ``0 < delta < delta_0``, 1 beyond. Without it the
    cohesion term would switch on as a jump at contact onset. The ramp uses the same
    delta_0 for all n. ``sgn(j)(1 - exp(-|j|/K))`` is C1 at j = 0 with slope 1/K,
    and d(tau)/dj is evaluated with that slope at j = 0.
    """

    n: float
    kc: float
    kphi: float
    cohesion: float
    friction_angle: float
    shear_modulus: float

    _PARAMS = _PARAMETERS

    def _checks(self) -> tuple:
        return (("kc", self.kc >= 0.0, "must be >= 0 [N/m^(n+1)]"),
                ("kphi", self.kphi >= 0.0, "must be >= 0 [N/m^(n+2)]"))

    def _check_coefficients(self) -> None:
        if self.kc + self.kphi <= 0.0:
            raise ValueError(
                f"kc and kphi must not both be zero (kc/b + kphi > 0 is required), "
                f"got kc={self.kc!r}, kphi={self.kphi!r}"
            )

    def pressure_coefficient(self, width: float) -> float:
        """Bekker sinkage modulus ``kc/b + kphi`` [N/m^(n+2)] for track width b [m]."""
        return self.kc / _check_width(width) + self.kphi


@dataclass(frozen=True)
class ReeceSoil(_PowerLawSoil):
    """Reece's dimensionless pressure-sinkage law with Janosi-Hanamoto shear.

    ``p = (c k_c' + gamma b k_phi') (delta / b)^n`` (Reece 1965; Wong, *Theory of Ground
    Vehicles*, Sec. 2.2): k_c' and k_phi' are dimensionless, so unlike Bekker's k_c and
    k_phi they do not change units with n, and the law separates the cohesive (c) and the
    frictional (soil weight gamma b) parts of the bearing capacity. At a fixed width it is
    the power law ``k delta^n`` with ``k = (c k_c' + gamma b k_phi') / b^n``
    (`pressure_coefficient`), so it runs on the compiled path exactly as Bekker's, with
    the same onset quadratic below delta_0 for n < 1 and the same shear law and repeated
    loading (see `BekkerSoil`, Notes).

    Parameters
    ----------
    n : float
        Sinkage exponent [-], > 0.
    kc_prime : float
        Cohesive modulus k_c' [-], >= 0.
    kphi_prime : float
        Frictional modulus k_phi' [-], >= 0; ``c kc' + gamma b kphi' > 0``.
    cohesion : float
        Cohesion c [Pa], >= 0.
    friction_angle : float
        Internal friction angle phi [rad], 0 <= phi < pi/2.
    shear_modulus : float
        Shear deformation modulus K [m], > 0.
    unit_weight : float
        Soil weight density gamma [N/m^3], >= 0.
    name, onset_sinkage, source, uncertain, unload_k0, unload_Au, vertical_damping : optional (keyword only)
        As for `BekkerSoil`.
    """

    n: float
    kc_prime: float
    kphi_prime: float
    cohesion: float
    friction_angle: float
    shear_modulus: float
    unit_weight: float

    _PARAMS = _REECE_PARAMETERS

    def _checks(self) -> tuple:
        return (("kc_prime", self.kc_prime >= 0.0, "must be >= 0 [-]"),
                ("kphi_prime", self.kphi_prime >= 0.0, "must be >= 0 [-]"),
                ("unit_weight", self.unit_weight >= 0.0, "must be >= 0 [N/m^3]"))

    def _check_coefficients(self) -> None:
        if self.cohesion * self.kc_prime + self.unit_weight * self.kphi_prime <= 0.0:
            raise ValueError(
                f"c kc' + gamma b kphi' must be > 0, got cohesion={self.cohesion!r}, "
                f"kc_prime={self.kc_prime!r}, unit_weight={self.unit_weight!r}, kphi_prime={self.kphi_prime!r}"
            )

    def pressure_coefficient(self, width: float) -> float:
        """``(c kc' + gamma b kphi') / b^n`` [N/m^(n+2)] for track width b [m]."""
        b = _check_width(width)
        return (self.cohesion * self.kc_prime + self.unit_weight * b * self.kphi_prime) / b ** self.n


def _reload_law(d, zm, pv, dpv, pm, dpm, k0, Au, d0):
    """Wong's unloading/reloading line below z_max, virgin above, blended into the rut over
    delta_0 = ``d0`` (`_soil_laws.reload_line`, elementwise): p, dp/ddelta, dp/dz_max."""
    return _laws.reload_array(np.ascontiguousarray(d, dtype=float), np.ascontiguousarray(zm, dtype=float),
                              np.ascontiguousarray(pv, dtype=float), np.ascontiguousarray(dpv, dtype=float),
                              np.ascontiguousarray(pm, dtype=float), np.ascontiguousarray(dpm, dtype=float),
                              float(k0), float(Au), float(d0))


# ---------------------------------------------------------------------------
# Registry of the shipped soils (models/soils/*.toml)
# ---------------------------------------------------------------------------

#: soil file keys by law (the file's ``law`` key, default "bekker")
_FILE_REQUIRED = {"bekker": ("name", "n", "kc", "kphi", "cohesion", "shear_modulus"),
                  "reece": ("name", "law", "n", "kc_prime", "kphi_prime", "cohesion", "shear_modulus", "unit_weight")}
_FILE_OPTIONAL = ("law", "friction_angle_deg", "friction_angle", "onset_sinkage", "source", "uncertain",
                  "unload_k0", "unload_Au", "vertical_damping")


def soils_dir() -> Path:
    """Folder of the shipped soil files, ``models_dir() / "soils"``."""
    return models_dir() / "soils"


def _normalise(name: str) -> str:
    """Lower case, every run of non-alphanumeric characters removed."""
    return re.sub(r"[^0-9a-z]+", "", name.lower())


def load(path: str | Path) -> BekkerSoil | ReeceSoil:
    """Read one soil file (TOML) and return the :class:`BekkerSoil` (or :class:`ReeceSoil`)
    it describes.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file. Required keys: ``name`` (str), ``n`` [-], ``kc``
        [N/m^(n+1)], ``kphi`` [N/m^(n+2)], ``cohesion`` [Pa], ``shear_modulus`` [m]
        and exactly one of ``friction_angle_deg`` [deg] or ``friction_angle`` [rad].
        A file with ``law = "reece"`` gives Reece's law: ``kc_prime`` [-], ``kphi_prime``
        [-] and ``unit_weight`` [N/m^3] instead of ``kc`` and ``kphi``.
        Optional: ``onset_sinkage`` [m], ``source`` (str), ``uncertain`` (list of
        parameter names; ``friction_angle_deg`` is accepted for ``friction_angle``),
        ``unload_k0`` [N/m^3] and ``unload_Au`` [N/m^4] (Wong's repeated loading, both
        or neither), ``vertical_damping`` [Pa s/m].

    Returns
    -------
    BekkerSoil or ReeceSoil

    Raises
    ------
    ValueError
        If the file cannot be read or parsed, a key is missing or unknown, or a
        value is invalid; the message names the file, the key and the bad value.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = _toml.load(fh)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read soil file ({exc})") from None
    except _toml.TOMLDecodeError as exc:
        raise ValueError(f"{path}: invalid TOML ({exc})") from None

    law = data.get("law", "bekker")
    if law not in _FILE_REQUIRED:
        raise ValueError(f"{path}: key 'law' must be one of {', '.join(map(repr, _FILE_REQUIRED))}, got {law!r}")
    cls = ReeceSoil if law == "reece" else BekkerSoil
    required = _FILE_REQUIRED[law]
    allowed = required + tuple(k for k in _FILE_OPTIONAL if k not in required)
    for key in data:
        if key not in allowed:
            raise ValueError(
                f"{path}: unknown key {key!r} (value {data[key]!r}); "
                f"allowed keys: {', '.join(allowed)}"
            )
    for key in required:
        if key not in data:
            raise ValueError(f"{path}: missing key {key!r}")
    has_deg, has_rad = "friction_angle_deg" in data, "friction_angle" in data
    if has_deg == has_rad:
        raise ValueError(
            f"{path}: give exactly one of 'friction_angle_deg' [deg] or "
            f"'friction_angle' [rad]"
        )

    for key in ("name", "source"):
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"{path}: key {key!r} must be a string, got {data[key]!r}")
    params = cls._PARAMS
    numeric = [k for k in params + _OPTIONAL_PARAMETERS + ("friction_angle_deg",) if k in data]
    for key in numeric:
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{path}: key {key!r} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{path}: key {key!r} must be finite, got {value!r}")

    if has_deg:
        phi_deg = float(data["friction_angle_deg"])
        if not 0.0 <= phi_deg < 90.0:
            raise ValueError(
                f"{path}: key 'friction_angle_deg' must satisfy 0 <= value < 90 [deg], "
                f"got {data['friction_angle_deg']!r}"
            )
        phi = math.radians(phi_deg)
    else:
        phi = float(data["friction_angle"])

    uncertain_raw = data.get("uncertain", [])
    if not isinstance(uncertain_raw, list) or not all(isinstance(u, str) for u in uncertain_raw):
        raise ValueError(
            f"{path}: key 'uncertain' must be a list of parameter names, got {uncertain_raw!r}"
        )
    uncertain = []
    for u in uncertain_raw:
        u2 = "friction_angle" if u == "friction_angle_deg" else u
        if u2 not in params + _OPTIONAL_PARAMETERS:
            raise ValueError(
                f"{path}: key 'uncertain' lists unknown parameter {u!r}; "
                f"known parameters: {', '.join(params + _OPTIONAL_PARAMETERS)}"
            )
        uncertain.append(u2)

    kwargs: dict[str, Any] = {}
    for key in ("onset_sinkage",) + _OPTIONAL_PARAMETERS:
        if key in data:
            kwargs[key] = data[key]
    try:
        values = {k: (phi if k == "friction_angle" else data[k]) for k in params if k != "onset_sinkage"}
        return cls(
            **values,
            name=data["name"],
            source=data.get("source", ""),
            uncertain=tuple(uncertain),
            **kwargs,
        )
    except _ParameterError as exc:
        raise ValueError(f"{path}: key {exc.key!r}: {exc}") from None
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _registry(directory: Path | None = None) -> dict[str, tuple[BekkerSoil, Path]]:
    """Map normalised name (and file stem) -> (soil, file), read fresh from disk."""
    directory = soils_dir() if directory is None else Path(directory)
    table: dict[str, tuple[BekkerSoil, Path]] = {}
    for path in sorted(directory.glob("*.toml")):
        soil = load(path)
        for key in {_normalise(soil.name), _normalise(path.stem)}:
            if key in table and table[key][1] != path:
                raise ValueError(
                    f"{path}: soil name {soil.name!r} clashes with {table[key][0].name!r} "
                    f"in {table[key][1]}"
                )
            table[key] = (soil, path)
    return table


_SHIPPED_CACHE: dict[tuple, dict[str, BekkerSoil]] = {}
_reading_shipped = False


def _shipped_soil(name: str) -> BekkerSoil | None:
    """The shipped soil called ``name`` (as :func:`get` matches it), or None; reads the files
    again only when they change (a soil is made while the registry reads them: None)."""
    global _reading_shipped
    if _reading_shipped or not isinstance(name, str):
        return None
    directory = soils_dir()
    try:
        stamp = (str(directory),) + tuple((p.name, p.stat().st_mtime_ns) for p in sorted(directory.glob("*.toml")))
    except OSError:
        return None
    table = _SHIPPED_CACHE.get(stamp)
    if table is None:
        _reading_shipped = True
        try:
            table = {key: soil for key, (soil, _) in _registry(directory).items()}
        except ValueError:          # a broken or clashing file: get() reports it
            table = {}
        finally:
            _reading_shipped = False
        _SHIPPED_CACHE.clear()
        _SHIPPED_CACHE[stamp] = table
    return table.get(_normalise(name))


def _differs(soil: Any, shipped: Any) -> bool:
    """Whether ``soil`` is another law or has other parameter values than ``shipped``."""
    if type(soil) is not type(shipped):
        return True
    return any(getattr(soil, k, None) != getattr(shipped, k) for k in type(soil)._PARAMS + _OPTIONAL_PARAMETERS)


def names() -> list[str]:
    """Canonical names of the soils in ``models/soils/`` (sorted, case-insensitive)."""
    unique = {id(soil): soil.name for soil, _ in _registry().values()}
    return sorted(set(unique.values()), key=str.lower)


def get(name: str) -> BekkerSoil:
    """Return the shipped soil called ``name``.

    Parameters
    ----------
    name : str
        Soil name, case-insensitive; spaces, ``_`` and ``-`` are interchangeable
        (``"LETE sand"``, ``"lete_sand"``, ``"lete-sand"``). The file stem works too.

    Returns
    -------
    BekkerSoil

    Raises
    ------
    ValueError
        For an unknown name; the message lists the known names.
    TypeError
        If ``name`` is not a string.
    """
    if not isinstance(name, str):
        raise TypeError(f"soil name must be a string, got {name!r}")
    table = _registry()
    hit = table.get(_normalise(name))
    if hit is None:
        known = sorted({soil.name for soil, _ in table.values()}, key=str.lower)
        raise ValueError(
            f"unknown soil {name!r}; known soils ({soils_dir()}): "
            + (", ".join(known) if known else "none")
        )
    return hit[0]
