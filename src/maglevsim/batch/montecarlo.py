"""Monte Carlo over rough-guideway profiles: ``samples`` seeds from one master seed.

Sample ``i`` runs :func:`maglevsim.runs.rough.simulate_rough` with the ``i``-th child of
``numpy.random.SeedSequence(master_seed).spawn(samples)`` (:func:`maglevsim.model.irregularity.
rng_of`); the samples run serially, in a process pool or on Dask through
:func:`maglevsim.batch.sweep.run_points` (the sweep's machinery: same pool, interrupt handling and
Dask client), each worker getting plain picklable data and returning the sample's statistics.
The same master seed gives the same bits serially and in parallel; the result holds every
sample's statistics and their mean, standard deviation and percentiles.

This module is physics-side (numpy; pandas only inside :meth:`MonteCarloResult.to_dataframe`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import ParameterError, check_choice, check_int
from ..model.case import Case
from ..model.irregularity import Irregularity
from ..runs.rough import STATISTICS, simulate_rough
from ..runs.steady import check_case, resolve_speed

__all__ = ["MonteCarloResult", "monte_carlo", "PERCENTILES", "sample_statistics"]

#: the percentiles reported of every statistic
PERCENTILES = (5.0, 50.0, 95.0)


def sample_statistics(payload: tuple) -> dict:
    """Work function of one sample (module level: sent to worker processes by reference):
    ``(case, coupling, speed, _)`` -> the statistics as plain lists."""
    case, coupling, speed, _ = payload
    res = simulate_rough(case, speed=speed, coupling=coupling)
    st = res.statistics
    out: dict[str, Any] = {k: np.asarray(st[k], dtype=float).tolist() for k in STATISTICS}
    out["iso_band"] = list(st["iso_band"])
    out["en_band"] = list(st["en_band"])
    out["sample"] = res.sample
    out["profile_rms"] = float(np.sqrt(np.mean(res.profile_r**2)))
    return out


@dataclass(eq=False)
class MonteCarloResult:
    """The statistics of ``samples`` rough runs of one case at one speed.

    Attributes
    ----------
    case : Case
    speed : float
        m/s.
    coupling : str
    master_seed : int
    values : dict
        Statistic -> ndarray (n_samples, n_cars) (:data:`maglevsim.runs.rough.STATISTICS`).
    iso_band, en_band : list of list of str
        Per sample, per car.
    profile_rms : ndarray (n_samples,)
        r.m.s. of each sample's profile, m.
    """

    case: Case
    speed: float
    coupling: str
    master_seed: int
    values: dict
    iso_band: list
    en_band: list
    profile_rms: np.ndarray

    @property
    def samples(self) -> int:
        return int(self.profile_rms.size)

    def mean(self, name: str) -> np.ndarray:
        """Mean over the samples of a statistic, per car."""
        return np.mean(self.values[name], axis=0)

    def std(self, name: str) -> np.ndarray:
        """Sample standard deviation (ddof = 1; 0 for one sample), per car."""
        v = self.values[name]
        return np.std(v, axis=0, ddof=1) if v.shape[0] > 1 else np.zeros(v.shape[1])

    def percentile(self, name: str, q: float) -> np.ndarray:
        """Percentile ``q`` (0-100, linear interpolation) over the samples, per car."""
        return np.percentile(self.values[name], q, axis=0)

    def summary(self) -> dict:
        """JSON-able: per statistic and car, mean, std and :data:`PERCENTILES`."""
        out: dict[str, Any] = {"case": self.case.name, "speed": self.speed,
                               "coupling": self.coupling, "samples": self.samples,
                               "master_seed": self.master_seed}
        for name in STATISTICS:
            out[name] = {"mean": self.mean(name).tolist(), "std": self.std(name).tolist(),
                         **{f"p{q:g}": self.percentile(name, q).tolist()
                            for q in PERCENTILES}}
        return out

    def to_dataframe(self, which: str = "summary"):
        """``"summary"``: rows (statistic, car), columns mean, std, p5, p50, p95;
        ``"samples"``: rows (sample, car), a column per statistic."""
        import pandas as pd

        which = check_choice("which", which, ("summary", "samples"))
        n_cars = next(iter(self.values.values())).shape[1]
        if which == "samples":
            idx = pd.MultiIndex.from_product([range(self.samples), range(1, n_cars + 1)],
                                             names=["sample", "car"])
            df = pd.DataFrame({k: self.values[k].ravel() for k in STATISTICS}, index=idx)
        else:
            rows = []
            for name in STATISTICS:
                for c in range(n_cars):
                    rows.append({"statistic": name, "car": c + 1,
                                 "mean": self.mean(name)[c], "std": self.std(name)[c],
                                 **{f"p{q:g}": self.percentile(name, q)[c]
                                    for q in PERCENTILES}})
            df = pd.DataFrame(rows).set_index(["statistic", "car"])
        df.attrs["units"] = {k: u for k, (u, _) in STATISTICS.items()}
        return df

    def __repr__(self) -> str:
        return (f"MonteCarloResult({self.case.name or 'case'} at {self.speed:g} m/s, "
                f"{self.samples} samples of master seed {self.master_seed}; a_w mean "
                + ", ".join(f"{x:.3g}" for x in self.mean("a_w")) + " m/s^2)")


def monte_carlo(case: Case, speed: float | None = None, *, speed_ratio: float | None = None,
                coupling: str = "coupled", samples: int | None = None,
                master_seed: int | None = None, workers: int = 1,
                scheduler: str = "processes", address: Any = None,
                progress: Callable[[int, int], None] | None = None) -> MonteCarloResult:
    """Run ``samples`` profiles of ``case.irregularity`` at one speed.

    Parameters
    ----------
    case : Case
        With ``irregularity`` set (its ``samples`` and ``master_seed`` unless given here).
    speed, speed_ratio : float, optional
        m/s or v / v_c (exactly one).
    coupling : str
    samples : int, optional
        Default ``case.irregularity.samples``.
    master_seed : int, optional
        Default ``case.irregularity.master_seed``, else its ``seed``.
    workers, scheduler, address
        As for :func:`maglevsim.batch.sweep.sweep`.
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    MonteCarloResult
    """
    from .points import SCHEDULERS
    from .runner import run_points

    check_case(case)
    irr = case.irregularity
    if not isinstance(irr, Irregularity):
        raise ParameterError("irregularity", None, "an [irregularity] table for a Monte "
                             "Carlo run")
    v = resolve_speed(case, speed, speed_ratio)
    scheduler = check_choice("scheduler", scheduler, SCHEDULERS)
    workers = check_int("workers", workers, 1, 4096)
    changes: dict[str, Any] = {}
    if samples is not None:
        changes["samples"] = samples
    if master_seed is not None:
        changes["master_seed"] = master_seed
    irr = irr.with_changes(**changes) if changes else irr
    master = irr.seed if irr.master_seed is None else irr.master_seed
    irr = replace(irr, master_seed=int(master))
    items = [(replace(case, irregularity=replace(irr, sample=i)), coupling, v)
             for i in range(irr.samples)]
    points = run_points(items, workers=workers, scheduler=scheduler, address=address,
                        progress=progress, work=sample_statistics)
    values = {k: np.array([p[k] for p in points], dtype=float) for k in STATISTICS}
    return MonteCarloResult(
        case=replace(case, irregularity=irr), speed=v, coupling=coupling,
        master_seed=int(master), values=values,
        iso_band=[p["iso_band"] for p in points], en_band=[p["en_band"] for p in points],
        profile_rms=np.array([p["profile_rms"] for p in points]))
