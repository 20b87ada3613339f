"""A compact metrics table for the terminal (`ftcbed run`), with WARNING lines for a
runaway or oscillating (limit-cycling) elevator command (docs/metrics.md)."""
from __future__ import annotations


def _f(v, fmt="{:.3f}"):
    return "-" if v is None else fmt.format(v)


def _rows(m: dict) -> list[str]:
    """Windows shown: pre_fault, post_fault, event_<k> when there are two or more fault
    onsets (with one, event_0 is post_fault), user windows, run."""
    wins = m.get("windows") or {}
    events = [k for k in wins if k.startswith("event_")]
    names = ["pre_fault", "post_fault"] + (events if len(events) > 1 else [])
    names += [k for k in wins if k not in names and k != "run" and not k.startswith("event_")]
    return names + ["run"]


def warnings(m: dict) -> list[str]:
    """WARNING lines: the elevator command runs away or limit-cycles in some window."""
    wins = m.get("windows") or {}
    st = m.get("settings") or {}
    out = []
    lc = [(k, w) for k, w in wins.items() if w and w.get("limit_cycle")]
    if lc:
        k, w = max(lc, key=lambda kw: kw[1]["limit_cycle_s"])
        out.append(f"WARNING: the elevator command oscillates (limit cycle) in "
                   f"{', '.join(k for k, _ in lc)}: {_f(w['limit_cycle_freq_hz'], '{:.1f}')} Hz, "
                   f"amplitude {_f(w['limit_cycle_amplitude_deg'], '{:.2f}')} deg for "
                   f"{_f(w['limit_cycle_s'], '{:g}')} s in {k} (threshold: "
                   f"{_f(st.get('limit_cycle_amplitude_deg'), '{:g}')} deg above "
                   f"{_f(st.get('oscillation_min_hz'), '{:g}')} Hz for "
                   f"{_f(st.get('limit_cycle_min_s'), '{:g}')} s)")
    ra = [(k, w) for k, w in wins.items() if w and w.get("runaway")]
    if ra:
        k, w = max(ra, key=lambda kw: kw[1]["runaway_s"])
        out.append(f"WARNING: the elevator command runs away in {', '.join(k for k, _ in ra)}: "
                   f"beyond {_f(st.get('runaway_travel_factor'), '{:g}')}x the surface travel "
                   f"for {_f(w['runaway_s'], '{:.2f}')} s in {k}, up to "
                   f"{_f(w['elevator_cmd_travel_ratio'], '{:.1f}')}x")
    return out


def format_summary(m: dict, scenario: str, plant: str, duration_s: float | None = None,
                   elevator_note: str = "") -> str:
    """Metrics (metrics.json content) of one run as a few aligned lines. elevator_note: what
    follows 'elevator' when its values are no angle (ftcbed.fdm.jsbsim.aircraft,
    record_elevator_note)."""
    status = m.get("exit_status") or "?"
    ctrl = m.get("controller")
    who = f"{scenario} on {plant}" + (f" ({ctrl})" if ctrl and ctrl != "?" else "")
    at = _f(m.get("exit_time_s"), "{:.2f}")
    of = f" of {duration_s:g} s" if duration_s is not None else " s"
    if status == "completed":
        head = f"{who}: completed, t = {at}{of}"
    elif status == "interrupted":     # SIGINT / SIGTERM (exit 130 / 143): not a termination
        head = f"{who}: INTERRUPTED at t = {at}{of} (outputs partial)"
    else:
        head = f"{who}: TERMINATED ({status}) at t = {at}{of}"
    lines = [head,
             f"  {'window':11s} {'max|e1| deg':>11s} {'rms e1 deg':>10s} {'IAE deg s':>9s} "
             f"{'settle s':>8s} {'detect s':>8s}  observer RMSE (d1, d2, d3)"]
    wins = m.get("windows") or {}
    for name in _rows(m):
        w = wins.get(name)
        if not w:
            continue
        rm = ", ".join(_f(v, "{:.3g}") for v in w["observer_rmse"])
        lines.append(f"  {name:11s} {_f(w['e1_max_abs_deg']):>11s} {_f(w['e1_rms_deg']):>10s} "
                     f"{_f(w.get('iae_deg_s')):>9s} {_f(w['settling_time_s'], '{:.2f}'):>8s} "
                     f"{_f(w.get('detection_time_s'), '{:.2f}'):>8s}  ({rm})"
                     + (f"  {w['label']} at {w['onset_s']:g} s" if w.get("label") else ""))
    run = wins.get("run") or {}
    lines.append(f"  elevator{elevator_note} max |cmd| {_f(m.get('elevator_max_abs_deg'), '{:.1f}')} deg"
                 + (f" ({_f(run.get('elevator_cmd_travel_ratio'), '{:.1f}')}x travel)"
                    if run.get("elevator_cmd_travel_ratio") is not None else "")
                 + f", surface {_f(m.get('elevator_surface_max_abs_deg'), '{:.1f}')} deg, "
                 f"TV {_f(m.get('elevator_tv_deg_s'), '{:.1f}')} deg/s, saturated "
                 f"{_f(run.get('elevator_saturated_s'), '{:.2f}')} s")
    if m.get("lateral_axis"):        # a lateral law or fault: the lateral axis in the run
        sat = [f"{s} max {_f(run.get(f'{s}_max_abs_deg'), '{:.1f}')} deg, at its limit "
               f"{_f(run.get(f'{s}_at_limit_s'), '{:.2f}')} s" for s in ("aileron", "rudder")]
        lines.append(f"  bank max {_f(run.get('bank_max_abs_deg'), '{:.1f}')} deg, heading error "
                     f"max {_f(run.get('heading_error_max_abs_deg'), '{:.1f}')} deg, sideslip "
                     f"max {_f(run.get('sideslip_max_abs_deg'), '{:.1f}')} deg, "
                     + ", ".join(sat))
    lines.append(f"  wall {_f(m.get('wall_time_s'), '{:.3g}')} s, real-time factor "
                 f"{_f(m.get('realtime_factor'), '{:.0f}')}x, fixed-time bound "
                 f"{_f(m.get('fixed_time_bound_s'), '{:.0f}')} s")
    lines.extend(warnings(m))
    return "\n".join(lines)
