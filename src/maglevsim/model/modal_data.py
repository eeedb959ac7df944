"""User-supplied modal data as a guideway type: frequencies, damping and sampled mode shapes.

A finite-element model of a guideway unit gives its natural frequencies ``f_n`` (Hz) and its
mode shapes sampled at nodes ``x_k`` along the unit. :class:`ModalGuideway` is a
:class:`~maglevsim.Guideway` whose modes are those, so every run, sweep and result of maglevsim
takes it where it takes the built-in single or two-span unit. The kernel's equations are
unchanged (paper Eq. 25 with a uniform mass per length m, ``integral_unit phi_n^2 dx = L``,
Eq. 20)::

    q_n'' + 2 zeta_n w_n q_n' + w_n^2 q_n = (1 / (m L)) sum_j F_j phi_n(x_j)

**Interpolation.** Each sampled shape is interpolated by a natural cubic spline
(:class:`scipy.interpolate.CubicSpline`, ``phi'' = 0`` at the unit's ends: the ends of a unit are
pinned supports, where the bending moment ``-EI w''`` vanishes) and its slope is the spline's
derivative, so shapes and slopes are consistent (the slope is exactly the derivative of the
shape the kernel uses). For
a smooth shape sampled at spacing h the shape error is O(h^4) and the slope error O(h^3)
(de Boor 1978, "A practical guide to splines", Ch. IV-V); the test
``tests/test_modal_data.py`` measures it. At a constant speed over identical units the kernel
reads the shapes from its half-step table (:meth:`maglevsim.solver.System.shape_table`),
filled from :meth:`ModalGuideway.shapes`. Where it evaluates shapes in place (a single
passage over a viaduct, ``solver/single_pass.py``; an accelerating motion) it evaluates the
same spline from its knots and coefficients (:meth:`ModalGuideway.spline_coefficients`,
``solver/hooks.table_eval``: bisection for the piece, then Horner), so both paths carry the
spline's error only, no second interpolation (``tests/test_modal_cli.py``: equal to scipy's
evaluation to 1e-12). Constant-speed steps not aligned with the unit are still refused
(not yet: the vector kernel, which runs them, has no spline evaluation).

**Provenance.** :func:`load_modal_data` keeps the file's path and the SHA-256 of its bytes
(``source``, ``source_sha256``) and the normalisation it was read with: a case file written by
:func:`maglevsim.config.case_to_toml` names the file and its digest
(:mod:`maglevsim.config.modal`), a result file also stores the data
(:mod:`maglevsim.io.modal`).

**Normalisation (stated and checked).** The kernel needs ``(1/L) integral_unit phi_n^2 dx = 1``
(L: the span length; Eq. 20) with a uniform m. ``normalisation`` says what the data are:

* ``"unit"``: already so (the built-in modes' convention);
* ``"mass"``: mass-normalised, ``integral_unit m phi_n^2 dx = 1`` (a finite-element
  eigensolver's usual output, ``Phi^T M Phi = I``): scaled by ``sqrt(m L)``;
* ``"any"``: arbitrary scale: each mode is scaled to ``(1/L) integral phi_n^2 dx = 1``.

For ``"unit"`` and ``"mass"`` the integral of each interpolated shape (exact integral of the
spline) must equal the stated value within :data:`NORM_TOL`; for all three the modes must be
orthogonal, ``|integral phi_i phi_j dx| / L <= NORM_TOL`` (i != j): with a uniform m that is
what mass orthogonality means, and a table failing it is not a set of modes of such a beam.
The shapes must vanish at the supports (the unit's ends and, for a two-span unit, x = L).

Files (:func:`load_modal_data`): NPZ with arrays ``x`` (m, (n_x,)), ``shapes`` ((n_modes,
n_x)), ``frequencies`` (Hz, (n_modes,)) and optionally ``damping`` ((n_modes,)); or CSV whose
header is ``x_m,<mode names>``, whose next row is ``frequency_hz,f_1,...,f_n``, optionally a
row ``damping_ratio,zeta_1,...``, then one row per position (lines starting with ``#`` are
comments: where the data come from; :func:`write_modal_csv` writes this layout).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import ParameterError, check_choice, check_positive
from .guideway import KIND_TABLE, Guideway, ModalBasis

__all__ = ["ModalGuideway", "modal_guideway", "load_modal_data", "KIND_TABLE", "NORM_TOL",
           "NORMALISATIONS", "rebuild_modal_guideway", "write_modal_csv"]

#: tolerance of the normalisation and orthogonality checks (a judgement: far above the spline's
#: integration error of a smooth shape on any reasonable mesh, far below a wrong convention)
NORM_TOL = 1e-3
NORMALISATIONS = ("unit", "mass", "any")


@dataclass(frozen=True)
class ModalGuideway(Guideway):
    """A guideway unit whose modes are user data (see the module docstring).

    Built with :func:`modal_guideway` (or :func:`load_modal_data`), which checks the data.
    The fields of :class:`~maglevsim.Guideway` keep their meaning: ``span_length`` L and
    ``span_type`` fix the unit (L or 2L), ``mass_per_length`` m enters Eq. 25,
    ``bending_stiffness`` EI only the normalisations (``y_m = W L^3 / (48 EI)``, ``v_c``) and
    the budget's messages, ``n_modes`` is the number of modes given.

    Attributes
    ----------
    sample_x : tuple of float
        Positions of the samples along the unit, m, strictly increasing from 0 to the unit
        length.
    sample_shapes : tuple of tuple of float
        The shapes at ``sample_x``, normalised to ``(1/L) integral phi^2 dx = 1``, (n_modes,
        n_x).
    frequencies : tuple of float
        Natural frequencies, Hz, one per mode, increasing.
    modal_damping : tuple of float
        Damping ratio of each mode.
    """

    sample_x: tuple[float, ...] = ()
    sample_shapes: tuple[tuple[float, ...], ...] = ()
    frequencies: tuple[float, ...] = ()
    modal_damping: tuple[float, ...] = ()
    _digest: str = field(default="", repr=False)
    #: provenance (not compared: two units with the same data are the same guideway): the file
    #: the data were read from (:func:`load_modal_data`; "" when built from arrays), the SHA-256
    #: of its bytes, and the normalisation it was read with (its shapes are stored normalised)
    source: str = field(default="", compare=False)
    source_sha256: str = field(default="", compare=False)
    normalisation: str = field(default="unit", compare=False)

    @cached_property
    def _splines(self):
        from scipy.interpolate import CubicSpline

        return CubicSpline(np.array(self.sample_x), np.array(self.sample_shapes), axis=1,
                           bc_type="natural")

    @cached_property
    def modes(self) -> ModalBasis:
        """The user's modes (shape kind :data:`KIND_TABLE`)."""
        n = self.n_modes
        return ModalBasis(kind=np.full(n, KIND_TABLE, dtype=np.int64), lam=np.zeros(n),
                          amp=np.ones(n), freq_rad=2.0 * np.pi * np.array(self.frequencies),
                          damping_ratio=np.array(self.modal_damping))

    def shapes(self, x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Interpolated shapes (1) and their slopes (1/m) at ``x`` (m), (n_modes, len(x))."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        sp = self._splines
        return sp(x), sp(x, 1)

    def spline_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """The interpolating splines as the kernel evaluates them (``solver/hooks.table_eval``).

        Returns
        -------
        knots : ndarray, (n_x,)
            ``sample_x``, m.
        coeffs : ndarray, (4, n_x - 1, n_modes)
            On ``[x_k, x_{k+1}]``, with ``d = x - x_k``:
            ``phi_n(x) = ((c[0, k, n] d + c[1, k, n]) d + c[2, k, n]) d + c[3, k, n]``
            (1/m^3, 1/m^2, 1/m, 1), the same piecewise cubic as :meth:`shapes` (scipy's
            ``CubicSpline.c``), so the kernel's shapes and slopes are this spline's up to
            rounding.
        """
        sp = self._splines
        return (np.ascontiguousarray(sp.x, dtype=np.float64),
                np.ascontiguousarray(sp.c, dtype=np.float64))

    @property
    def first_frequency_rad(self) -> float:
        """The first user mode's circular frequency, rad/s."""
        return float(2.0 * np.pi * self.frequencies[0])


def _digest(xs: np.ndarray, phi: np.ndarray, f: np.ndarray, zeta: np.ndarray) -> str:
    """SHA-256 of the data a :class:`ModalGuideway` holds (its identity, compared)."""
    return hashlib.sha256(np.concatenate([xs, phi.ravel(), f, zeta]).tobytes()).hexdigest()


def _floats(name: str, value, ndim: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, "<not numbers>", f"an array of numbers ({ndim}-D)") from None
    if arr.ndim != ndim:
        raise ParameterError(name, f"<{arr.ndim}-D array of shape {arr.shape}>",
                             f"a {ndim}-D array of numbers")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, "<array with NaN or inf>", "finite numbers")
    return arr


