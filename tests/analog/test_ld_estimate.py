"""The L/D estimate the range bank's predicted part reads (sim_core/analog/trfcs.py, ld_ratio_rate):
flown in the hybrid machine, the analog's filter of the measured L/D (the digital's word W_LD_MEAS)
over the onboard tables' (the function generator's C_L / C_D) must find the vehicle's dispersion,
C_L scale / C_D scale: an independent number, set in the scenario and never seen by the analog."""

import copy
import tomllib

import numpy as np
import pytest

from sim_core.analog import state as Y
from sim_core.dos.timing import TICKS_PER_S
from sim_core.executive import Executive
from sim_core.scenario import resolve_scenario_path, scenario_from_dict


def _estimates(cl_scale, cd_scale, times_s):
    doc = copy.deepcopy(tomllib.loads(resolve_scenario_path("nominal").read_text()))
    doc.setdefault("dispersion", {}).update({"cl_scale": cl_scale, "cd_scale": cd_scale})
    ex = Executive(scenario_from_dict(doc))
    ex.press("TYTI")
    ex.press("OP")
    out = []
    for t_s in times_s:
        ex.advance_until(int(t_s * TICKS_PER_S))
        out.append(float(ex.machine.m.y[Y.Y_LD_RATIO]))
    return np.array(out)


@pytest.mark.parametrize("cl_scale, cd_scale", [(1.08, 0.92), (0.92, 1.07), (1.0, 1.0)])
def test_the_ld_estimate_finds_the_vehicles_dispersion(cl_scale, cd_scale):
    times_s = np.arange(100.0, 2001.0, 50.0)
    k = _estimates(cl_scale, cd_scale, times_s)
    want = cl_scale / cd_scale
    # before the air resolves a ratio (qbar under 2 psf, the first ~200 s) it holds the tables' own
    assert k[0] == 1.0
    in_air = times_s >= 400.0
    # then the mean of the samples within 0.5 %: the two sides of the ratio are taken at the
    # digital's alpha (its word) and at the analog's (the function generator), which differ by the
    # pitch motion of a frame; over 1,600 s that averages out, and the tables are the same on both
    # sides, so no bias is left
    assert abs(k[in_air].mean() / want - 1.0) < 0.005, k
    # each sample within 3 %: the filter (20 s) carries the pitch motion's share (alpha swinging
    # a few degrees moves C_L/C_D by ~2 % between the two sampling instants)
    assert np.all(np.abs(k[in_air] / want - 1.0) < 0.03), k
