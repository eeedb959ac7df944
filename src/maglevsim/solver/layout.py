"""Shape and slot bookkeeping for the compiled kernels (numba, inlined into :mod:`.vector`).

Mode shapes at the stage positions (from the half-step table or evaluated directly), the slot
and table row each magnet is on (tracked incrementally), the register transpose of table rows
into the modes x magnets layout of the vector lanes, and the slot layout of the lanes.
"""

from __future__ import annotations

import math

from numba import njit

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)
from .hooks import shape_eval
from .simd import VW, ld, st, vload, vload2x2, vstore, vunpackhi, vunpacklo

__all__ = ["_ceil4",
           "_shapes_direct", "_track_table", "_transpose", "_copy", "_lane_slots"]


@njit(cache=True, inline="always")
def _ceil4(n):
    return ((n + VW - 1) // VW) * VW


# ------------------------------------------------------------------ shapes
@njit(cache=True, inline="always")
def _shapes_direct(x_stage, x_mid, offs, unit_len, n_slots, kind, lam, amp, slam, span, stage,
                   lanes, TP, TD, SL, RL):
    """Shapes at every magnet for one stage time, evaluated at the float positions.

    Magnet m's shapes go to row ``stage * lanes + m`` of ``TP``/``TD`` (``RL[stage * lanes +
    m]``, stage 0, 1, 2: step start, midpoint, end); its slot
    (``SL[m]``, -1 off the guideway) is chosen from the midpoint position.
    """
    for m in range(offs.size):
        row = stage * lanes + m
        RL[row] = row
        xm = x_mid - offs[m]
        if xm < 0.0:
            SL[m] = -1
            continue
        unit = math.floor(xm / unit_len)
        SL[m] = int(unit) % n_slots
        xi = (x_stage - offs[m]) - unit * unit_len
        shape_eval(xi, span, kind, lam, amp, slam, TP, TD, row)


@njit(cache=True, inline="always")
def _track_table(i, h_mid0, moff, two_n, n_slots, n_rows, RMID, SL, RL, lanes):
    """Slots and table rows of every magnet for step ``i`` (aligned steps, shape table).

    The front magnet is at half step ``h_mid0 + 2 i`` at the step's midpoint, magnet m
    ``moff[m]`` half steps behind it; a unit is ``two_n`` half steps long. The unit is decided
    from the midpoint, ``unit = hm // two_n``; the rows of the step start, midpoint and end are
    ``hm - unit two_n - 1, + 0, + 1`` (the first wraps to the last row when negative, as a
    negative index would), in ``RL[m]``, ``RL[lanes + m]``, ``RL[2 lanes + m]`` (row 0 off the
    guideway). Tracked incrementally from the previous step: no division per step. Returns
    whether a slot changed (always on the first step) and whether every step-start row is the
    previous step-end row (never on the first step).
    """
    changed = i == 0
    same = i > 0
    for m in range(moff.size):
        hm = h_mid0 - moff[m] + 2 * i
        if hm < 0:
            SL[m] = -1
            same = same and RL[2 * lanes + m] == 0
            RL[m] = 0
            RL[lanes + m] = 0
            RL[2 * lanes + m] = 0
            continue
        if i == 0 or SL[m] < 0:
            changed = True
            unit = hm // two_n
            s = unit % n_slots
            r = hm - unit * two_n
        else:
            r = RMID[m] + 2
            s = SL[m]
            while r >= two_n:
                r -= two_n
                s += 1
                if s == n_slots:
                    s = 0
                changed = True
        SL[m] = s
        RMID[m] = r
        ka = r - 1
        if ka < 0:
            ka += n_rows
        same = same and RL[2 * lanes + m] == ka
        RL[m] = ka
        RL[lanes + m] = r
        RL[2 * lanes + m] = r + 1
    return changed, same


@njit(cache=True, inline="always")
def _transpose(TP, TD, RL, ro, nm, nmp, lanes, LB, lb):
    """Rows ``RL[ro + m]`` of the row tables (modes padded to ``nmp``) into lanes layout at
    ``lb``: ``LB[lb + n lanes + m] = TP[r, n]``, ``LB[lb + (nmp + n) lanes + m] = TD[r, n]``
    for the ``nm`` modes (rows of padding modes are left as they are).

    4 magnets x 4 modes at a time (x 2 for a last pair of modes), transposed in registers:
    two 2-wide loads per vector, then unpack low / high."""
    db = nmp * lanes
    for b in range(0, lanes, VW):
        ra = ld(RL, ro + b) * nmp
        rb = ld(RL, ro + b + 1) * nmp
        rc = ld(RL, ro + b + 2) * nmp
        rd = ld(RL, ro + b + 3) * nmp
        for j in range(0, nm, VW):
            o = lb + j * lanes + b
            t0 = vload2x2(TP, ra + j, rc + j)
            t1 = vload2x2(TP, rb + j, rd + j)
            vstore(LB, o, vunpacklo(t0, t1))
            vstore(LB, o + lanes, vunpackhi(t0, t1))
            d0 = vload2x2(TD, ra + j, rc + j)
            d1 = vload2x2(TD, rb + j, rd + j)
            vstore(LB, db + o, vunpacklo(d0, d1))
            vstore(LB, db + o + lanes, vunpackhi(d0, d1))
            if j + 2 < nm:
                t2 = vload2x2(TP, ra + j + 2, rc + j + 2)
                t3 = vload2x2(TP, rb + j + 2, rd + j + 2)
                vstore(LB, o + 2 * lanes, vunpacklo(t2, t3))
                vstore(LB, o + 3 * lanes, vunpackhi(t2, t3))
                d2 = vload2x2(TD, ra + j + 2, rc + j + 2)
                d3 = vload2x2(TD, rb + j + 2, rd + j + 2)
                vstore(LB, db + o + 2 * lanes, vunpacklo(d2, d3))
                vstore(LB, db + o + 3 * lanes, vunpackhi(d2, d3))


@njit(cache=True, inline="always")
def _copy(dst, do, src, so, n):
    """``dst.flat[do : do + n] = src.flat[so : so + n]``, 4 at a time."""
    j = 0
    while j + VW <= n:
        vstore(dst, do + j, vload(src, so + j))
        j += VW
    while j < n:
        st(dst, do + j, ld(src, so + j))
        j += 1


@njit(cache=True, inline="always")
def _lane_slots(SL, n_slots, nmp, loff, boff, bkind, bmask, runs):
    """Slot offset per lane (the zero slot ``n_slots`` off the guideway and for padding).

    Per block of 4 lanes: ``bkind`` 0 if all on one slot (offset ``boff[b]``), 1 if on two
    (``boff[b]`` the first lane's, ``boff[nb + b]`` the other, ``bmask`` 1 on the lanes of the
    first), 2 otherwise. ``runs[0]`` is the number of runs of consecutive magnets on one slot,
    run r being magnets ``runs[3 r + 1] .. runs[3 r + 2] - 1`` on slot offset ``runs[3 r + 3]``
    (magnets off the guideway are in no run).
    """
    nmag = SL.size
    zero = n_slots * nmp
    for m in range(loff.size):
        o = zero
        if m < nmag and SL[m] >= 0:
            o = SL[m] * nmp
        loff[m] = o
    nb = bkind.size
    for b in range(nb):
        o1 = loff[VW * b]
        o2 = o1
        kind = 0
        for j in range(1, VW):
            o = loff[VW * b + j]
            if o != o1:
                if kind == 0:
                    kind = 1
                    o2 = o
                elif o != o2:
                    kind = 2
        boff[b] = o1
        boff[nb + b] = o2
        bkind[b] = kind
        for j in range(VW):
            bmask[VW * b + j] = 1.0 if loff[VW * b + j] == o1 else 0.0
    nr = 0
    m = 0
    while m < nmag:
        if SL[m] < 0:
            m += 1
            continue
        lo = m
        while m < nmag and SL[m] == SL[lo]:
            m += 1
        runs[3 * nr + 1] = lo
        runs[3 * nr + 2] = m
        runs[3 * nr + 3] = SL[lo] * nmp
        nr += 1
    runs[0] = nr
