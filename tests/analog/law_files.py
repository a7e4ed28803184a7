"""Control-law files for tests: the shipped assets/trfcs.toml with schedule keys removed, written
to a test's temporary folder (a file that predates a schedule must fly as before)."""

import tomllib

from sim_core.machine import trfcs_path
from tests.reference.toml_writer import to_toml


def shipped_law_without_schedules(tmp_path, *keys):
    """Path of a copy of the shipped control-law file without these [pitch.schedule] keys."""
    doc = tomllib.loads(trfcs_path("trfcs").read_text())
    for key in keys:
        del doc["pitch"]["schedule"][key]
    law = tmp_path / "law.toml"
    law.write_text(to_toml(doc))
    return law


def shipped_law_with(tmp_path, values, name="law_variant.toml"):
    """Path of a copy of the shipped control-law file with ``values`` changed: {"SECTION.KEY": x}
    (sections nested as in the file: "pitch.schedule.skip_lead_s" takes a whole list)."""
    doc = tomllib.loads(trfcs_path("trfcs").read_text())
    for dotted, value in values.items():
        *sections, key = dotted.split(".")
        table = doc
        for section in sections:
            table = table[section]
        assert key in table, dotted  # a variant changes the design's keys, it does not add new ones
        table[key] = value
    law = tmp_path / name
    law.write_text(to_toml(doc))
    return law