def modal_guideway(x, shapes, frequencies, *, span_length: float, mass_per_length: float,
                   bending_stiffness: float | None = None, span_type: str = "single",
                   damping=0.03, normalisation: str = "unit") -> ModalGuideway:
    """A :class:`ModalGuideway` from sampled modal data, checked.

    Parameters
    ----------
    x : array_like, (n_x,)
        Sample positions along the unit, m: strictly increasing, from 0 to the unit length
        (``span_length``, or twice it for ``span_type="two-span"``), at least 4.
    shapes : array_like, (n_modes, n_x)
        Mode shapes at ``x`` (1 for ``"unit"`` / ``"any"``; kg^-1/2 for ``"mass"``).
    frequencies : array_like, (n_modes,)
        Natural frequencies, Hz, > 0 and increasing.
    span_length : float
        L, m.
    mass_per_length : float
        Uniform m, kg/m (Eq. 25).
    bending_stiffness : float, optional
        EI (N m^2) for the normalisations ``y_m`` and ``v_c`` only; default that of the
        uniform simply supported span with the same first frequency,
        ``EI = m (w_1 L^2 / pi^2)^2`` (Eq. 26 with lambda = pi).
    span_type : {"single", "two-span"}
    damping : float or array_like
        Modal damping ratio, one for all modes or one per mode, in [0, 1).
    normalisation : {"unit", "mass", "any"}
        What the shapes' scale is (module docstring); checked.

    Raises
    ------
    ParameterError
        Naming the argument: positions not strictly increasing or not covering the unit, a
        shape table whose size does not match ``x`` and ``frequencies``, a frequency <= 0 or
        not increasing, damping out of range, shapes not zero at the supports, not normalised
        as stated or not orthogonal.
    """
    L = check_positive("span_length", span_length)
    m = check_positive("mass_per_length", mass_per_length)
    check_choice("span_type", span_type, ("single", "two-span"))
    check_choice("normalisation", normalisation, NORMALISATIONS)
    xs = _floats("x", x, 1)
    phi = _floats("shapes", shapes, 2)
    f = _floats("frequencies", frequencies, 1)
    Lu = L * (2.0 if span_type == "two-span" else 1.0)
    if xs.size < 4:
        raise ParameterError("x", f"<{xs.size} positions>", "at least 4 sample positions")
    bad = np.flatnonzero(np.diff(xs) <= 0)
    if bad.size:
        i = int(bad[0])
        raise ParameterError("x", f"<... {xs[i]:g}, {xs[i + 1]:g} ... at index {i + 1}>",
                             "strictly increasing positions, m")
    tol = 1e-9 * Lu
    if abs(xs[0]) > tol or abs(xs[-1] - Lu) > tol:
        raise ParameterError("x", f"<from {xs[0]:g} to {xs[-1]:g}>",
                             f"positions from 0 to the unit length {Lu:g} m")
    if f.size < 1:
        raise ParameterError("frequencies", "[]", "at least one frequency, Hz")
    if np.any(f <= 0):
        i = int(np.flatnonzero(f <= 0)[0])
        raise ParameterError("frequencies", f"<{f[i]:g} at index {i}>",
                             "natural frequencies > 0, Hz")
    if np.any(np.diff(f) < 0):
        raise ParameterError("frequencies", "<not increasing>",
                             "frequencies in increasing order, Hz (modes ordered by frequency)")
    if phi.shape != (f.size, xs.size):
        raise ParameterError("shapes", f"<shape {phi.shape}>",
                             f"one row per frequency and one column per position: "
                             f"({f.size}, {xs.size})")
    zeta = np.array(damping, dtype=float) if np.ndim(damping) <= 1 else None
    if zeta is None or zeta.ndim == 1 and zeta.size != f.size:
        raise ParameterError("damping", f"<{np.size(damping)} values>",
                             f"one damping ratio, or one per mode ({f.size})")
    zeta = np.broadcast_to(zeta, f.shape).copy()
    if not np.all(np.isfinite(zeta)) or np.any(zeta < 0) or np.any(zeta >= 1):
        raise ParameterError("damping", f"<{zeta.min():g} .. {zeta.max():g}>",
                             "damping ratios in [0, 1)")
    from scipy.interpolate import CubicSpline

    sp = CubicSpline(xs, phi, axis=1, bc_type="natural")
    # Gram matrix of the interpolants: the product of two cubics (degree 6) integrated exactly
    # on each piece by 4-point Gauss-Legendre (exact to degree 7)
    g, wg = np.polynomial.legendre.leggauss(4)
    a, b = xs[:-1], xs[1:]
    pts = (0.5 * (b - a)[:, None] * g[None, :] + 0.5 * (a + b)[:, None]).ravel()
    wts = (0.5 * (b - a)[:, None] * wg[None, :]).ravel()
    vals = sp(pts)
    gram = (vals * wts) @ vals.T / L
    diag = np.diag(gram).copy()
    if normalisation == "mass":
        target = 1.0 / (m * L)
    elif normalisation == "unit":
        target = 1.0
    else:
        target = None
    if np.any(diag <= 0):
        raise ParameterError("shapes", f"<mode {int(np.argmin(diag)) + 1} is zero>",
                             "non-zero mode shapes")
    if target is not None:
        rel = np.abs(diag / target - 1.0)
        if rel.max() > NORM_TOL:
            k = int(np.argmax(rel))
            want = ("(1/L) integral phi^2 dx = 1" if normalisation == "unit"
                    else "integral m phi^2 dx = 1")
            raise ParameterError(
                "shapes", f"<mode {k + 1}: {diag[k] / target:.6g} x the stated norm>",
                f"shapes normalised as stated (normalisation={normalisation!r}: {want}, "
                f"within {NORM_TOL:g}); or normalisation='any' to scale them")
    scale = 1.0 / np.sqrt(diag)
    phi = phi * scale[:, None]
    gram = gram * np.outer(scale, scale)
    off = np.abs(gram - np.diag(np.diag(gram)))
    if off.max() > NORM_TOL:
        mi, mj = (int(a) for a in np.unravel_index(int(np.argmax(off)), off.shape))
        raise ParameterError("shapes", f"<modes {mi + 1} and {mj + 1}: (1/L) integral "
                             f"phi_i phi_j dx = {gram[mi, mj]:.3g}>",
                             f"orthogonal modes (uniform mass: |(1/L) integral phi_i phi_j dx|"
                             f" <= {NORM_TOL:g})")
    supports = [0.0, Lu] + ([L] if span_type == "two-span" else [])
    at = CubicSpline(xs, phi, axis=1, bc_type="natural")(np.array(supports))
    if np.abs(at).max() > NORM_TOL * np.abs(phi).max():
        mk, ms = (int(a) for a in np.unravel_index(int(np.argmax(np.abs(at))), at.shape))
        raise ParameterError("shapes", f"<mode {mk + 1}: {at[mk, ms]:.3g} at x = "
                             f"{supports[ms]:g} m>", "shapes that vanish at the supports")
    if bending_stiffness is None:
        ei = m * (2.0 * np.pi * f[0] * L**2 / np.pi**2) ** 2
    else:
        ei = check_positive("bending_stiffness", bending_stiffness)
    digest = _digest(xs, phi, f, zeta)
    return ModalGuideway(
        span_length=float(L), bending_stiffness=float(ei), mass_per_length=float(m),
        span_type=span_type, n_modes=int(f.size), damping_ratio=float(zeta.min()),
        sample_x=tuple(xs.tolist()), sample_shapes=tuple(tuple(r) for r in phi.tolist()),
        frequencies=tuple(f.tolist()), modal_damping=tuple(np.asarray(zeta).tolist()),
        _digest=digest, normalisation=normalisation)


