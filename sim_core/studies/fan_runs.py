"""Scenarios flown together in fans: 3dof ones in sim_core.digital.fan, hybrid ones in
sim_core.hybrid_fan. Which runs can share a fan, and the step from validated scenarios to the
fan's [quantity, run] columns and back to one end per run. The fans themselves know only arrays."""

from __future__ import annotations

import numpy as np

from sim_core.digital.fan import fly_and_report, stack_runs
from sim_core.geometry import great_circle_basis
from sim_core.prepare import digital_setup


def fan_key(scenario):
    """Runs with equal keys can fly in one fan: what fly_fan shares between its runs (frame,
    end and stops, vehicle tables); None for a run no fan can fly (scripted events)."""
    if scenario.model == "hybrid":
        from sim_core.hybrid_fan import hybrid_fan_key

        return hybrid_fan_key(scenario)
    if scenario.model != "3dof" or scenario.events:
        return None
    return (scenario.frame_ticks, scenario.end_tick, scenario.stop_altitude_ft, scenario.stop_velocity_fps,
            repr(scenario.vehicle))


def fly_scenarios(scenarios, setups=None):
    """Fly scenarios of one fan_key together; returns a FanEnd (3dof) or a HybridFanEnd (hybrid)
    per scenario, in order."""
    if not scenarios:
        return []
    keys = {fan_key(sc) for sc in scenarios}
    if None in keys or len(keys) != 1:
        raise ValueError("fly_scenarios: runs without events, all of one fan_key")
    if scenarios[0].model == "hybrid":
        from sim_core.hybrid_fan import fly_hybrid_fan

        return fly_hybrid_fan(scenarios)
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
