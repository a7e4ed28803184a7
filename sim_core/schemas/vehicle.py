"""The vehicle file (assets/vehicles/*.toml, described in sim_core/vehicle.py): mass, geometry,
the DOS 350 function generator's 32 curves (exactly 16 points a curve, 7 curves a two-variable
function: what the file says is what the generator holds), surfaces, rudder, jets. Increasing
breakpoints, the elevator within the Cm curves and unit jet directions are the loader's checks."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, create_model

from sim_core.dos.function_generator import (CURVES_PER_TWO_VARIABLE_FUNCTION, FG1_KEYS, FG2_KEYS, FG2_P_KEYS,
                                             POINTS_PER_CURVE)
from sim_core.dos.reaction_jets import N_JETS
from sim_core.schemas.base import FileModel, required


def _vector(n):
    return Annotated[list[float], Field(min_length=n, max_length=n)]


Curve = _vector(POINTS_PER_CURVE)
Vector3 = _vector(3)


class Mass(FileModel):
    mass_slug: float = required(gt=0.0)
    ixx_slug_ft2: float = required(gt=0.0)
    iyy_slug_ft2: float = required(gt=0.0)
    izz_slug_ft2: float = required(gt=0.0)


class Geometry(FileModel):
    s_ft2: float = required(gt=0.0)
    b_ft: float = required(gt=0.0)
    c_ft: float = required(gt=0.0)
    nose_radius_ft: float = required(gt=0.0)
    sensor_notes: str = None


class Surfaces(FileModel):
    de_min_deg: float = required()
    de_max_deg: float = required()
    da_max_deg: float = required(ge=0.0)
    dr_max_deg: float = required(ge=0.0)
    de_rate_max_deg_s: float = required(gt=0.0)
    da_rate_max_deg_s: float = required(gt=0.0)
    dr_rate_max_deg_s: float = required(gt=0.0)


class Rudder(FileModel):
    cl_dr_per_rad: float = required()
    cn_dr_per_rad: float = required()


class OneVariable(FileModel):
    """One curve y(alpha)."""

    alpha_deg: Curve = required()
    values: Curve = required()


def _two_variable(p_key: str):
    """Seven curves y(alpha), one per value of the second variable ``p_key``."""
    fields = {"alpha_deg": (Curve, required()),
              p_key: (_vector(CURVES_PER_TWO_VARIABLE_FUNCTION), required()),
              "curves": (Annotated[list[Curve], Field(min_length=CURVES_PER_TWO_VARIABLE_FUNCTION,
                                                      max_length=CURVES_PER_TWO_VARIABLE_FUNCTION)], required())}
    return create_model(f"TwoVariable_{p_key}", __base__=FileModel, **fields)


Fg1 = create_model("Fg1", __base__=FileModel, **{k: (OneVariable, required()) for k in FG1_KEYS})
Fg2 = create_model("Fg2", __base__=FileModel, **{k: (_two_variable(p), required()) for k, p in zip(FG2_KEYS, FG2_P_KEYS)})


class Jet(FileModel):
    thrust_lbf: float = required(ge=0.0)
    position_ft: Vector3 = required()
    direction: Vector3 = required(description="a unit vector (body axes)")


Jets = create_model("Jets", __base__=FileModel,
                    isp_s=(float, required(gt=0.0)), propellant_slug=(float, required(ge=0.0)),
                    min_pulse_s=(float, required(ge=0.0)),
                    **{f"jet{k}": (Jet, required()) for k in range(1, N_JETS + 1)})


Point2 = _vector(2)


class Outline(FileModel):
    """The drawn shape (cockpit/glider3d.py and the oscilloscope), body axes in ft; the physics
    does not read it."""

    planform_half_ft: Annotated[list[Point2], Field(min_length=3)] = required()
    belly_z_ft: float = required()
    fuselage_frames_ft: Annotated[list[_vector(4)], Field(min_length=2)] = required()
    fin_ft: Annotated[list[Point2], Field(min_length=3)] = required()
    rudder_hinge_ft: Annotated[list[Point2], Field(min_length=2, max_length=2)] = required()
    fin_thickness_ft: float = required(gt=0.0)
    elevon_hinge_ft: Annotated[list[Point2], Field(min_length=2, max_length=2)] = required()
    wing_thickness_ft: float = required(gt=0.0)
    body_flap_ft: Annotated[list[Point2], Field(min_length=2, max_length=2)] = required()


class VehicleFile(FileModel):
    """A vehicle: sim_core/vehicle.py."""

    name: str = required()
    description: str = None
    mass: Mass = required()
    geometry: Geometry = required()
    surfaces: Surfaces = required()
    rudder: Rudder = required()
    fg1: Fg1 = required()
    fg2: Fg2 = required()
    jets: Jets = required()
    outline: Outline = None

