"""Explicit 4-wide float64 vectors for the compiled kernels (numba extension).

An LLVM ``<4 x double>`` type (:class:`Vec4Type`) with load, store, broadcast, shuffle and
select intrinsics and lane-wise ``+ - *``. Lane-wise arithmetic rounds exactly like scalar code
(no FMA, no reassociation), so a vector holds 4 independent scalar computations and the kernels
give bit-for-bit the results of plain scalar loops. With ``NUMBA_DISABLE_JIT=1`` the same
operations run on 4-element NumPy arrays.

numba's cache of the kernels is keyed on this module too (:mod:`._cache`).
"""

from __future__ import annotations

import operator

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic, models, overload, register_model

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)

__all__ = ["VW", "Vec4Type", "vload", "vstore", "ld", "st", "vbcast", "vset", "vload2x2",
           "vunpacklo", "vunpackhi", "vselect"]

#: lanes of the explicit vectors (float64 per vector)
VW = 4


# ------------------------------------------------------------------ explicit 4-wide vectors
class Vec4Type(types.Type):
    """Four float64 lanes held in one LLVM ``<4 x double>`` value (a 256-bit register)."""

    def __init__(self) -> None:
        super().__init__(name="Vec4")


vec4 = Vec4Type()
_LL_V4 = ir.VectorType(ir.DoubleType(), VW)
_I32 = ir.IntType(32)


@register_model(Vec4Type)
class _Vec4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _LL_V4)


def _f64_c_array(a) -> bool:
    return isinstance(a, types.Array) and a.dtype == types.float64 and a.layout == "C"


def _vec_ptr(context, builder, aty, arr, i):
    ary = context.make_array(aty)(context, builder, arr)
    return builder.bitcast(builder.gep(ary.data, [i]), _LL_V4.as_pointer())


