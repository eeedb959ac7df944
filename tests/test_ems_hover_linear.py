"""The linear EMS analysis (ems/linear.py) against the EMS kernel's nonlinear model (ems-core:
solver/hooks.py kind 2, ems/run.py hover): Jacobian, growth rates, verdicts."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from maglevsim.ems import EmsSuspension, GapController
from maglevsim.model.ems_presets import ems_preset
from maglevsim.runs.ems import hover
from maglevsim.solver import ems as control
from maglevsim.stability import ems as L


def _case(ctrl=None, **guideway):
    p = ems_preset("ems-two-point", n_modes=3)
    if guideway:
        p = replace(p, guideway=replace(p.guideway, **guideway))
    ctrl = p.controller if ctrl is None else ctrl
    case = replace(p.case(), guideway=p.guideway, ems=EmsSuspension(p.magnet, ctrl))
    lin = L.linearise(p.vehicle, p.magnet, ctrl, p.guideway, x_front=p.x_front)
    return p, case, lin


class KernelHover:
    """The EMS kernel (scalar RK4 core with the kind-2 extension points, as ems.run._drive)
    at standstill, started from any state of the linear model's coordinates."""

    def __init__(self, case, x_front: float, lin: L.LinearSystem, dt: float):
        from maglevsim.solver import get_scheme, slots_needed
        from maglevsim.solver.model import (
            EMS_STATES,
            Motion,
            ShapeTable,
            build_model,
            ems_containers,
            no_extensions,
        )

        veh, gw = case.vehicle, case.guideway
        self.ns = slots_needed(veh, gw)
        self.y, self.q, _, params, self.e = control.static_state(case, x_front, self.ns)
        itf, extra = ems_containers(params)
        nmag, nm = veh.n_magnets_total, gw.n_modes
        model = build_model(veh, gw, self.ns, get_scheme("coupled"), dt, convective=True,
                            extensions=no_extensions(nmag, nm, interface=itf, extra=extra))
        empty = np.zeros((1, nm))
        self.model = model._replace(
            shapes=ShapeTable(False, 0, np.zeros(nmag, dtype=np.int64), 1, empty, empty),
            motion=Motion(0, float(x_front), 0.0, 0.0))
        self.lin, self.nm, self.nmag, self.per = lin, nm, nmag, len(EMS_STATES)
        units = lin.parts.unit_of_mode
        self.slots = (units % self.ns) if units.size else units
        self.law_states = lin.parts.n_ctrl

    def _split(self, z):
        p = self.lin.parts
        nd, nq, nmag = p.nd, p.nq, p.nmag
        y, v = z[:nd].copy(), z[nd:2 * nd].copy()
        q, qd = self.q.copy(), np.zeros_like(self.q)
        for k in range(nq):
            q[self.slots[k], k % self.nm] = z[2 * nd + k]
            qd[self.slots[k], k % self.nm] = z[2 * nd + nq + k]
        e = self.e.copy().reshape(nmag, self.per)
        k0 = 2 * nd + 2 * nq
        e[:, 0] = z[k0:k0 + nmag]
        if self.law_states:
            e[:, 1] = z[k0 + nmag:k0 + 2 * nmag]
            e[:, 2] = z[k0 + 2 * nmag:k0 + 3 * nmag]
        return y, v, q, qd, e.reshape(-1)

    def _join(self, y, v, q, qd, e):
        p = self.lin.parts
        nd, nq, nmag = p.nd, p.nq, p.nmag
        ee = e.reshape(nmag, self.per)
        z = np.empty(self.lin.n_states)
        z[:nd], z[nd:2 * nd] = y, v
        for k in range(nq):
            z[2 * nd + k] = q[self.slots[k], k % self.nm]
            z[2 * nd + nq + k] = qd[self.slots[k], k % self.nm]
        k0 = 2 * nd + 2 * nq
        z[k0:k0 + nmag] = ee[:, 0]
        if self.law_states:
            z[k0 + nmag:k0 + 2 * nmag] = ee[:, 1]
            z[k0 + 2 * nmag:k0 + 3 * nmag] = ee[:, 2]
        return z

    def run(self, z, n_steps: int):
        """(n_steps, n_states) states at the step starts, and the final state."""
        from maglevsim.solver.model import State, new_history
        from maglevsim.solver.rk4 import advance

        y, v, q, qd, e = self._split(z)
        p = self.lin.parts
        h = new_history(n_steps, p.nd, self.ns, self.nm, self.nmag, e.size, 0)
        done = advance(self.model, n_steps, State(y, v, q, qd, e), h)
        assert done == n_steps
        rows = np.array([self._join(h.y[t], h.yd[t], h.q[t], h.qd[t], h.e[t])
                         for t in range(n_steps)])
        return rows, self._join(y, v, q, qd, e)


