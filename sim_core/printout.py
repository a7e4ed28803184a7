"""The teletype print-out of the 1965 program: TYTI's title block and headings, the DUMP of the
26 print-out variables, and the results typed at T > TF (seed 001, "Mode Control").

Fixed-width upper case, 72 columns, FORTRAN edit descriptors (Fw.d, Ew.d, Iw) from the variable
dictionary (sim_core/variables.py: symbol, print_unit, print_format); a value that does not fit
its field prints as asterisks, as a FORTRAN runtime would.
"""

from __future__ import annotations

import math
import re

from sim_core import __version__
from sim_core import variables as C

LINE_WIDTH = 72
PER_LINE = 6
FIELD = 12

_DESCRIPTOR = re.compile(r"^([FEI])(\d+)(?:\.(\d+))?$")


def format_value(value: float, descriptor: str) -> str:
    """A value in a FORTRAN edit descriptor: F12.4, E12.5 or I6."""
    m = _DESCRIPTOR.match(descriptor)
    if not m:
        raise ValueError(f"print_format: {descriptor!r} is not Fw.d, Ew.d or Iw")
    kind, width, digits = m.group(1), int(m.group(2)), int(m.group(3) or 0)
    if value is None or not math.isfinite(value):
        text = "NAN" if value is None or math.isnan(value) else ("+INF" if value > 0 else "-INF")
        return text.rjust(width)
    if kind == "F":
        text = f"{value:.{digits}f}"
        if text.startswith("-") and float(text) == 0.0:
            text = text[1:]  # no negative zero on the teletype
    elif kind == "I":
        text = str(int(round(value)))
    else:  # E: 0.ddddE+xx
        if value == 0.0:
            mantissa, exponent = 0.0, 0
        else:
            exponent = math.floor(math.log10(abs(value))) + 1
            mantissa = value / 10.0**exponent
            if round(abs(mantissa), digits) >= 1.0:
                mantissa /= 10.0
                exponent += 1
        text = f"{mantissa:.{digits}f}E{exponent:+03d}"
        if len(text) > width and text.lstrip("-").startswith("0."):
            text = text.replace("0.", ".", 1)  # FORTRAN drops the leading zero when short of room
    if len(text) > width:
        return "*" * width
    return text.rjust(width)


def _groups(names):
    return [names[i:i + PER_LINE] for i in range(0, len(names), PER_LINE)]


def title_block(scenario, dlt_s: float, time_scale: int) -> list[str]:
    ic = scenario.initial
    lines = [
        "*" * LINE_WIDTH,
        "HYDAC 2400  TRFCS RE-ENTRY GLIDER  HYBRID SIMULATION".center(LINE_WIDTH),
        "EAI APPLICATION STUDY 3.4.13H (1965) - SOFTWARE REBUILD".center(LINE_WIDTH),
        "*" * LINE_WIDTH,
        f"RUN {scenario.name.upper()[:30]:<30} MODEL {scenario.model.upper():<7} FIDELITY {scenario.fidelity.upper()}",
        f"DLT {dlt_s:7.3f} SEC   TIME SCALE {time_scale:2d}X   TF {scenario.tf_s:9.1f} SEC   "
        f"TP {scenario.dump_interval_s:7.1f} SEC",
        f"IC  H {ic.altitude_ft:10.1f} FT  V {ic.velocity_fps:9.2f} FT/SEC  GAMMA {ic.flight_path_deg:8.4f} DEG",
        f"    OMEGA {ic.latitude_deg:9.4f}  LAMBDA {ic.longitude_deg:9.4f}  SIGMA {ic.heading_deg:9.4f}  "
        f"ALPHA {ic.alpha_deg:7.3f}",
        f"SOFTWARE TRFCS-SIM {__version__}",
        "",
    ]
    return [line.upper()[:LINE_WIDTH] for line in lines]


def headings() -> list[str]:
    """Two lines per group of six: the symbols, then the units, each 12 wide, right-aligned."""
    lines = []
    for group in _groups(C.PRINTOUT):
        lines.append("".join(C.BY_NAME[n].symbol.rjust(FIELD) for n in group))
        lines.append("".join(C.BY_NAME[n].print_unit.rjust(FIELD) for n in group))
    return lines


