"""The one place that sets numba's jit options for every kernel of the core.

Kernels are pure functions on floats and preallocated arrays: no I/O, no wall clock,
no module state changed. ``cache=True`` keeps the first-run compile cost to one-off;
``nogil=True`` lets the cockpit server keep serving while a kernel runs.
"""

import llvmlite.binding as llvm
import numba

# LLVM vectorizes a loop over arrays only if it can check at run time that the arrays it writes
# do not overlap the ones it reads; it gives up past 8 such checks. The loops over many runs
# (sim_core.digital.fan) read and write a row of several [quantity, run] arrays per quantity
# and need a few hundred: one pass of checks per loop, against the loop's thousands of
# iterations. Set before any kernel compiles (every kernel module imports this one).
llvm.set_option("", "--runtime-memory-check-threshold=512")
llvm.set_option("", "--vectorize-memory-check-threshold=512")

# Three of fastmath's licences, measured 7 % faster on the hybrid loop: "contract" (fused
# multiply-add), "arcp" (x / y may become x * (1 / y)), "nsz" (the sign of a zero is not kept).
# Each rounds differently from the plain expression but the same way every time for one build
# on one CPU, so a live run and its replay still agree to the bit. "nnan" and "ninf" stay off:
# the machine's NaN checks (a fault, END_NONFINITE) must see a NaN.
OPTIONS = dict(cache=True, nogil=True, fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
kernel = numba.njit(**OPTIONS)

# the same, inlined into its callers at numba's IR level: for the small kernels of the analog
# loop, which runs ~1,000 times per simulated second. A call that is not inlined passes every
# array argument as its seven fields (and pays the error-status check); LLVM does not inline
# them on its own (measured: the loop's calls to analog_rates and the like stayed calls)
inline_kernel = numba.njit(**OPTIONS, inline="always")

# the passes over many runs (sim_core.hybrid_fan) without numba's reference counting: they
# allocate nothing and only borrow their arrays, and the counts numba keeps for the arrays the
# inlined laws receive (not pruned where a law branches) are calls inside the loop, which stop
# LLVM vectorizing it
pass_kernel = numba.njit(**OPTIONS, _nrt=False)

# The analog step, which the one-run machine (machine_kernel.run_machine) flies as one loop body
# and the hybrid fan (sim_core.hybrid_fan) as SIMD passes over the runs, compiled with none of
# fastmath's licences: each licence lets LLVM round by the shape of the code around an operation
# (a multiply and an add fused where both sit in one block, a division by a divisor used twice
# turned into a reciprocal), so the same expression gave other last bits in the two. Without
# them every operation is IEEE's, the same in a scalar loop, a SIMD lane or another split of the
# passes, and a fan run equals the run flown alone to the bit by construction. The small kernels
# the step calls are inline_kernels, which take their caller's flags. Beware: numba compiles a
# kernel that a caller's compilation meets first with the caller's fastmath, not its own when
# it has none (seen: an exact pass compiled from a fastmath caller did fuse), so an exact kernel
# is only called from exact ones (or from Python).
EXACT_OPTIONS = dict(cache=True, nogil=True, error_model="numpy")
exact_kernel = numba.njit(**EXACT_OPTIONS)
exact_pass_kernel = numba.njit(**EXACT_OPTIONS, _nrt=False)
