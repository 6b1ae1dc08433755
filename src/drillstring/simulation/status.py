"""The status of a run or study point (docs/theory.md §8): one `Status` member per outcome, with
its message and what to do about it, and `status_of`, which reads it from typed fields (the
stepper's `drillstring.numerics.counters.Counters` and the run's flags).

`Status` is a `str` enum, so ``result.status == "ok"``, JSON output and stored datasets see the
plain word. The members are listed in order of precedence: `status_of` returns the first whose
condition holds. Adding a status is a member here and its condition in `status_of` (a field of
`Counters` or a flag).
"""

from __future__ import annotations

from enum import StrEnum

from drillstring.numerics.counters import Counters


class Status(StrEnum):
    """Outcome of a run; only `OK` results are valid (a `str` enumeration: ``Status.OK ==
    "ok"``).

    Attributes
    ----------
    message
        What happened.
    hint
        What to do ("" for none).
    """

    message: str
    hint: str

    def __new__(cls, value: str, message: str, hint: str) -> Status:
        member = str.__new__(cls, value)
        member._value_ = value
        member.message = message
        member.hint = hint
        return member

    DIVERGED = (
        "diverged",
        "the state became non-finite",
        "use the default dt or a smaller one; check the parameters for absurd values",
    )
    NONCONVERGED = (
        "nonconverged",
        "the per-step certificate failed: in some steps a force law's natural-map "
        "residual exceeded certificate_tol (docs/theory.md §4.1)",
        "raise max_iter or reduce dt; report the case",
    )
    TIMED_OUT = (
        "timed_out",
        "the method's wall-time limit ended the run",
        "raise the method's wall_limit or choose a faster method",
    )
    COARSE_STEP = (
        "coarse_step",
        "the step is too coarse to resolve the fastest mode or the time between two "
        "blades, so the averages are not accurate",
        "use the default step (or one below the largest accurate step)",
    )
    STALLED = (
        "stalled",
        "the bit is stuck: it made less than one blade passage in the averaging window",
        "no drilling: raise Omega0, lower W0 or change the AST design",
    )
    BIT_BOUNCING = (
        "bit_bouncing",
        "the bit left the rock (depth of cut < 0) in the averaging window",
        "a regime the paper's model excludes (section 2.2): raise W0 or lower K_b",
    )
    BACKWARD_ROTATION = (
        "backward_rotation",
        "the bit turned backwards in the averaging window (a miss of the delay "
        "history only follows a long backward rotation)",
        "a regime outside the paper's cutting law: raise W0 or Omega0",
    )
    TOO_SHORT = (
        "too_short",
        "the requested duration ended before there was a window to average over",
        "give a longer duration (--duration), or leave it out to stop when settled",
    )
    UNSETTLED = (
        "unsettled",
        "the running averages of ROP and efficiency did not settle to the tolerance before "
        "the longest simulated time of the automatic stop (max_duration; docs/theory.md §5, "
        "eq. (52))",
        "raise max_duration (--max-duration) or loosen the tolerance (--tolerance); a fixed "
        "duration (--duration) reports the averages over it instead",
    )
    OK = (
        "ok",
        "a settled limit cycle, or the requested fixed duration reached; the measures are valid",
        "",
    )
    # statuses of study points, set by the point functions
    NO_DRILLING = (
        "no_drilling",
        "W0 is at or below the full wearflat force W_f: the bit does not cut (eq. 32)",
        "raise W0 above W_f",
    )
    ERROR = (
        "error",
        "the point raised an exception (its message is stored with it)",
        "rerun the point alone with drillstring simulate to see the error",
    )

    @property
    def valid(self) -> bool:
        """True only for "ok": the one status whose measures are valid results
        (docs/theory.md §8)."""
        return self is Status.OK


#: statuses of a simulation, in order of precedence (`status_of`; the order of the members)
SIMULATION_STATUSES: tuple[Status, ...] = (
    Status.DIVERGED,
    Status.NONCONVERGED,
    Status.TIMED_OUT,
    Status.COARSE_STEP,
    Status.STALLED,
    Status.BIT_BOUNCING,
    Status.BACKWARD_ROTATION,
    Status.TOO_SHORT,
    Status.UNSETTLED,
    Status.OK,
)


#: said of a fixed-duration run whose averages did not settle: information, not a failure
NOT_SETTLED_NOTE = (
    "not settled within the requested duration: the measures are the averages over the "
    "analysed window, with their 95 % intervals where they are available"
)


def status_of(
    counters: Counters,
    *,
    diverged: bool = False,
    settled: bool = True,
    coarse_step: bool = False,
    stalled: bool = False,
    too_short: bool = False,
) -> Status:
    """The status of a run: the first of `SIMULATION_STATUSES` whose condition holds, read from
    the typed ``counters`` (uncertified steps, the wall-time limit, bouncing and backward steps,
    history misses; None counts as none) and the flags: ``diverged``, not ``settled``,
    ``coarse_step``, ``stalled``, ``too_short``. A fixed-duration run passes ``settled=True``:
    it is complete when its duration is reached (`drillstring.simulation.runner.solve`)."""
    conditions = {
        Status.DIVERGED: diverged,
        Status.NONCONVERGED: bool(counters.uncertified_steps),
        Status.TIMED_OUT: bool(counters.wall_limit_hit),
        Status.COARSE_STEP: coarse_step,
        Status.STALLED: stalled,
        Status.BIT_BOUNCING: counters.bouncing_steps > 0,
        Status.BACKWARD_ROTATION: counters.backward_steps > 0 or bool(counters.history_misses),
        Status.TOO_SHORT: too_short,
        Status.UNSETTLED: not settled,
    }
    for status in SIMULATION_STATUSES:
        if conditions.get(status, False):
            return status
    return Status.OK