def tyti_listing(scenario, dlt_s: float, time_scale: int) -> list[str]:
    return title_block(scenario, dlt_s, time_scale) + headings() + [""]


def value_lines(row) -> list[str]:
    """The 26 print-out variables of a telemetry row, six to a line, in the headings' columns."""
    lines = []
    for group in _groups(C.PRINTOUT):
        cells = []
        for name in group:
            v = C.BY_NAME[name]
            cells.append(format_value(float(row[C.CHANNEL_NAMES.index(name)]), v.print_format))
        lines.append("".join(cells))
    return lines


def dump_listing(row, frame: int, tick: int, mode_name: str, periodic: bool) -> list[str]:
    kind = "PERIODIC DUMP" if periodic else "DUMP"
    head = f"{kind}  FRAME {frame:7d}  TICK {tick:10d}  MODE {mode_name}"
    return [head.upper()] + value_lines(row) + [""]


def results_listing(row, frame: int, tick: int, end_reason: str, peaks: dict) -> list[str]:
    lines = ["*" * LINE_WIDTH,
             f"END OF RUN  REASON {end_reason.upper()}  FRAME {frame:7d}  TICK {tick:9d}"[:LINE_WIDTH],
             "FINAL VALUES"]
    lines += value_lines(row)
    lines.append("PEAKS")
    for name, peak in peaks.items():
        v = C.BY_NAME[name]
        lines.append(f"  {v.symbol or name.upper():<10} {format_value(peak['value'], v.print_format)} "
                     f"{v.print_unit:<10} AT T {format_value(peak['t_s'], 'F10.2')} SEC")
    lines += ["*" * LINE_WIDTH, ""]
    return [line.upper() for line in lines]


# ------------------------------------------------------------------------------ reading it back

_DUMP_HEAD = re.compile(r"^(PERIODIC )?DUMP\s+FRAME\s+(\d+)\s+TICK\s+(\d+)\s+MODE\s+(\S+)\s*$")
_VALUE_LINES = -(-len(C.PRINTOUT) // PER_LINE)


def parse_field(text: str) -> float:
    """One printed field back to a number: asterisks (it did not fit) and NAN are NaN."""
    text = text.strip()
    if not text or set(text) == {"*"} or text == "NAN":
        return math.nan
    if text in ("+INF", "-INF"):
        return math.inf if text[0] == "+" else -math.inf
    return float(text)


def parse_value_lines(lines) -> dict:
    """value_lines() read back: {channel: value} of the 26 print-out variables."""
    out = {}
    for line, group in zip(lines, _groups(C.PRINTOUT)):
        for k, name in enumerate(group):
            out[name] = parse_field(line[k * FIELD:(k + 1) * FIELD])
    if len(out) != len(C.PRINTOUT):
        raise ValueError(f"print-out: {len(out)} of the {len(C.PRINTOUT)} values")
    return out


def parse_dumps(lines) -> list[dict]:
    """Every DUMP (pressed or periodic) and the results' FINAL VALUES in teletype lines:
    ``{"kind": "dump" | "periodic" | "final", "frame", "tick", "mode", "values": {channel: value}}``
    (``mode`` None for the final values; their frame and tick are the END OF RUN line's)."""
    lines = list(lines)
    out = []
    end_of_run = None
    for i, line in enumerate(lines):
        m = _DUMP_HEAD.match(line)
        if m:
            body = lines[i + 1:i + 1 + _VALUE_LINES]
            out.append({"kind": "periodic" if m.group(1) else "dump", "frame": int(m.group(2)),
                        "tick": int(m.group(3)), "mode": m.group(4), "values": parse_value_lines(body)})
        elif line.startswith("END OF RUN"):
            end_of_run = re.search(r"FRAME\s+(\d+)\s+TICK\s+(\d+)", line)
        elif line == "FINAL VALUES":
            body = lines[i + 1:i + 1 + _VALUE_LINES]
            out.append({"kind": "final", "frame": int(end_of_run.group(1)) if end_of_run else None,
                        "tick": int(end_of_run.group(2)) if end_of_run else None, "mode": None,
                        "values": parse_value_lines(body)})
    return out