@intrinsic
def vload(typingctx, arr, i):
    """Lanes ``arr.flat[i : i + 4]`` (C-contiguous float64; no bounds or wraparound check)."""
    if not (_f64_c_array(arr) and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        return builder.load(_vec_ptr(context, builder, sig.args[0], args[0], args[1]), align=8)

    return vec4(arr, i), codegen


@intrinsic
def vstore(typingctx, arr, i, val):
    """``arr.flat[i : i + 4] = val`` (C-contiguous float64; no bounds or wraparound check)."""
    if not (_f64_c_array(arr) and isinstance(i, types.Integer) and isinstance(val, Vec4Type)):
        return None

    def codegen(context, builder, sig, args):
        builder.store(args[2], _vec_ptr(context, builder, sig.args[0], args[0], args[1]),
                      align=8)
        return context.get_dummy_value()

    return types.none(arr, i, val), codegen


def _c_array(a) -> bool:
    return isinstance(a, types.Array) and isinstance(a.dtype, types.Number) and a.layout == "C"


@intrinsic
def ld(typingctx, arr, i):
    """``arr.flat[i]`` (C-contiguous numeric array; no bounds or wraparound check)."""
    if not (_c_array(arr) and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        return builder.load(builder.gep(ary.data, [args[1]]))

    return arr.dtype(arr, i), codegen


@intrinsic
def st(typingctx, arr, i, x):
    """``arr.flat[i] = x`` (C-contiguous float64; no bounds or wraparound check)."""
    if not (_f64_c_array(arr) and isinstance(i, types.Integer) and isinstance(x, types.Number)):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        s = context.cast(builder, args[2], sig.args[2], types.float64)
        builder.store(s, builder.gep(ary.data, [args[1]]), align=8)
        return context.get_dummy_value()

    return types.none(arr, i, x), codegen


@intrinsic
def vbcast(typingctx, x):
    """All four lanes equal to ``x``."""
    if not isinstance(x, types.Number):
        return None

    def codegen(context, builder, sig, args):
        s = context.cast(builder, args[0], sig.args[0], types.float64)
        out = ir.Constant(_LL_V4, ir.Undefined)
        for j in range(VW):
            out = builder.insert_element(out, s, ir.Constant(_I32, j))
        return out

    return vec4(x), codegen


@intrinsic
def vset(typingctx, a, b, c, d):
    """Lanes ``(a, b, c, d)``."""
    if not all(isinstance(t, types.Number) for t in (a, b, c, d)):
        return None

    def codegen(context, builder, sig, args):
        out = ir.Constant(_LL_V4, ir.Undefined)
        for j in range(VW):
            s = context.cast(builder, args[j], sig.args[j], types.float64)
            out = builder.insert_element(out, s, ir.Constant(_I32, j))
        return out

    return vec4(a, b, c, d), codegen


def _mask(*lanes):
    return ir.Constant(ir.VectorType(_I32, len(lanes)), [ir.Constant(_I32, k) for k in lanes])


@intrinsic
def vload2x2(typingctx, arr, i, j):
    """Lanes ``(arr.flat[i], arr.flat[i + 1], arr.flat[j], arr.flat[j + 1])`` (two 2-wide
    loads; C-contiguous float64, no bounds or wraparound check)."""
    if not (_f64_c_array(arr) and isinstance(i, types.Integer) and isinstance(j, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        v2p = ir.VectorType(ir.DoubleType(), 2).as_pointer()
        lo = builder.load(builder.bitcast(builder.gep(ary.data, [args[1]]), v2p), align=8)
        hi = builder.load(builder.bitcast(builder.gep(ary.data, [args[2]]), v2p), align=8)
        return builder.shuffle_vector(lo, hi, _mask(0, 1, 2, 3))

    return vec4(arr, i, j), codegen


@intrinsic
def vunpacklo(typingctx, a, b):
    """``(a0, b0, a2, b2)``."""
    if not (isinstance(a, Vec4Type) and isinstance(b, Vec4Type)):
        return None

    def codegen(context, builder, sig, args):
        return builder.shuffle_vector(args[0], args[1], _mask(0, 4, 2, 6))

    return vec4(a, b), codegen


@intrinsic
def vunpackhi(typingctx, a, b):
    """``(a1, b1, a3, b3)``."""
    if not (isinstance(a, Vec4Type) and isinstance(b, Vec4Type)):
        return None

    def codegen(context, builder, sig, args):
        return builder.shuffle_vector(args[0], args[1], _mask(1, 5, 3, 7))

    return vec4(a, b), codegen


@intrinsic
def vselect(typingctx, mask, a, b):
    """Lane-wise ``a if mask != 0 else b`` (a blend; no arithmetic on the values)."""
    if not all(isinstance(t, Vec4Type) for t in (mask, a, b)):
        return None

    def codegen(context, builder, sig, args):
        zero = ir.Constant(_LL_V4, [ir.Constant(ir.DoubleType(), 0.0)] * VW)
        return builder.select(builder.fcmp_unordered("!=", args[0], zero), args[1], args[2])

    return vec4(mask, a, b), codegen


@intrinsic
def _vadd(typingctx, a, b):
    if not (isinstance(a, Vec4Type) and isinstance(b, Vec4Type)):
        return None
    return vec4(a, b), lambda context, builder, sig, args: builder.fadd(args[0], args[1])


@intrinsic
def _vsub(typingctx, a, b):
    if not (isinstance(a, Vec4Type) and isinstance(b, Vec4Type)):
        return None
    return vec4(a, b), lambda context, builder, sig, args: builder.fsub(args[0], args[1])


@intrinsic
def _vmul(typingctx, a, b):
    if not (isinstance(a, Vec4Type) and isinstance(b, Vec4Type)):
        return None
    return vec4(a, b), lambda context, builder, sig, args: builder.fmul(args[0], args[1])


@overload(operator.add)
def _ol_vadd(a, b):
    if isinstance(a, Vec4Type) and isinstance(b, Vec4Type):
        return lambda a, b: _vadd(a, b)


@overload(operator.sub)
def _ol_vsub(a, b):
    if isinstance(a, Vec4Type) and isinstance(b, Vec4Type):
        return lambda a, b: _vsub(a, b)


@overload(operator.mul)
def _ol_vmul(a, b):
    if isinstance(a, Vec4Type) and isinstance(b, Vec4Type):
        return lambda a, b: _vmul(a, b)


if numba.config.DISABLE_JIT:  # pragma: no cover - pure-Python debugging runs
    # the same operations on 4-element NumPy arrays (elementwise IEEE arithmetic, identical
    # results); C-contiguous arrays only, as for the intrinsics
    def vload(arr, i):
        return arr.reshape(-1)[i:i + VW].copy()

    def vstore(arr, i, val):
        arr.reshape(-1)[i:i + VW] = val

    def ld(arr, i):
        return arr.reshape(-1)[i]

    def st(arr, i, x):
        arr.reshape(-1)[i] = x

    def vbcast(x):
        return np.full(VW, float(x))

    def vset(a, b, c, d):
        return np.array([a, b, c, d], dtype=np.float64)

    def vload2x2(arr, i, j):
        flat = arr.reshape(-1)
        return np.concatenate((flat[i:i + 2], flat[j:j + 2]))

    def vunpacklo(a, b):
        return np.array([a[0], b[0], a[2], b[2]])

    def vunpackhi(a, b):
        return np.array([a[1], b[1], a[3], b[3]])

    def vselect(mask, a, b):
        return np.where(mask != 0.0, a, b)