def load_modal_data(path: str | Path, *, fallback_damping=None, **kwargs) -> ModalGuideway:
    """:func:`modal_guideway` from an NPZ or CSV file (module docstring); ``kwargs`` are
    :func:`modal_guideway`'s keywords (``span_length``, ``mass_per_length``, ...). The file's
    damping, if any, is used unless ``damping`` is given; without either, ``fallback_damping``
    if given (a case's damping ratio), else :func:`modal_guideway`'s default. The result keeps
    the file's path and the SHA-256 of its bytes (``source``, ``source_sha256``)."""
    p = Path(path)
    if not p.is_file():
        raise ParameterError("modal_data", str(p), "an existing .npz or .csv file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ParameterError("modal_data", str(p),
                             f"a readable .npz or .csv file ({exc.strerror or exc})") from None
    if p.suffix.lower() == ".npz":
        import io

        try:
            npz = np.load(io.BytesIO(raw), allow_pickle=False)
        except (ValueError, OSError) as exc:
            raise ParameterError("modal_data", str(p), f"an NPZ file written by numpy "
                                 f"({' '.join(str(exc).split())})") from None
        with npz as d:
            missing = [k for k in ("x", "shapes", "frequencies") if k not in d]
            if missing:
                raise ParameterError("modal_data", str(p),
                                     f"an NPZ file with arrays x, shapes, frequencies "
                                     f"(missing: {', '.join(missing)})")
            x, shapes, freq = d["x"], d["shapes"], d["frequencies"]
            if "damping" in d and "damping" not in kwargs:
                kwargs["damping"] = d["damping"]
    elif p.suffix.lower() == ".csv":
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ParameterError("modal_data", str(p), f"a UTF-8 CSV file ({exc.reason})") \
                from None
        rows = [r.split(",") for r in text.splitlines()
                if r.strip() and not r.lstrip().startswith("#")]  # '#': a comment line
        if len(rows) < 3 or rows[1][0].strip() != "frequency_hz":
            raise ParameterError("modal_data", str(p), "a CSV file: header x_m,<modes>; a row "
                                 "frequency_hz,...; optionally damping_ratio,...; then data")
        bad = [i for i, r in enumerate(rows) if len(r) != len(rows[0])]
        if bad:
            raise ParameterError("modal_data", str(p), f"the same number of columns in every "
                                 f"row ({len(rows[0])} in the header, {len(rows[bad[0]])} in "
                                 f"row {bad[0] + 1} of the table)")
        try:
            freq = np.array(rows[1][1:], dtype=float)
            k = 2
            if rows[2][0].strip() == "damping_ratio":
                if "damping" not in kwargs:
                    kwargs["damping"] = np.array(rows[2][1:], dtype=float)
                k = 3
            data = np.array(rows[k:], dtype=float)
        except ValueError as exc:
            raise ParameterError("modal_data", str(p), f"numbers in every data cell ({exc})") \
                from None
        if data.ndim != 2 or data.shape[1] != len(rows[0]):
            raise ParameterError("modal_data", str(p), "the same number of columns in every row")
        x, shapes = data[:, 0], data[:, 1:].T
    else:
        raise ParameterError("modal_data", str(p), "a .npz or .csv file")
    if "damping" not in kwargs and fallback_damping is not None:
        kwargs["damping"] = fallback_damping
    mg = modal_guideway(x, shapes, freq, **kwargs)
    # provenance (not compared): the file and the SHA-256 of its bytes
    return replace(mg, source=str(p), source_sha256=hashlib.sha256(raw).hexdigest())


