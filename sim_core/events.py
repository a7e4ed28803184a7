"""A scenario's [[events]] (sim_core.scenario.parse_events) as the operator's actions: put on an
executive, or told in a few words. The batch runner and the live cockpit session both play them."""

from __future__ import annotations


def describe_event(event) -> str:
    """One scenario event in a few words (the teletype's and the journal's reader's)."""
    kind = event["kind"]
    if kind == "button":
        return f"HOLD {event['hold_s']:g} s" if "hold_s" in event else event["button"]
    if kind == "input":
        return f"{event['name']} = {event['value']:g}"
    if kind == "failure":
        jet = f" jet {event['jet']}" if event.get("jet") is not None else ""
        return f"{event['failure']}{jet}{' cleared' if event.get('clear') else ''}"
    if kind == "control":
        return f"control {event['value']}"
    return kind


def apply_event(executive, event):
    """One scenario event on the executive (raises ModeError when it is refused)."""
    kind = event["kind"]
    if kind == "button":
        if "hold_s" in event:
            executive.press("HOLD", hold_s=event["hold_s"])
            executive.press("OP")  # time stands still in HOLD: the hold ends at the same tick
        else:
            executive.press(event["button"])
    elif kind == "input":
        executive.set_input(event["name"], event["value"])
    elif kind == "failure":
        executive.set_failure(event["failure"], jet=event.get("jet"), clear=event.get("clear", False))
    elif kind == "control":
        executive.set_control(event["value"])
    else:
        raise ValueError(f"event {event!r}: unknown kind")


def play_events(executive, events, on_refused=None) -> list:
    """Fly through ``events`` (from OP), each at the first frame boundary at or after its t_s; a
    refused one is reported to ``on_refused(event, ModeError)`` (and journaled) and the flight
    goes on, as an operator's refused press would. Returns the refusals."""
    import math

    from sim_core.dos.mode_control import ModeError
    from sim_core.dos.modes import Mode
    from sim_core.dos.timing import TICKS_PER_S

    ex = executive
    refused = []
    for event in events:
        if ex.mode == Mode.END:
            break
        if ex.mode == Mode.OP:
            ex.advance_until(math.ceil(event["t_s"] * TICKS_PER_S - 1e-6))
        if ex.mode == Mode.END:
            break
        try:
            apply_event(ex, event)
        except ModeError as exc:
            refused.append({"event": event["index"], "t_s": event["t_s"], "reasons": exc.messages})
            if on_refused is not None:
                on_refused(event, exc)
    return refused
