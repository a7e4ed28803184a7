"""The DOS 350's reaction-jet logic: pulse-width modulation proportional to the attitude error,
a dead zone, and the seed's command-to-jet table (seed 001 Figure 17).

    pitch up: 3    pitch down: 4
    yaw right: 2, 6    yaw left: 1, 5    roll right: 2, 5    roll left: 1, 6
    yaw right + roll left: 6    yaw right + roll right: 2
    yaw left + roll left: 1     yaw left + roll right: 5
"""

from sim_core.jit import inline_kernel, kernel

N_JETS = 6  # jets 1..6 of the seed's Figure 17


@kernel
def jet_bit(jet_number):
    return 1 << (jet_number - 1)


@inline_kernel
def jets_for_commands(pitch, roll, yaw):
    """Bit mask of the jets (bit k-1 = jet k) for axis commands in {-1, 0, +1}."""
    mask = 0
    if pitch > 0:
        mask |= jet_bit(3)
    elif pitch < 0:
        mask |= jet_bit(4)
    if yaw > 0 and roll > 0:
        mask |= jet_bit(2)
    elif yaw > 0 and roll < 0:
        mask |= jet_bit(6)
    elif yaw < 0 and roll < 0:
        mask |= jet_bit(1)
    elif yaw < 0 and roll > 0:
        mask |= jet_bit(5)
    elif yaw > 0:
        mask |= jet_bit(2) | jet_bit(6)
    elif yaw < 0:
        mask |= jet_bit(1) | jet_bit(5)
    elif roll > 0:
        mask |= jet_bit(2) | jet_bit(5)
    elif roll < 0:
        mask |= jet_bit(1) | jet_bit(6)
    return mask


@kernel
def pwm_duty(error, deadzone, full):
    """Signed on-fraction of a PWM period: zero inside the dead zone, proportional beyond it,
    saturating at full duty (the moment is then proportional to the error on average)."""
    magnitude = abs(error)
    if magnitude <= deadzone:
        return 0.0
    duty = (magnitude - deadzone) / (full - deadzone)
    if duty > 1.0:
        duty = 1.0
    return duty if error > 0.0 else -duty


@kernel
def pwm_command(duty, phase_ticks, period_ticks, min_pulse_ticks):
    """-1, 0 or +1 at this point of the PWM period. A pulse shorter than the valves' minimum
    is stretched to it, so small errors still get a (minimum) impulse."""
    if duty == 0.0:
        return 0
    on_ticks = abs(duty) * period_ticks
    if on_ticks < min_pulse_ticks:
        on_ticks = min_pulse_ticks
    if phase_ticks < on_ticks:
        return 1 if duty > 0.0 else -1
    return 0
