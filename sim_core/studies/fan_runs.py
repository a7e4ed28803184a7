"""3dof scenarios flown together in fans (sim_core.digital.fan): which runs can share a fan, and
the step from validated scenarios to the fan's [quantity, run] columns and back to one end per
run. The fan itself knows only arrays."""

from __future__ import annotations

import numpy as np

from sim_core.digital.fan import fly_and_report, stack_runs
from sim_core.geometry import great_circle_basis
from sim_core.prepare import digital_setup


def fan_key(scenario):
    """Runs with equal keys can fly in one fan: what fly_fan shares between its runs (frame,
    end and stops, vehicle tables); None for a run it cannot fly (hybrid, or scripted events)."""
    if scenario.model != "3dof" or scenario.events:
        return None
    return (scenario.frame_ticks, scenario.end_tick, scenario.stop_altitude_ft, scenario.stop_velocity_fps,
            repr(scenario.vehicle))


def fly_scenarios(scenarios, setups=None):
    """Fly 3dof scenarios of one fan_key together; returns a FanEnd per scenario, in order."""
    if not scenarios:
        return []
    keys = {fan_key(sc) for sc in scenarios}
    if None in keys or len(keys) != 1:
        raise ValueError("fly_scenarios: 3dof runs without events, all of one fan_key")
    if setups is None:
        setups = [digital_setup(sc) for sc in scenarios]
    first = scenarios[0]
    X, U, P = stack_runs(setups)
    p0, d0 = np.zeros((3, len(scenarios))), np.zeros((3, len(scenarios)))
    for j, sc in enumerate(scenarios):
        ic = sc.initial
        p0[:, j], d0[:, j] = great_circle_basis(ic.latitude_deg, ic.longitude_deg, ic.heading_deg)
    return fly_and_report(X, U, P, first.frame_ticks, first.end_tick, first.stop_altitude_ft, first.stop_velocity_fps,
                          setups[0].flight_tables()[:6], [st.flight_tables()[6:] for st in setups], p0=p0, d0=d0)
