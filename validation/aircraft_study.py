"""The numbers of docs/aircraft.md: foreign aircraft with the paper's law, and the Aerosonde
airspeed sweep with an oscillation measure.

    .venv/bin/python validation/aircraft_study.py aircraft     # c172x, J3Cub (and pa28)
    .venv/bin/python validation/aircraft_study.py sweep        # Aerosonde 15-35 m/s
    .venv/bin/python validation/aircraft_study.py causes       # 20 m/s: servo, rate, faults

Every flight is scenarios/paper-calm.yaml with --set-style overrides (printed with each row),
flown through ftcbed.fly exactly like the CLI. The oscillation measure is ftcbed.flight.metrics'
(docs/metrics.md) over a window of the elevator COMMAND, 5-19 s (before the fault) and
25-40 s: its total variation (deg/s) and the limit-cycle flag with the cycle's frequency and
amplitude (dominant spectral line above 1 Hz, sustained over 4 s).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def fly(plant, sets):
    import ftcbed
    return ftcbed.fly(CALM, plant=plant, set=sets)


def _lc(w):
    if w.get("limit_cycle"):
        return f"{w['limit_cycle_freq_hz']:.1f} Hz, {w['limit_cycle_amplitude_deg']:.2f} deg"
    return "no" if w.get("limit_cycle") is False else "-"


def row(label, rec):
    from ftcbed.flight.metrics import window_metrics
    status = rec.meta.exit_status
    if status != "completed":
        return f"| {label} | {status} at {rec.meta.exit_time_s:.1f} s | | | | |"
    post = window_metrics(rec, 20.0, 40.01)
    a, b = window_metrics(rec, 5.0, 19.0), window_metrics(rec, 25.0, 40.01)
    return (f"| {label} | {post['e1_max_abs_deg']:.2f} / {post['e1_rms_deg']:.2f} "
            f"| {a['elevator_tv_deg_s']:.1f} | {_lc(a)} | {b['elevator_tv_deg_s']:.1f} | {_lc(b)} |")


HEAD = ("| case | post-fault max / rms e1 deg | TV 5-19 s deg/s | limit cycle 5-19 s "
        "| TV 25-40 s | limit cycle 25-40 s |\n|---|---|---|---|---|---|")


def aircraft():
    from ftcbed.fdm.jsbsim.identify import identify
    cases = [("c172x", 45.0, {}), ("c172x", 45.0, {"plant.actuators.elevator.tau_s": 0.05}),
             ("J3Cub", 25.0, {}), ("J3Cub", 25.0, {"plant.actuators.elevator.tau_s": 0.05}),
             ("pa28", 50.0, {"reference.initial_deg": 0.0})]
    # what a user can change on a foreign aircraft without touching JSBSim's files: a copy of
    # the c172x without its elevator actuator's 0.05 rad hysteresis, flown by path
    import shutil
    import tempfile
    from ftcbed.fdm.jsbsim.aircraft import BUNDLED_ROOT
    tmp = Path(tempfile.mkdtemp(prefix="ftcbed-c172x-nohyst-")) / "c172x"
    shutil.copytree(BUNDLED_ROOT / "aircraft" / "c172x", tmp)
    xml = tmp / "c172x.xml"
    xml.write_text(xml.read_text().replace("<hysteresis_width> 0.05 </hysteresis_width>", ""))
    cases.insert(2, (str(tmp), 45.0, {}))
    for name, v, extra in cases:
        i = identify(name, v, 1000.0)
        af, tp = i.airframe, i.trim
        print(f"\n{name} at {v:g} m/s, 1000 m: trim ({tp.method}) alpha "
              f"{math.degrees(tp.alpha_rad):.2f} deg, elevator {math.degrees(tp.elevator_rad):.2f} "
              f"deg, throttle {tp.throttle:.3f}; identified CL0 {af.CL0:.3f} CLa {af.CLalpha:.2f} "
              f"CLde {af.CLde:.3f} Cm0 {af.Cm0:.3f} Cma {af.Cmalpha:.3f} Cmq {af.Cmq:.2f} "
              f"Cmde {af.Cmde:.3f} Iyy {af.iyy_kgm2:.0f} m {af.mass_kg:.0f} "
              f"T/thr {af.thrust_max_n:.0f} N")
        sets = {"plant.aircraft": name, "initial.airspeed_mps": v, **extra}
        print(f"overrides: {sets}")
        print(HEAD)
        for plant in ("jsbsim", "ideal"):
            rec = fly(plant, sets)
            print(row(plant, rec))


def sweep():
    print(HEAD)
    for v in (15.0, 17.5, 20.0, 22.5, 25.0, 27.5, 30.0, 32.5, 35.0):
        for label, extra in (("fault", {}), ("no fault", {"faults": []})):
            try:
                rec = fly("jsbsim", {"initial.airspeed_mps": v, **extra})
            except Exception as e:    # no trim: PlantError
                print(f"| {v:g} m/s {label} | {' '.join(str(e).split())[:90]} | | | | |")
                continue
            print(row(f"{v:g} m/s {label}", rec))


def causes():
    print(HEAD)
    base = {"initial.airspeed_mps": 20.0}
    for label, extra in (
            ("20 m/s, defaults (tau 0.05 s, 200 deg/s, 100 Hz)", {}),
            ("tau 0.08 s", {"plant.actuators.elevator.tau_s": 0.08}),
            ("tau 0.10 s", {"plant.actuators.elevator.tau_s": 0.10}),
            ("tau 0.03 s", {"plant.actuators.elevator.tau_s": 0.03}),
            ("rate limit 60 deg/s", {"plant.actuators.elevator.rate_limit_deg_s": 60.0}),
            ("control 50 Hz", {"control_rate_hz": 50.0}),
            ("control 200 Hz", {"control_rate_hz": 200.0}),
            ("control 500 Hz", {"control_rate_hz": 500.0}),
            ("gains k31, k32, k33 halved (0.05, 0.05, 0.2)",
             {"controller.gains.k31": 0.05, "controller.gains.k32": 0.05,
              "controller.gains.k33": 0.2}),
            ("C_Lde = 0 in JSBSim (aero/coef/CLde written at start-up)", "noclde"),
            ("C_Lde = 0 and tau 0.02 s", "noclde-fast"),
            ("ideal model (no servo, no C_Lde)", None)):
        if extra is None:
            rec = fly("ideal", base)
        elif isinstance(extra, str):
            import ftcbed
            from ftcbed.fdm.jsbsim.aircraft import Actuators
            from ftcbed.fdm.jsbsim.plant import JSBSimPlant

            class NoCLde(JSBSimPlant):
                def _build(self):
                    super()._build()
                    self.fdm["aero/coef/CLde"] = 0.0

            act = Actuators(elevator_tau_s=0.02) if extra.endswith("fast") else Actuators()
            rec = ftcbed.fly(CALM, plant=NoCLde("aerosonde", 1000.0, actuators=act), set=base)
        else:
            rec = fly("jsbsim", {**base, **extra})
        print(row(label, rec))


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "aircraft"
    {"aircraft": aircraft, "sweep": sweep, "causes": causes}[what]()
