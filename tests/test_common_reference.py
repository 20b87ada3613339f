"""e1 is measured by ftcbed against the scenario's reference through the scenario's
prefilter, whatever reference a law reports (issue 26, fairness).

- For the built-in laws (their prefilter is the scenario's) the common reference is, bit
  for bit, the x1c they report: their numbers do not move.
- A law that reports its own gamma as its reference ("lazy") flies exactly as the PID it
  wraps and must score exactly as that PID, not max|e1| = 0.
- A law that reports no reference still gets its tracking metrics.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import ftcbed
from ftcbed.flight.assemble import assemble
from ftcbed.flight.metrics import common_reference, compute_metrics
from ftcbed.resources import scenarios_dir

CALM = scenarios_dir() / "paper-calm.yaml"
SHORT = {"duration_s": 26.0}


@pytest.mark.parametrize("law", ["proposed", "fractional", "pid"])
@pytest.mark.parametrize("prefilter", ["first_order", "second_order"])
def test_builtin_laws_report_the_common_reference_bit_for_bit(law, prefilter):
    rec = ftcbed.fly(CALM, plant="ideal", controller=law,
                     set=dict(SHORT, **{"reference.prefilter": prefilter}))
    x1c = common_reference(rec, rec.meta)
    assert x1c is not None
    np.testing.assert_array_equal(x1c, rec["gamma_ref_rad"])   # exact: same arithmetic


class _Wrapped:
    """A plug-in law: the built-in PID's commands, with a reference of its own choosing."""

    def __init__(self, inner, report):
        self.inner, self.report = inner, report
        self.name, self.period_s = "tests:Wrapped", inner.period_s
        self._gamma = float("nan")

    def reset(self):
        self.inner.reset()

    def update(self, t_s, observation, reference):
        self._gamma = observation.gamma_rad
        return self.inner.update(t_s, observation, reference)

    @property
    def diagnostics(self):
        d = self.inner.diagnostics
        ref = self._gamma if self.report == "lazy" else float("nan")
        return dataclasses.replace(d, gamma_ref_rad=ref)


def _fly(controller_factory):
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(CALM, tuple(f"{k}={v}" for k, v in SHORT.items()))
    pid = assemble(sc, "ideal", "pid")
    ctrl = controller_factory(pid.controller)
    flight = assemble(sc, "ideal", ctrl) if ctrl is not pid.controller else pid
    rec = flight.fly()
    return rec, compute_metrics(rec, rec.meta)


E1 = ("e1_max_abs_deg", "e1_rms_deg", "iae_deg_s", "ise_deg2_s", "itae_deg_s2", "settling_time_s")


@pytest.mark.parametrize("report", ["lazy", "none"])
def test_a_law_reporting_a_lazy_or_no_reference_scores_no_better(report):
    rec_pid, m_pid = _fly(lambda c: c)
    rec, m = _fly(lambda c: _Wrapped(c, report))
    np.testing.assert_array_equal(rec["elevator_cmd_rad"], rec_pid["elevator_cmd_rad"])
    for w in ("pre_fault", "post_fault", "run"):
        for k in E1:
            assert m["windows"][w][k] == m_pid["windows"][w][k], (w, k)
    post = m["windows"]["post_fault"]
    assert post["e1_max_abs_deg"] > 0.5          # the step and the fault: clearly not 0
    if report == "lazy":
        # its own reference stays visible as the extra column: perfect by construction
        assert post["e1_law_max_abs_deg"] == 0.0
    else:
        assert post["e1_law_max_abs_deg"] is None
    assert m_pid["windows"]["post_fault"]["e1_law_max_abs_deg"] == \
        m_pid["windows"]["post_fault"]["e1_max_abs_deg"]