CONTROLLERS = [
    GapController("pd", kp=5500.0, kd=50.0, current_gain=65.0),
    GapController("pd", kp=5500.0, kd=50.0, rate="absolute", current_gain=80.0),
    GapController("pid", kp=6000.0, kd=40.0, ki=2e4, derivative_filter=2e-3, current_lag=5e-3),
]


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=lambda c: f"{c.law}-{c.rate}")
def test_analytic_jacobian_matches_the_kernel(ctrl):
    # one RK4 step of the kernel is z -> z + dt f + ...; at an equilibrium its Jacobian is
    # exactly R(dt J) = I + dt J + (dt J)^2/2 + (dt J)^3/6 + (dt J)^4/24 with J the Jacobian
    # of the kernel's nonlinear rhs (every stage value is the equilibrium). Central
    # differences of the step against R(dt A) of the analytic A; tolerance 1e-6 of the
    # column's size (difference error O(h^2), h = 1e-6 of each state's scale)
    p, case, lin = _case(ctrl)
    dt = 1e-4
    K = KernelHover(case, p.x_front, lin, dt)
    _, z1 = K.run(lin.z0, 1)
    # the kernel starts in the same equilibrium: one step leaves it (round-off)
    assert np.abs(z1 - lin.z0).max() <= 1e-12 * np.abs(lin.z0).max()
    d0 = p.magnet.nominal_gap
    parts = lin.parts
    scale = np.concatenate([np.full(parts.nd, d0), np.full(parts.nd, 100 * d0),
                            np.full(parts.nq, d0), np.full(parts.nq, 100 * d0), lin.i0,
                            np.full(parts.nmag * parts.n_ctrl, d0)])
    n = lin.n_states
    S = np.empty((n, n))
    for c in range(n):
        h = 1e-6 * scale[c]
        zp, zm = lin.z0.copy(), lin.z0.copy()
        zp[c] += h
        zm[c] -= h
        S[:, c] = (K.run(zp, 1)[1] - K.run(zm, 1)[1]) / (2 * h)
    M = dt * lin.A
    R = np.eye(n) + M + M @ M / 2 + M @ M @ M / 6 + M @ M @ M @ M / 24
    D, E = S - np.eye(n), R - np.eye(n)
    size = np.maximum(np.abs(D).max(axis=0), np.abs(E).max(axis=0))
    assert np.all(np.abs(D - E).max(axis=0) <= 1e-6 * size)


def _fit(t, x):
    """Log-slope of the peaks of x(t) and the mean spacing of the peaks."""
    k = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    return np.polyfit(t[k], np.log(x[k]), 1)[0], np.mean(np.diff(t[k]))


