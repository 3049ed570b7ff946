"""A monotonic clock readable from compiled code, so solvers honour wall-time limits."""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

_CLOCK_MONOTONIC = 1  # Linux and the BSDs; macOS uses 6, see _clock_id


def _clock_id() -> int:
    import sys

    return 6 if sys.platform == "darwin" else _CLOCK_MONOTONIC


@intrinsic
def monotonic_seconds(typingctx):  # type: ignore[no-untyped-def]
    """Seconds [s] on the C library's monotonic clock (``clock_gettime``), as float64."""
    sig = types.float64()

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        i32, i64, f64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
        timespec = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(i32, [i32, timespec.as_pointer()])
        clock_gettime = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        spec = cgutils.alloca_once(builder, timespec)
        builder.call(clock_gettime, [ir.Constant(i32, _clock_id()), spec])
        zero = ir.Constant(i32, 0)
        sec = builder.load(builder.gep(spec, [zero, zero]))
        nsec = builder.load(builder.gep(spec, [zero, ir.Constant(i32, 1)]))
        return builder.fadd(builder.sitofp(sec, f64),
                            builder.fmul(builder.sitofp(nsec, f64), ir.Constant(f64, 1e-9)))

    return sig, codegen
