"""Fault injection for the simulated driver (sensor and bus faults) and the command path.

A :class:`Faults` describes one fault; :data:`FAULT_CASES` is the fault matrix that
``usdrake faults`` runs and ``tests/test_hardware.py`` checks. Each case states what the
supervisor is expected to do (``expect``: the set of trip names, empty = no trip).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from pydrake.systems.framework import BasicVector, LeafSystem

KINDS = (
    "none",
    "dropout",
    "frozen",
    "nan",
    "bias",
    "loss",
    "delay",
    "stiffness",
    "breathing",
    "start_guard",
    "cmd_jump",
)


@dataclass(frozen=True)
class Faults:
    """One fault. Times in s, from the start of the run.

    dropout: no F/T messages in [t0, t0 + duration). frozen: the F/T stream repeats the
    sample taken at t0 (same seq, stamp and value) in [t0, t0 + duration). nan: readings are
    NaN in [t0, t0 + duration). bias: the reading gains ``magnitude`` N from t0 on. loss: each
    F/T and state message is dropped with probability ``probability`` (seeded, see
    :func:`lost`). delay: from t0 on, F/T messages arrive ``delay_ticks`` ticks late (with
    their original stamps). stiffness: a layer ``k_e2`` N/m stiff under ``depth`` m of skin.
    breathing: the surface moves ``amplitude`` m sin(2 pi ``frequency`` t), first towards the
    probe. start_guard: the controller believes it starts ``magnitude`` m from where the probe
    is. cmd_jump: the command path adds ``magnitude`` m from t0 on (a corrupted command).
    """

    kind: str = "none"
    t0: float = 1.5
    duration: float = 0.1
    magnitude: float = 0.0
    probability: float = 0.0
    seed: int = 0
    delay_ticks: int = 0
    k_e2: float = 0.0
    depth: float = 0.0
    amplitude: float = 0.0
    frequency: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"fault kind {self.kind!r} is not one of {', '.join(KINDS)}")

    def active(self, t: float) -> bool:
        return self.t0 - 1e-9 <= t < self.t0 + self.duration - 1e-9


def lost(seed: int, channel: int, tick: int, probability: float) -> bool:
    """Whether message ``tick`` of ``channel`` (0 F/T, 1 state) is dropped (deterministic)."""
    if probability <= 0.0:
        return False
    return random.Random(f"{seed}:{channel}:{tick}").random() < probability


@dataclass(frozen=True)
class FaultCase:
    name: str
    faults: Faults
    expect: frozenset[str]
    why: str
    duration: float = 2.0
    overrides: dict = field(default_factory=dict)


FAULT_CASES: tuple[FaultCase, ...] = (
    FaultCase("nominal", Faults(), frozenset(), "no fault: tracks 20 N, no trip", 2.5),
    FaultCase(
        "sensor dropout",
        Faults("dropout", t0=1.0, duration=0.2),
        frozenset({"ft_stale"}),
        "F/T silent 200 ms -> stale after 3 ticks -> retract",
    ),
    FaultCase(
        "frozen sensor",
        Faults("frozen", t0=1.0, duration=0.5),
        frozenset({"ft_stale"}),
        "same seq/stamp repeated -> stale -> retract",
    ),
    FaultCase(
        "NaN burst",
        Faults("nan", t0=1.0, duration=0.05),
        frozenset({"ft_invalid"}),
        "25 NaN readings rejected (never reach the controller) -> retract",
    ),
    FaultCase(
        "NaN blip (2 ticks)",
        Faults("nan", t0=1.0, duration=0.004),
        frozenset(),
        "2 NaN readings rejected, within the 3-tick timeout: no trip",
    ),
    FaultCase(
        "bias jump -8 N",
        Faults("bias", t0=1.0, magnitude=-8.0),
        frozenset({"ft_jump"}),
        "reading drops 8 N in one sample (the loop would regulate the reading to 20 N, i.e. "
        "press 28 N) -> retract",
    ),
    FaultCase(
        "message loss 10 %",
        Faults("loss", t0=0.0, probability=0.1, seed=7),
        frozenset(),
        "10 % of F/T and state messages dropped (seed 7: longest F/T gap 2 ticks) -> no trip",
        duration=2.5,
    ),
    FaultCase(
        "delayed messages 20 ms",
        Faults("delay", t0=1.0, delay_ticks=10),
        frozenset({"ft_stale"}),
        "F/T samples arrive 10 ticks late (older than 5 ticks) -> rejected -> retract",
    ),
    FaultCase(
        "stiffness step 2000->20000 N/m",
        Faults("stiffness", k_e2=20000.0, depth=0.008),
        frozenset({"force_limit"}),
        "stiff layer under 8 mm of skin hit at ~80 mm/s: +3 N/tick (unsupervised peak "
        "24.97 N) -> predictive force trip",
        duration=1.5,
    ),
    FaultCase(
        "breathing 0.25 Hz, 2 mm",
        Faults("breathing", amplitude=0.002, frequency=0.25),
        frozenset(),
        "surface moves towards the probe: tracked, no trip",
        duration=4.0,
    ),
    FaultCase(
        "breathing 0.5 Hz, 10 mm",
        Faults("breathing", amplitude=0.010, frequency=0.5),
        frozenset({"force_limit"}),
        "surface rises at up to 31 mm/s as the probe lands: trips at first contact (the "
        "unsupervised in-diagram loop peaks at 29.2 N) -> predictive force trip -> retract",
        duration=1.5,
    ),
    FaultCase(
        "start guard (x0 off by 30 mm)",
        Faults("start_guard", magnitude=-0.03),
        frozenset({"start_guard"}),
        "first command 30 mm below the probe -> never armed, probe held",
        duration=1.0,
    ),
    FaultCase(
        "command jump -20 mm",
        Faults("cmd_jump", t0=1.0, magnitude=-0.02),
        frozenset({"cmd_jump"}),
        "corrupted command 20 mm deeper -> rejected, clamped, retract",
    ),
)


class FaultySensor(LeafSystem):
    """Driver side: samples the true force once per tick and applies the sensor faults.

    Input ``f_c`` [N] (true contact force). Output ``reading`` = [f [N], seq, sample_time [s]]
    of the sample to publish now, and ``publish_ft`` / ``publish_state`` (1 = publish, 0 = the
    message is lost). State (in the Context): the tick count, the frozen sample and a ring
    buffer of the last ``delay_ticks + 1`` samples.
    """

    def __init__(self, faults: Faults, time_step: float) -> None:
        super().__init__()
        self.faults, self.time_step = faults, float(time_step)
        self.n_buf = max(int(faults.delay_ticks), 0) + 1
        self.DeclareVectorInputPort("f_c", 1)
        # [tick, frozen f, frozen seq, frozen time, frozen_set, buf (f, seq, time) * n_buf]
        init = [0.0, 0.0, 0.0, 0.0, 0.0] + [0.0] * (3 * self.n_buf)
        self._state = self.DeclareDiscreteState(BasicVector(init))
        self.DeclarePeriodicDiscreteUpdateEvent(self.time_step, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort("reading", 3, self._reading, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("publish_ft", 1, self._pub_ft, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "publish_state", 1, self._pub_state, prerequisites_of_calc=ticket
        )

    def _update(self, context, discrete_state) -> None:
        fl = self.faults
        s = context.get_discrete_state(self._state).value().copy()
        t = context.get_time()
        tick = s[0] + 1.0
        f = float(self.get_input_port(0).Eval(context)[0])
        if fl.kind == "bias" and t >= fl.t0 - 1e-9:
            f += fl.magnitude
        if fl.kind == "nan" and fl.active(t):
            f = math.nan
        sample = [f, tick, t]
        if fl.kind == "frozen" and fl.active(t):
            if s[4] == 0.0:
                s[1:4], s[4] = sample, 1.0
            sample = list(s[1:4])
        buf = s[5:].reshape(self.n_buf, 3)
        buf = buf[1:] if self.n_buf > 1 else buf[:0]
        s[5:] = list(buf.ravel()) + sample
        s[0] = tick
        discrete_state.get_mutable_vector(self._state).SetFromVector(s)

    def _s(self, context):
        return context.get_discrete_state(self._state).value()

    def _reading(self, context, output) -> None:
        s = self._s(context)
        fl = self.faults
        delayed = fl.kind == "delay" and context.get_time() >= fl.t0 - 1e-9
        row = 0 if delayed else self.n_buf - 1
        output.SetFromVector(s[5 + 3 * row : 8 + 3 * row])

    def _pub(self, context, channel: int) -> bool:
        s = self._s(context)
        fl, t = self.faults, context.get_time()
        if s[0] == 0.0:
            return False  # nothing sampled yet
        if channel == 0 and fl.kind == "dropout" and fl.active(t):
            return False
        if fl.kind == "loss" and t >= fl.t0 - 1e-9:
            return not lost(fl.seed, channel, int(s[0]), fl.probability)
        return True

    def _pub_ft(self, context, output) -> None:
        output.SetAtIndex(0, 1.0 if self._pub(context, 0) else 0.0)

    def _pub_state(self, context, output) -> None:
        output.SetAtIndex(0, 1.0 if self._pub(context, 1) else 0.0)


def longest_loss_run(seed: int, probability: float, ticks: int, channel: int = 0) -> int:
    """Longest run of consecutive lost messages of ``channel`` in ``ticks`` ticks."""
    run = best = 0
    for tick in range(1, ticks + 1):
        run = run + 1 if lost(seed, channel, tick, probability) else 0
        best = max(best, run)
    return best
