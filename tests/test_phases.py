"""Measures of an operation over time (docs/theory.md §5.1, `drillstring.simulation.phases`):
stalls and settle times on synthetic signals with known answers, the measures of the phases of
a speed step against fixed-speed runs, and the strict JSON of the command line."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from cli_support import run, strict_json

import drillstring as ds
from drillstring.errors import InputError
from drillstring.physics.conditions import RPM
from drillstring.physics.drive import SpeedSchedule
from drillstring.simulation.phases import (
    RAMP,
    TOO_SHORT,
    OperationRules,
    Phase,
    as_phases,
    operation_measures,
    schedule_phases,
    settle_time,
    stalls,
)

DT = 1e-3  #: record spacing of the synthetic signals [s]


def test_stalls_of_a_piecewise_linear_speed_have_their_exact_count_and_lengths() -> None:
    """A speed of 8 rad/s with dips to rest (knots at whole half-seconds): each stretch below
    0.5 rad/s runs from the downward crossing of its linear flank to the upward one (the
    threshold is 1/16 of the way down the flanks of 0.5 s); the one at the start and the one
    at the end run from and to the record's ends."""
    t = np.arange(0.0, 20.0 + 0.5 * DT, DT)
    knots = [
        (0.0, 0.0), (1.2, 0.0), (1.7, 8.0),  # stuck at the start: 0 to 1.23125 s
        (2.0, 8.0), (2.5, 0.0), (3.0, 0.0), (3.5, 8.0),  # 0.5625 s below: no stall
        (6.0, 8.0), (6.5, 0.0), (8.0, 0.0), (8.5, 8.0),  # 1.5625 s
        (11.0, 8.0), (11.5, 0.0), (14.5, 0.0), (15.0, 8.0),  # 3.5625 s
        (18.0, 8.0), (18.5, 0.0), (20.0, 0.0),  # stuck at the end: from 18.46875 s
    ]  # fmt: skip
    speed = np.interp(t, *zip(*knots, strict=True))
    found = stalls(t, speed, 0.5, 1.0)
    expected = [(0.0, 1.23125), (6.46875, 8.03125), (11.46875, 14.53125), (18.46875, 20.0)]
    assert len(found) == 4
    np.testing.assert_allclose(found, expected, rtol=0, atol=1e-9)
    # a shorter minimum takes the short dip too; a threshold at rest finds none
    assert len(stalls(t, speed, 0.5, 0.5)) == 5
    assert stalls(t, speed, 0.0, 0.0) == []


@pytest.mark.parametrize("start", [20.0, 5.0])
def test_settle_time_of_a_first_order_response_is_the_analytic_one(start: float) -> None:
    """y = 10 + (y0 - 10) exp(-t/tau) (a step down from 20 and up from 5): the envelope stays
    within 5 % of the settled speed 10 once |y - 10| <= 0.5, at tau ln(|y0 - 10| / 0.5), to
    within one record."""
    tau = 2.0
    t = np.arange(0.0, 30 * tau, DT)
    y = 10.0 + (start - 10.0) * np.exp(-t / tau)
    found = settle_time(t, y, window=0.5 * tau, settle_rtol=0.05)
    assert found is not None
    assert abs(found - tau * math.log(abs(start - 10.0) / 0.5)) <= DT
    # a tighter tolerance takes longer, by tau ln 5 for a fifth of it
    tighter = settle_time(t, y, window=0.5 * tau, settle_rtol=0.01)
    assert tighter is not None and abs(tighter - found - tau * math.log(5.0)) <= 2 * DT


def test_a_drifting_speed_does_not_settle_and_a_short_record_is_too_short() -> None:
    t = np.arange(0.0, 40.0, DT)
    assert settle_time(t, 10.0 + 0.5 * t, window=1.0) is None  # it never stops changing
    steady = np.full(t.size, 10.0)
    assert settle_time(t, steady, window=1.0) == 0.0  # steady from the start
    assert settle_time(t, steady, window=10.5) is None  # shorter than 4 windows


def test_phases_and_rules_refuse_bad_values_naming_them() -> None:
    with pytest.raises(InputError, match="kind = 'hold'"):
        Phase(0.0, 1.0, "hold")
    with pytest.raises(InputError, match="t_end = 1.0 s is invalid"):
        Phase(2.0, 1.0)
    with pytest.raises(InputError, match="stall_speed = -1.0 rad/s"):
        OperationRules(stall_speed=-1.0)
    with pytest.raises(InputError, match="settle_rtol = 1.5"):
        OperationRules(settle_rtol=1.5)
    with pytest.raises(InputError, match=r"phases = \[\]"):
        as_phases([])
    # a schedule's phases as rows of (t_start, t_end, kind, label)
    assert as_phases([(0, 5, "formation", "shale")]) == (Phase(0.0, 5.0, "formation", "shale"),)


def test_a_speed_schedule_is_cut_into_its_constant_and_ramp_segments() -> None:
    w = 80 * RPM
    schedule = SpeedSchedule((0.0, 10.0, 12.0, 30.0), (w, w, 1.5 * w, 1.5 * w))
    phases = schedule_phases(schedule, 25.0)
    assert [(p.t_start, p.t_end, p.kind) for p in phases] == [
        (0.0, 10.0, "constant"),
        (10.0, 12.0, "ramp"),
        (12.0, 25.0, "constant"),
    ]
    assert phases[1].label == "80 → 120 RPM"
    # the hold after the last breakpoint continues the last constant segment
    assert [(p.t_start, p.t_end) for p in schedule_phases(schedule, 40.0)][-1] == (12.0, 40.0)
    assert schedule_phases(ds.build_model("benchmark").top_drive, 7.0) == (
        Phase(0.0, 7.0, "constant", "constant speed"),
    )
