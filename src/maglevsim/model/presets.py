"""Published cases: the paper's Table 1, as printed and with its inferred exponent slips fixed.

Scaling with the number of magnets
----------------------------------
Table 1 lists one magnet mass and one set of suspension constants. maglevsim reads them as the
values **of one car** (the paper's two-degree-of-freedom vehicle, N = 1) and, for a car on N
magnets, gives each magnet ``1/N`` of the magnet mass and of the primary and secondary stiffness
and damping. The car's weight, its heave frequencies ``w_p = sqrt(k_p / m_p)`` and
``w_s = sqrt(N k_s / m_s)`` (Eq. 5) and their damping ratios are then independent of N: only
the distribution of the load changes, which is what the paper's Figs. 4-5 vary ("total force
is held constant"). The intercar k_v, c_v act between cars and are not scaled.

The other reading, ``table1="per-magnet"``, gives **each** of the N magnets Table 1's m_p, k_p,
c_p, k_s, c_s as printed: the car then carries N times the magnet mass and N times the
suspension constants, its secondary heave frequency ``w_s = sqrt(N k_s / m_s)`` grows as
sqrt(N) (corrected preset, 8 magnets: about 1.0 Hz against 0.35 Hz per car) and the
car-body accelerations of Figs. 7-9 change by about 9x. The default is ``"per-car"``, the
reading the paper most likely used: its Figs. 4-5 vary N "and total force is held constant",
which only the per-car reading does (per magnet, the magnets' weight grows with N), and its
two-degree-of-freedom vehicle of Fig. 3 (N = 1) is the same under both. Both readings are
shown in ``maglevsim reproduce``.
"""

from __future__ import annotations

from ..errors import check_bool, check_choice, check_keywords
from . import params
from .case import Case, SolverSettings
from .guideway import Guideway
from .vehicle import Vehicle

__all__ = ["cai_chen", "cai_chen_corrected", "PRESETS", "get", "TABLE1"]

#: Table 1 as printed (SI units)
TABLE1 = {
    "car_length": 25.0,
    "magnet_mass": 1016.0,
    "car_body_mass": 45700.0,
    "primary_damping": 3.45e4,
    "secondary_damping": 2.15e4,
    "primary_stiffness": 1.45e4,
    "secondary_stiffness": 2.26e4,
    "intercar_stiffness": 2.26e4,
    "intercar_damping": 0.0,
    "span_length": 25.0,
    "bending_stiffness": 7.16e9,
    "mass_per_length": 1.82e3,
    "damping_ratio": 0.03,
}

#: the inferred corrections (DESIGN.md section 2, Presets): exponent slips in Table 1
CORRECTIONS = {
    "primary_stiffness": 1.45e6,
    "secondary_stiffness": 2.26e5,
    "intercar_stiffness": 2.26e5,
}


def cai_chen(n_cars: int = 1, n_magnets: int = 1, guideway: str = "single", *,
             n_modes: int = 10, damping_ratio: float = 0.03, damping_model: str = "modal",
             pitch: bool = False, corrected: bool = False,
             solver: SolverSettings | None = None, table1: str = "per-car") -> Case:
    """Cai & Chen's Table 1: 25 m cars on 25 m spans, EI = 7.16e9 N m^2, m = 1820 kg/m.

    Parameters
    ----------
    n_cars, n_magnets : int
        M cars of N magnets; per-magnet values are Table 1's divided by N (module docstring).
    guideway : {"single", "two-span"}
    n_modes : int
        Modes per unit.
    damping_ratio : float
        Guideway modal damping (Table 1: 3 %).
    damping_model : {"modal", "viscous"}
    pitch : bool
        Add car-body pitch (not in the paper).
    corrected : bool
        Use k_p = 1.45e6, k_s = k_v = 2.26e5 N/m (see :func:`cai_chen_corrected`).
    table1 : {"per-car", "per-magnet"}
        Reading of Table 1 (module docstring): the values of the car, divided among its N
        magnets (default), or those of each magnet.

    Examples
    --------
    >>> case = cai_chen(n_cars=2, n_magnets=8)
    >>> case.vehicle.n_dof, round(case.vehicle.total_mass)
    (18, 93432)
    """
    n_cars = params.PRESET_OPTIONS["n_cars"].check(n_cars)
    n_magnets = params.PRESET_OPTIONS["n_magnets"].check(n_magnets)
    params.PRESET_OPTIONS["guideway"].check(guideway)
    corrected = check_bool("corrected", corrected)
    table1 = params.PRESET_OPTIONS["table1"].check(table1)
    if table1 is None:
        table1 = "per-car"
    t = dict(TABLE1)
    if corrected:
        t.update(CORRECTIONS)
    n = float(n_magnets) if table1 == "per-car" else 1.0
    vehicle = Vehicle(
        n_cars=n_cars, n_magnets=n_magnets, car_length=t["car_length"],
        car_body_mass=t["car_body_mass"], magnet_mass=t["magnet_mass"] / n,
        primary_stiffness=t["primary_stiffness"] / n, primary_damping=t["primary_damping"] / n,
        secondary_stiffness=t["secondary_stiffness"] / n,
        secondary_damping=t["secondary_damping"] / n,
        intercar_stiffness=t["intercar_stiffness"], intercar_damping=t["intercar_damping"],
        pitch=pitch,
    )
    gw = Guideway(span_type=guideway, span_length=t["span_length"],
                  bending_stiffness=t["bending_stiffness"], mass_per_length=t["mass_per_length"],
                  n_modes=n_modes, damping_ratio=damping_ratio, damping_model=damping_model)
    name = "cai-chen-corrected" if corrected else "cai-chen"
    solver = SolverSettings() if solver is None else solver
    return Case(vehicle=vehicle, guideway=gw, solver=solver, name=name)


def cai_chen_corrected(n_cars: int = 1, n_magnets: int = 1, guideway: str = "single",
                       **kwargs) -> Case:
    """Table 1 with the inferred exponent slips fixed: k_p = 1.45e6, k_s = k_v = 2.26e5 N/m.

    As printed, k_p gives a primary damping ratio of 4.5 and a 0.6 Hz magnet mode, and k_s
    metres of static sag. This is an inference, not the paper's value (DESIGN.md section 2).
    """
    check_keywords("cai_chen_corrected", kwargs, _keywords(cai_chen_corrected))
    return cai_chen(n_cars, n_magnets, guideway, corrected=True, **kwargs)


def _keywords(fn) -> list[str]:
    """The keyword arguments a preset function takes."""
    import inspect

    if fn is cai_chen_corrected:
        return [k for k in _keywords(cai_chen) if k != "corrected"]
    return [k for k, p in inspect.signature(fn).parameters.items()
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


PRESETS = {"cai-chen": cai_chen, "cai-chen-corrected": cai_chen_corrected}


def get(name: str, **kwargs) -> Case:
    """The preset called ``name`` (see :data:`PRESETS`) with keyword arguments passed on.

    Raises
    ------
    ParameterError
        For an unknown preset, an unknown keyword (with a did-you-mean) or a value not
        allowed.
    """
    fn = PRESETS[check_choice("preset", name, PRESETS)]
    check_keywords(name, kwargs, _keywords(fn))
    return fn(**kwargs)
