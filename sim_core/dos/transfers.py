"""The DOS 350's A-D and D-A transfers as pure kernels: converters, the hold, the delay compensation.

Converters
    ``quantize(value, full_scale, bits)`` is one A-D or D-A converter of ``bits`` bits, sign
    included, two's complement over +/- full_scale: one LSB is full_scale / 2**(bits - 1), the
    value is rounded to the nearest level (ties upward) and saturates at the end codes, -full_scale
    and +full_scale - 1 LSB (two's complement has one more negative code than positive ones).
    ``bits <= 0`` is an ideal converter: the value passes through untouched. The seeds give no
    converter word length, so the caller chooses it.

Sample, compute, hold (Howe, seed 000, Figure 4 and Eq. 2.1)
    The digital samples its inputs at the start of a frame, t_k = k T, computes, and its output
    reaches the D-A converter after a computing delay D; the D-A holds it (zero-order hold) until
    the next output arrives, at t_{k+1} + D. Howe's model is D = T: the result of the samples
    taken at t_k is available at t_k + T and held until t_k + 2T, so the analog sees its inputs
    late by D + T/2 = 1.5 T on average. The kernels below keep any delay and any frame: the
    hold is a FIFO of outputs in flight, each with the time it becomes due.

    Order of operations at a frame boundary t_k, which every caller (the machine, the studies)
    follows so that "due at t_k" means "in the analog from t_k on":
      1. ``hold_update(state, t_k)``: the D-A takes every output due at or before t_k;
      2. A-D: sample the analog (with ``extrapolate`` if compensated; the analog's derivative used
         for it is the one with the new D-A value already in place);
      3. the digital computes; ``hold_push(state, value, t_k + D)``;
      4. ``hold_update(state, t_k)`` again, so that a zero computing delay means no delay.
    Between boundaries the caller calls ``hold_update(state, now)`` at each of its analog steps
    (cheap), which also serves a delay that is not a whole number of frames.

    Times are in the caller's unit: DOS ticks (sim_core.dos.timing) in the machine, analog steps
    in the studies. Use one in which the schedule is a whole number, so ``due <= now`` is exact.

Compensation
    Howe feeds alpha + 1.5 alpha_dot T into the A-D converter: extrapolating each input over the
    computing delay plus half the hold, ``compensation_lead(D, T) = D + T/2``, cancels the
    first-order phase lag. ``extrapolate(x, xdot, lead)`` does it for any lead;
    ``extrapolate_howe(x, xdot, frame_s)`` is Howe's D = T case. The same functions serve
    alpha, beta, mu to the digital every T1 and alpha, delta_E to the function generator every
    2 SM8 (its coefficients go back at the end of the function-generation period: D = T there too).
"""

import math

import numpy as np

from sim_core.jit import inline_kernel, kernel


@kernel
def quantize(value, full_scale, bits):
    """A bits-bit (sign included) two's-complement converter over +/- full_scale; bits <= 0: ideal."""
    if bits <= 0:
        return value
    half_codes = 2.0 ** (bits - 1)
    lsb = full_scale / half_codes
    code = np.floor(value / lsb + 0.5)  # float floor: numba's math.floor goes via int64, wrapping NaN
    # NaN fails both tests and comes out NaN: a fault stays visible downstream.
    if code > half_codes - 1.0:
        code = half_codes - 1.0
    elif code < -half_codes:
        code = -half_codes
    return code * lsb


@inline_kernel
def quantize_lsb(value, lsb, half_codes):
    """quantize(value, full_scale, bits) to the bit for a converter of bits > 0 bits, given its
    lsb = full_scale / 2**(bits - 1) and half_codes = 2**(bits - 1) (computed once for many
    values: the hybrid fan's SIMD passes). Inlined: the caller's flags (which, as quantize's,
    fuse nothing here: a division, an add, floor, selects and one multiply)."""
    code = np.floor(value / lsb + 0.5)
    code = half_codes - 1.0 if code > half_codes - 1.0 else code
    code = -half_codes if code < -half_codes else code
    return code * lsb


@kernel
def compensation_lead(computing_delay, hold_period):
    """The mean lateness of a held output: the computing delay plus half the zero-order hold."""
    return computing_delay + 0.5 * hold_period


@kernel
def extrapolate(x, xdot, lead):
    """x carried forward by lead (same time unit as xdot's): the value the analog will have."""
    return x + xdot * lead


@kernel
def extrapolate_howe(x, xdot, frame_s):
    """Howe's compensated A-D input x + 1.5 xdot T: computing delay T plus half the hold T/2."""
    return x + 1.5 * xdot * frame_s


# Hold state: [held value, outputs in flight, index of the oldest, then (due, value) per slot].
_HELD = 0
_COUNT = 1
_HEAD = 2
HOLD_HEADER = 3


def hold_capacity(computing_delay, frame):
    """Outputs in flight at once for a delay and frame: pushed at t_k, due at t_k + D."""
    if frame <= 0 or computing_delay < 0:
        raise ValueError(f"hold: need frame > 0 and delay >= 0 (got {frame}, {computing_delay})")
    return max(1, math.ceil(computing_delay / frame))


def hold_new(capacity=1, initial_value=0.0):
    """A hold with room for ``capacity`` outputs in flight, holding ``initial_value`` now."""
    if capacity < 1:
        raise ValueError(f"hold: capacity must be at least 1 (got {capacity})")
    state = np.zeros(HOLD_HEADER + 2 * capacity)
    state[_HELD] = initial_value
    return state


@kernel
def hold_reset(state, initial_value):
    """Empty the pipeline and hold initial_value (IC: the digital has computed on the IC state)."""
    state[_HELD] = initial_value
    state[_COUNT] = 0.0
    state[_HEAD] = 0.0


@kernel
def hold_push(state, value, due):
    """Put an output in flight, to reach the D-A at ``due``; False if the pipeline is full.

    Outputs must be pushed in order of due time (a constant computing delay does that).
    """
    capacity = (state.shape[0] - HOLD_HEADER) // 2
    count = int(state[_COUNT])
    if count >= capacity:
        return False
    slot = (int(state[_HEAD]) + count) % capacity
    state[HOLD_HEADER + 2 * slot] = due
    state[HOLD_HEADER + 2 * slot + 1] = value
    state[_COUNT] = count + 1
    return True


@kernel
def hold_update(state, now):
    """Let every output due at or before ``now`` reach the D-A (the latest wins); the held value."""
    capacity = (state.shape[0] - HOLD_HEADER) // 2
    count = int(state[_COUNT])
    head = int(state[_HEAD])
    while count > 0 and state[HOLD_HEADER + 2 * head] <= now:
        state[_HELD] = state[HOLD_HEADER + 2 * head + 1]
        head = (head + 1) % capacity
        count -= 1
    state[_COUNT] = count
    state[_HEAD] = head
    return state[_HELD]


@kernel
def hold_value(state):
    """What the D-A is putting out now."""
    return state[_HELD]


@kernel
def hold_in_flight(state):
    """How many outputs are computed but not yet at the D-A."""
    return int(state[_COUNT])
