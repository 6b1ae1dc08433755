"""The step counters of a run, one typed field per event or statistic (`Counters`), which every
stepper of `drillstring.simulation.methods.METHODS` returns and from which
`drillstring.simulation.status.status_of` reads a run's status. A field a method does not
count is None (and left out of `Counters.as_dict`, the JSON form)."""

from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass(frozen=True)
class Counters:
    """Event counters and solver statistics of a run so far (None: not counted by the method).

    Attributes
    ----------
    steps
        Steps taken (the regularised method: accepted steps of its ODE solver).
    uncertified_steps
        Steps whose certificate (`kernel.law_residual`) exceeded ``certificate_tol`` (status
        `nonconverged`); None for a method without a certificate.
    bouncing_steps
        Steps with a negative depth of cut (the regularised method: right-hand-side
        evaluations with the bit off bottom); `SimulationResult.counters` holds those inside
        the averaging window (status `bit_bouncing`).
    backward_steps
        Steps with Phi_b' < -backward_speed (likewise; status `backward_rotation`).
    history_misses
        Delay lookups whose target lay before the kept history (cutting then uses the oldest
        kept sample; status `backward_rotation`).
    max_residual
        The largest certificate residual [-].
    solver_iterations_mean, solver_iterations_max
        Block Gauss-Seidel sweeps per step (1 when the exact bit block is the whole problem).
    sweep_cap_steps
        Steps that used all ``max_iter`` sweeps.
    newton_cap_hits
        Disc solves that used all `kernel.DISC_NEWTON_CAP` Newton iterations.
    stop_steps
        Steps with a nonzero impulse of the AST's stop (the tool on its closed or open stop,
        docs/rigs.md §2).
    stop_contacts
        The contacts with a stop: the runs of consecutive steps with a nonzero stop impulse,
        each counted in its first step (an impact, or the tool coming to rest on the stop); a
        run that continues from the impulse the integrator starts with (the nominal state's,
        nonzero where the tool rests on a stop) is not counted; 0 without stops.
    rhs_calls
        Right-hand-side evaluations of an ODE solver.
    wall_limit_hit
        The method's wall-time limit ended the run (status `timed_out`).
    """

    steps: int = 0
    uncertified_steps: int | None = None
    bouncing_steps: int = 0
    backward_steps: int = 0
    history_misses: int | None = None
    max_residual: float | None = None
    solver_iterations_mean: float | None = None
    solver_iterations_max: int | None = None
    sweep_cap_steps: int | None = None
    newton_cap_hits: int | None = None
    stop_steps: int | None = None
    stop_contacts: int | None = None
    rhs_calls: int | None = None
    wall_limit_hit: bool | None = None

    def as_dict(self) -> dict[str, int | float]:
        """The counted fields by name (those that are None left out): the JSON form, with
        ``wall_limit_hit`` as 0 or 1."""
        return {
            f.name: int(value) if isinstance(value, bool) else value
            for f in fields(self)
            if (value := getattr(self, f.name)) is not None
        }