@pytest.mark.parametrize("kd, verdict", [(50.0, "stable"), (20.0, "unstable")])
def test_kernel_hover_growth_rate_is_the_dominant_eigenvalue(kd, verdict):
    # the kernel's nonlinear hover from the equilibrium plus 1e-8 m of the dominant mode:
    # the magnet's motion decays (preset, kd = 50 A s/m) or grows (kd = 20: the Routh term
    # a k_d < k_p - i0/delta0) at Re(lambda) and oscillates at Im(lambda). Tolerance 2 % on
    # the rate and 1 % on the frequency: RK4 at |lambda| dt <= 0.02 errs by < 1e-7, the
    # peaks' fit over 5 periods by the other modes' residue (1e-3 of them excited)
    ctrl = replace(CONTROLLERS[0], kd=kd)
    p, case, lin = _case(ctrl)
    st = L.analyse(lin)
    assert st.verdict == verdict
    lam = st.eigenvalues[0] if st.eigenvalues[0].imag >= 0 else st.eigenvalues[1]
    dof = lin.labels.index("y:magnet1.1")
    z = lin.z0 + 1e-8 / abs(st.shape[dof]) * np.real(st.shape)
    dt = control.default_step(case)[0]
    T = 2 * np.pi / abs(lam.imag)
    n = int(round(5 * T / dt))
    rows, _ = K_run(case, p, lin, dt, z, n)
    t = np.arange(n) * dt
    rate, period = _fit(t, rows[:, dof] - lin.z0[dof])
    assert abs(rate - lam.real) <= 0.02 * abs(lam.real)
    assert abs(2 * np.pi / period - abs(lam.imag)) <= 0.01 * abs(lam.imag)


def K_run(case, p, lin, dt, z, n):
    return KernelHover(case, p.x_front, lin, dt).run(z, n)


def test_large_gain_and_light_beam_unstable_in_both():
    # k_p = 2e4 A/m (rigid-guideway Routh limit ~ 8700 A/m), and a beam 10x lighter under
    # absolute-velocity feedback: the linear analysis says unstable, and the public hover run
    # (ems.run.hover) from a 1 um gap error grows 100x (or ends at contact), while the
    # preset's decays below 0.1 um. The growth of the hover gap is within 2 % (measured
    # 0.02 % and 0.3 %) of the rate of the rightmost eigenvalue the uniform gap error excites
    # (the symmetric shapes: the two magnets stand symmetrically on the span); the fit window
    # holds a few periods with the next growing modes' residue.
    cases = {"preset": _case(),
             "large kp": _case(replace(CONTROLLERS[0], kp=2e4)),
             "light beam": _case(replace(CONTROLLERS[0], rate="absolute"),
                                 mass_per_length=40.0)}
    dur = {"preset": 3.0, "large kp": 0.6, "light beam": 1.5}
    for name, (p, case, lin) in cases.items():
        st = L.analyse(lin)
        r = hover(case, p.x_front, dur[name], gap_error=1e-6, stop_at_limits=False)
        g = np.abs(r.gap[0] - p.magnet.nominal_gap)
        if name == "preset":
            assert r.status == "ok", r.message
            assert st.verdict == "stable" and g[-r.time.size // 10:].max() < 1e-7
            continue
        # unstable: the gap error grows to 100x, or the run ends at contact / lift-off
        assert st.verdict == "unstable"
        assert r.status in ("ok", "contact", "loss_of_levitation")
        assert g.max() > 1e-4
        a, b = lin.labels.index("y:magnet1.1"), lin.labels.index("y:magnet1.2")
        sym = [lam for lam, v in zip(*_eig(lin), strict=True)
               if abs(v[a] - v[b]) <= 1e-6 * max(abs(v[a]), 1e-300) and lam.imag >= 0]
        lam = max(sym, key=lambda z: z.real)
        # the fit where the deviation is 1e-5 .. 3e-4 m: past the start's transient, before
        # the nonlinearity (3 % of the 10 mm gap) bends the growth
        t = r.time
        first = int(np.argmax(g > 1e-5))
        last = int(np.argmax(g > 3e-4))
        rate, _ = _fit(t[first:last], g[first:last])
        assert abs(rate - lam.real) <= 0.02 * lam.real, (name, rate, lam)


def _eig(lin):
    import scipy.linalg

    lam, vec = scipy.linalg.eig(lin.A)
    return lam, vec.T