def rebuild_modal_guideway(x, shapes, frequencies, *, damping, source: str = "",
                           source_sha256: str = "", normalisation: str = "unit",
                           **kwargs) -> ModalGuideway:
    """A :class:`ModalGuideway` from the arrays it holds (``sample_x``, ``sample_shapes``,
    ``frequencies``, ``modal_damping``), as a result file stores them: checked as
    :func:`modal_guideway` does (``normalisation="unit"``: they are normalised), the shapes
    kept bit for bit (a second normalisation would change their last bits), with the
    provenance given (``normalisation``: the one the original file was read with)."""
    mg = modal_guideway(x, shapes, frequencies, damping=damping, normalisation="unit", **kwargs)
    phi = _floats("shapes", shapes, 2)
    digest = _digest(np.array(mg.sample_x), phi, np.array(mg.frequencies),
                     np.array(mg.modal_damping))
    return replace(mg, sample_shapes=tuple(tuple(r) for r in phi.tolist()), _digest=digest,
                   source=str(source), source_sha256=str(source_sha256),
                   normalisation=str(normalisation))


def write_modal_csv(path: str | Path, x, shapes, frequencies, damping=None,
                    comment: str = "") -> Path:
    """Write modal data as the CSV :func:`load_modal_data` reads (module docstring): header
    ``x_m,mode1,...``, the row ``frequency_hz,...``, the optional row ``damping_ratio,...``,
    then one row per position; floats written with ``repr`` (they read back exactly).
    ``comment`` (where the data come from) is written first, each line behind ``# `` (lines
    :func:`load_modal_data` skips). Returns ``path``."""
    xs = _floats("x", x, 1)
    phi = _floats("shapes", shapes, 2)
    f = _floats("frequencies", frequencies, 1)
    if phi.shape != (f.size, xs.size):
        raise ParameterError("shapes", f"<shape {phi.shape}>",
                             f"one row per frequency and one column per position: "
                             f"({f.size}, {xs.size})")
    rows = [f"# {line}".rstrip() for line in comment.splitlines()]
    rows += ["x_m," + ",".join(f"mode{i + 1}" for i in range(f.size)),
            "frequency_hz," + ",".join(repr(float(v)) for v in f)]
    if damping is not None:
        z = np.broadcast_to(np.asarray(damping, dtype=float), f.shape)
        rows.append("damping_ratio," + ",".join(repr(float(v)) for v in z))
    rows += [",".join(repr(float(v)) for v in (xi, *col)) for xi, col in zip(xs, phi.T,
                                                                              strict=True)]
    p = Path(path)
    p.write_text("\n".join(rows) + "\n")
    return p
