"""The claims' measures (sim_core/studies/entry_claims.py) on signals whose answer is known by
construction: the swing count of the glide claim and the climb after the first pull-out."""

import numpy as np

from sim_core import variables as C
from sim_core.studies.entry_claims import longest_oscillation_swings, rise_after_first_pullout_ft, spread

T = np.arange(0.0, 400.0, 0.5)


def test_a_sustained_oscillation_counts_every_swing():
    # 10 deg peak to peak, 20 s period, 400 s: 40 swings of 10 s each (the first from the start)
    alpha = 35.0 + 5.0 * np.sin(2 * np.pi * T / 20.0)
    n = longest_oscillation_swings(T, alpha)
    assert 38 <= n <= 40, n


def test_a_damped_oscillation_ends_within_two_cycles():
    # amplitude 8 deg decaying with a 12 s time constant: the swings over 5 deg peak to peak
    # (half-amplitude > 2.5 deg) last while 8 exp(-t/12) > ~1.3 deg, about 22 s: two cycles at most
    alpha = 35.0 + 8.0 * np.exp(-T / 12.0) * np.sin(2 * np.pi * T / 20.0)
    assert longest_oscillation_swings(T, alpha) <= 4


def test_schedule_trends_and_small_ripples_are_not_oscillations():
    ramp = np.interp(T, [0.0, 100.0, 400.0], [58.0, 40.0, 15.0])  # the alpha schedule over minutes
    ripple = ramp + 2.0 * np.sin(2 * np.pi * T / 8.0)  # 4 deg peak to peak: under the 5 deg bound
    assert longest_oscillation_swings(T, ramp) == 0
    assert longest_oscillation_swings(T, ripple) == 0


def test_climb_after_the_first_pull_out():
    h = np.concatenate([np.linspace(400e3, 200e3, 50), np.linspace(200e3, 230e3, 20)[1:], np.linspace(230e3, 90e3, 40)[1:]])
    rows = np.zeros((len(h), C.N_CHANNELS))
    rows[:, C.CH_H_FT] = h
    assert abs(rise_after_first_pullout_ft(rows) - 30e3) < 1e-6
    rows[:, C.CH_H_FT] = np.linspace(400e3, 90e3, len(h))  # never pulls out
    assert rise_after_first_pullout_ft(rows) == 0.0
    assert abs(spread([1.0, 1.1, 0.9]) - 0.2) < 1e-12
