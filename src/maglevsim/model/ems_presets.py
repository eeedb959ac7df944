"""EMS presets with their sources (``data/presets/*.toml``; issue 13).

Every number of a preset file is a table ``{value, units, source, status}`` (status
``confirmed``, ``unconfirmed``, ``assumption`` or ``derived``); :func:`preset_data` refuses a
file with an entry that lacks one. Two presets:

``ems-two-point``
    A high-speed EMS two-point levitation unit (Wang et al. 2026; magnet and control law of
    Li et al. 2015) standing on a 24 m simply supported test beam, the levitation points at
    9.6 m and 14.4 m. **Mapping onto** :class:`maglevsim.Vehicle` (a choice, documented here):
    the two magnets are the vehicle's two magnets (300 kg each); the magnet-to-frame spring
    and damper (2.0e7 N/m, 5000 N s/m per magnet) are the secondary suspension ``k_s``,
    ``c_s``; the car body is the bracket (frame) and the car-body share moving as one rigid
    body, ``m_s = 330 + 2437.5 kg`` (``bracket="text"``) or ``450 + 2437.5 kg``
    (``bracket="table1"``), since no suspension between them is given; the car is 4.8 m long
    with its magnets at its ends, so that they stand at 14.4 m (front) and 9.6 m. With
    ``pitch=True`` the body also pitches (uniform-body inertia ``m_s l^2 / 12``: an assumption).
``ems-train``
    Cai & Chen's cars (:func:`maglevsim.model.presets.cai_chen`) whose N magnets per car are the
    magnet of Li et al. 2015, each carrying the Cai-Chen magnet's static load
    ``(m_s / N + m_p) g``; the gains are the midpoints (a choice) of the published ranges of
    the ``"high-speed"`` (PD law, J. Southwest Jiaotong Univ. 2024) or ``"medium-low-speed"``
    (PID with gap and velocity feedback, Yang et al. 2022, its integral term not given) case,
    read as the ``"pd"`` law's ``k_p`` (A/m) and ``k_d`` (A s/m) on the gap rate. Default
    ``"medium-low-speed"``: with this magnet under a Cai-Chen load (57.3 kN per magnet for
    N = 8, i0 = 46.6 A) the ``"high-speed"`` range is statically unstable, since a "pd" magnet
    needs ``k_p > i0 / delta0`` (4664 A/m here; the constant term of its characteristic
    polynomial, ``tests/test_ems_linear.py``): those gains belong to another magnet (or
    another normalisation). With N >= 15 magnets per car (i0 < 35 A) they are stable.

In both, the vehicle's ``primary_stiffness`` and ``primary_damping`` (unused with EMS) are the
controlled magnet's equivalent static stiffness ``k_F k_p - 2 F0 / delta0`` and damping
``k_F k_d`` (``k_F = 2 F0 / i0``), so that the passive model of the same case is its
low-frequency equivalent (derived, not a source value).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources

from ..errors import ParameterError, check_choice, check_keywords, check_positive
from .case import Case
from .ems import EmsMagnet, EmsSuspension, GapController
from .guideway import Guideway
from .vehicle import GRAVITY, Vehicle

__all__ = ["EmsPreset", "ems_preset", "preset_data", "EMS_PRESETS", "STATUSES", "GAIN_SETS"]

STATUSES = ("confirmed", "unconfirmed", "assumption", "derived")
EMS_PRESETS = ("ems-two-point", "ems-train")
GAIN_SETS = ("high-speed", "medium-low-speed")


def preset_data(name: str) -> dict:
    """The preset file ``data/presets/<name>.toml`` as read, every entry checked for its
    value, source and status.

    Raises
    ------
    ParameterError
        For an unknown preset, or an entry without a value, a source or a known status.
    """
    check_choice("preset", name, EMS_PRESETS)
    text = resources.files("maglevsim").joinpath("data", "presets", f"{name}.toml").read_text()
    data = tomllib.loads(text)

    def walk(table: dict, path: str) -> None:
        for key, val in table.items():
            if not isinstance(val, dict):
                continue
            where = f"{path}.{key}" if path else key
            if "value" in val:
                if not str(val.get("source", "")).strip():
                    raise ParameterError(f"{name}:{where}.source", val.get("source"),
                                         "where the number comes from")
                if val.get("status") not in STATUSES:
                    raise ParameterError(f"{name}:{where}.status", val.get("status"),
                                         "one of " + ", ".join(map(repr, STATUSES)))
            else:
                walk(val, where)

    walk(data, "")
    return data


def _values(table: dict) -> dict:
    return {k: v["value"] for k, v in table.items() if isinstance(v, dict) and "value" in v}


@dataclass(frozen=True)
class EmsPreset:
    """An EMS preset: the vehicle, the guideway, the magnets and where the vehicle stands.

    Attributes
    ----------
    vehicle : Vehicle
    guideway : Guideway
    ems : EmsSuspension
    x_front : float
        The front magnet's position on the series of units for the analysis at rest, m.
    name : str
    sources : dict
        The preset file as read (every entry's value, units, source, status).
    """

    vehicle: Vehicle
    guideway: Guideway
    ems: EmsSuspension
    x_front: float
    name: str
    sources: dict = field(repr=False, compare=False)

    @property
    def magnet(self) -> EmsMagnet:
        return self.ems.magnet

    @property
    def controller(self) -> GapController:
        return self.ems.controller

    def case(self) -> Case:
        """The :class:`~maglevsim.Case` with ``ems`` set."""
        return Case(vehicle=self.vehicle, guideway=self.guideway, name=self.name, ems=self.ems)


def _equivalent_primary(magnet: EmsMagnet, ctrl: GapController, load: float) -> tuple[float,
                                                                                       float]:
    """``(k_F k_p - 2 F0/delta0, k_F k_d)``: the controlled magnet's static stiffness and
    damping (N/m, N s/m), both > 0 or the static stiffness floored at 1 N/m (the field must
    be > 0; it is not used with EMS)."""
    kf = magnet.current_gain(load)
    k = kf * ctrl.kp - 2.0 * load / magnet.nominal_gap
    return max(k, 1.0), kf * ctrl.kd


def _magnet(values: dict) -> EmsMagnet:
    return EmsMagnet(turns=int(values["turns"]), pole_area=values["pole_area"],
                     nominal_gap=values["nominal_gap"], gap_min=values["gap_min"],
                     gap_max=values["gap_max"], resistance=values["resistance"],
                     current_max=values["current_max"], voltage_max=values["voltage_max"])


def _two_point(bracket: str = "text", current_gain: float | None = None, n_modes: int = 10,
               pitch: bool = False, kp: float | None = None,
               kd: float | None = None) -> EmsPreset:
    data = preset_data("ems-two-point")
    mech, beam = _values(data["mechanics"]), _values(data["beam"])
    check_choice("bracket", bracket, ("text", "table1"))
    magnet = _magnet(_values(data["magnet"]))
    c = _values(data["controller"])
    ctrl = GapController(
        law=c["law"], rate=c["rate"],
        kp=c["kp"] if kp is None else check_positive("kp", kp),
        kd=c["kd"] if kd is None else check_positive("kd", kd),
        current_gain=c["current_gain"] if current_gain is None
        else check_positive("current_gain", current_gain))
    frame = mech["bracket_mass"] if bracket == "text" else mech["bracket_mass_table1"]
    body = frame + mech["car_body_share"]
    load = (body / 2.0 + mech["magnet_mass"]) * GRAVITY
    kp_eq, cp_eq = _equivalent_primary(magnet, ctrl, load)
    spacing = beam["point_front"] - beam["point_rear"]
    vehicle = Vehicle(car_body_mass=body, magnet_mass=mech["magnet_mass"],
                      primary_stiffness=kp_eq, primary_damping=cp_eq,
                      secondary_stiffness=mech["frame_stiffness"],
                      secondary_damping=mech["frame_damping"], n_cars=1, n_magnets=2,
                      car_length=spacing, magnet_positions=(0.0, spacing), pitch=pitch)
    gw = Guideway(span_length=beam["span_length"], bending_stiffness=beam["bending_stiffness"],
                  mass_per_length=beam["mass_per_length"], n_modes=n_modes,
                  damping_ratio=beam["damping_ratio"])
    return EmsPreset(vehicle=vehicle, guideway=gw, ems=EmsSuspension(magnet, ctrl),
                     x_front=beam["point_front"], name="ems-two-point", sources=data)


def _train(n_cars: int = 2, n_magnets: int = 8, gains: str = "medium-low-speed",
           kp: float | None = None, kd: float | None = None, n_modes: int = 10,
           guideway: str = "single", corrected: bool = True,
           x_front: float | None = None) -> EmsPreset:
    from . import presets

    data = preset_data("ems-train")
    check_choice("gains", gains, GAIN_SETS)
    mv = _values(data["magnet"])
    magnet = _magnet(mv)
    g = _values(data["gains"][gains])
    ctrl = GapController(
        law="pd", rate="gap", current_gain=mv["current_gain"],
        kp=0.5 * (g["kp_low"] + g["kp_high"]) if kp is None else check_positive("kp", kp),
        kd=0.5 * (g["kd_low"] + g["kd_high"]) if kd is None else check_positive("kd", kd))
    base = presets.cai_chen(n_cars=n_cars, n_magnets=n_magnets, guideway=guideway,
                            n_modes=n_modes, corrected=corrected)
    veh = base.vehicle
    load = (veh.car_body_mass / veh.n_magnets + veh.magnet_mass) * GRAVITY
    magnet.equilibrium_current(load, "each magnet")  # the load it must carry: refuse early
    kp_eq, cp_eq = _equivalent_primary(magnet, ctrl, load)
    from dataclasses import replace

    veh = replace(veh, primary_stiffness=kp_eq, primary_damping=cp_eq)
    gw = base.guideway
    if x_front is None:  # the rear magnet at the quarter point of the first unit (a choice)
        x_front = veh.length_loaded + 0.25 * gw.unit_length
    elif not math.isfinite(float(x_front)) or float(x_front) - veh.length_loaded < 0.0:
        raise ParameterError("x_front", x_front, f"a position >= the train's length "
                             f"{veh.length_loaded:g} m (the rear magnet on the guideway)")
    return EmsPreset(vehicle=veh, guideway=gw, ems=EmsSuspension(magnet, ctrl),
                     x_front=float(x_front), name="ems-train", sources=data)


_BUILDERS: dict[str, Callable[..., EmsPreset]] = {"ems-two-point": _two_point,
                                                  "ems-train": _train}


def ems_preset(name: str, **options) -> EmsPreset:
    """The EMS preset ``name`` (:data:`EMS_PRESETS`) with options.

    ``ems-two-point``: ``bracket`` ("text": 330 kg, "table1": 450 kg), ``current_gain`` (V/A;
    65 by default, 80 the paper's other value), ``kp``, ``kd``, ``n_modes``, ``pitch``.
    ``ems-train``: ``n_cars``, ``n_magnets``, ``gains`` ("high-speed", "medium-low-speed"),
    ``kp``, ``kd``, ``n_modes``, ``guideway``, ``corrected`` (Table 1 corrected, default
    True), ``x_front``.

    Examples
    --------
    >>> p = ems_preset("ems-two-point")
    >>> p.vehicle.car_body_mass, p.controller.kp, p.x_front
    (2767.5, 5500.0, 14.4)
    """
    import inspect

    fn = _BUILDERS[check_choice("preset", name, EMS_PRESETS)]
    check_keywords(name, options, list(inspect.signature(fn).parameters))
    return fn(**options)
