"""Conservation: with every damper removed the energy of vehicle + guideway changes only by the
work of the propulsion that keeps the speed constant.

Energy (gravity as potential energy)::

    E = 1/2 y'^T M y' + 1/2 y^T K_s y + sum 1/2 k_p (y_p - u)^2 + sum m g y
        + sum_units 1/2 m L sum_n (q_n'^2 + w_n^2 q_n^2)

and, undamped, ``dE/dt = -sum_magnets F v dw/dx`` (the primary spring's end slides along the
sloping beam: the horizontal propulsion does that work). So ``E(t) - E(0) = W_prop(t)``; the
gravity term is what the deflecting beam and the sinking vehicle exchange with it.
"""

import numpy as np

import maglevsim as ms
from maglevsim.model.vehicle import GRAVITY

from .conftest import run_window

COUPLED = "coupled"


def _energy_and_work(case, speed, dt, t_end):
    system, _, ch = run_window(case, speed, COUPLED, dt, t_end)
    veh, gw = case.vehicle, case.guideway
    M, _, K = veh.matrices()
    mag = veh.magnet_dof
    Ks = K.copy()
    Ks[mag, mag] -= veh.primary_stiffness
    n = ch.y.shape[0]
    t = np.arange(n) * dt
    md = gw.modes
    mL = gw.mass_per_length * gw.span_length
    masses = np.diag(M)
    kin = 0.5 * np.einsum("ti,i,ti->t", ch.yd, masses, ch.yd)
    kin += 0.5 * mL * np.einsum("tsn->t", ch.qd**2)
    pot = 0.5 * np.einsum("ti,ij,tj->t", ch.y, Ks, ch.y)
    pot += 0.5 * veh.primary_stiffness * ((ch.y[:, mag] - ch.u) ** 2).sum(axis=1)
    pot += GRAVITY * (ch.y[:, veh.car_dof] * veh.car_body_mass).sum(axis=1)
    pot += GRAVITY * (ch.y[:, mag] * veh.magnet_mass).sum(axis=1)
    pot += 0.5 * mL * np.einsum("tsn,n->t", ch.q**2, md.freq_rad**2)
    # slope of the beam under each magnet; dw/dx jumps where a magnet passes a support (at a
    # step boundary: the steps are aligned with the magnets), so each interval's trapezoid
    # takes both end slopes on the unit the magnet occupies inside that interval
    steps_work = np.zeros(n - 1)
    for m, d in enumerate(veh.magnet_offsets):
        x = speed * t - d
        xm = x[:-1] + 0.5 * speed * dt
        on = xm >= 0
        unit = np.floor(np.where(on, xm, 0) / gw.unit_length).astype(int)
        slot = unit % system.n_slots
        ends = []
        for k in (0, 1):
            xi = np.where(on, x[k:n - 1 + k] - unit * gw.unit_length, 0.0)
            _, dphi = gw.shapes(xi)
            qk = ch.q[np.arange(k, n - 1 + k), slot, :]
            wx = np.einsum("nt,tn->t", dphi, qk) * on
            ends.append(-ch.force[k:n - 1 + k, m] * speed * wx)
        steps_work += 0.5 * dt * (ends[0] + ends[1])
    work = np.concatenate([[0.0], np.cumsum(steps_work)])
    return kin + pot, work


def test_energy_balance_undamped():
    case = ms.presets.cai_chen_corrected(n_cars=1, n_magnets=2, n_modes=4, damping_ratio=0.0)
    case = case.with_vehicle(primary_damping=0.0, secondary_damping=0.0, intercar_damping=0.0)
    speed, dt = 100.0, 2e-5
    energy, work = _energy_and_work(case, speed, dt, t_end=0.45)
    scale = case.vehicle.weight * case.guideway.static_midspan_deflection(case.vehicle.weight)
    drift = (energy - energy[0]) - work
    # tolerance: RK4 error (dt^4) and trapezoidal work (dt^2) are both below 1e-6 W y_m here
    assert np.abs(drift).max() < 1e-6 * scale
    # the balance is not vacuous: energy really moves between the parts, and propulsion works
    assert np.ptp(energy) > 1e-2 * scale
    assert np.abs(work).max() > 1e-3 * scale


def test_damped_system_loses_energy():
    # with dampers the balance becomes an inequality: E - W_prop never increases
    case = ms.presets.cai_chen_corrected(n_cars=1, n_magnets=2, n_modes=4, damping_ratio=0.0)
    case = case.with_vehicle(primary_damping=0.0, intercar_damping=0.0)
    energy, work = _energy_and_work(case, 100.0, 2e-5, t_end=0.45)
    net = (energy - energy[0]) - work
    scale = case.vehicle.weight * case.guideway.static_midspan_deflection(case.vehicle.weight)
    assert np.all(np.diff(net) < 1e-9 * scale)
    assert net[-1] < -1e-6 * scale
