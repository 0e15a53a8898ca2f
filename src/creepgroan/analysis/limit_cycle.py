"""The stick-slip limit cycle from a stick initial state, and the regions of the map.

Thesis 3.2.1: region I = stable steady sliding and no
stick-slip cycle from a stick start; II = stable steady sliding and a stable
stick-slip cycle; III = unstable steady sliding and a stable stick-slip cycle.
Class 4 is an unstable steady sliding whose oscillation never sticks (a pure
slip limit cycle) — never silently called III.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from creepgroan.analysis.stability import stability
from creepgroan.errors import ParameterError
from creepgroan.models import BrakeModel
from creepgroan.simulation import compile_model, initial_state
from creepgroan.solvers.cycles import CYCLE_FIELDS, N_FIELDS, stick_slip_cycle
from creepgroan.solvers.switch import solve_switch

REGION_FAILED = 0
REGION_I = 1
REGION_II = 2
REGION_III = 3
REGION_SLIP_CYCLE = 4

REGION_NAMES = {
    REGION_FAILED: "failed",
    REGION_I: "I",
    REGION_II: "II",
    REGION_III: "III",
    REGION_SLIP_CYCLE: "4 (unstable, pure slip)",
}


@dataclass(frozen=True)
class CycleSettings:
    """How the stick-slip cycle is searched for.

    Attributes
    ----------
    rtol : float
        Relative tolerance of the integrator.
    tol : float
        Convergence of the Poincare returns, in units of each state's typical
        magnitude (``CompiledSystem.typical_scales``).
    min_cycles, max_cycles : int
        Returns before convergence is accepted; returns before giving up
        (stick-slip that persists without settling still counts as a cycle).
    stick_tolerance : float
        A sample sticks while ``|v| < stick_tolerance r Omega0``.
    section_fraction : float
        The Poincare section is ``v = section_fraction r Omega0``, passed downwards.
    samples_per_period : int
        Samples per shaft period for the cycle's statistics.
    """

    rtol: float = 1e-6
    tol: float = 1e-4
    min_cycles: int = 3
    max_cycles: int = 150
    stick_tolerance: float = 0.01
    section_fraction: float = 0.5
    samples_per_period: int = 256

    def __post_init__(self) -> None:
        if not 0 < self.rtol < 1e-2:
            raise ParameterError("rtol", f"must lie in (0, 1e-2), got {self.rtol}")
        if not 0 < self.tol < 1:
            raise ParameterError("tol", f"must lie in (0, 1), got {self.tol}")
        if not 1 <= self.min_cycles <= self.max_cycles:
            raise ParameterError("max_cycles", "needs 1 <= min_cycles <= max_cycles")


@dataclass(frozen=True)
class StickSlipCycle:
    """The outcome of the cycle search at one operating point.

    Attributes
    ----------
    exists : bool
        A stick-slip cycle persists from the initial state.
    converged : bool
        Its Poincare returns converged (False: persisted without settling).
    n_cycles : int
    amplitude : float
        Peak-to-peak torsion angle [rad] over the last cycle (NaN if none).
    rate_amplitude : float
        Peak-to-peak torsion rate [rad/s].
    period : float
        [s].
    stick_fraction : float
    friction_range : tuple of float
        Min and max friction force over the last cycle [N].
    simulated_time : float
        [s].
    status : int
        Integrator status (0 ok).
    """

    exists: bool
    converged: bool
    n_cycles: int
    amplitude: float
    rate_amplitude: float
    period: float
    stick_fraction: float
    friction_range: tuple[float, float]
    simulated_time: float
    status: int

    @property
    def frequency(self) -> float:
        """Stick-slip frequency [Hz] (NaN without a cycle)."""
        return 1.0 / self.period if self.exists and self.period > 0 else float("nan")


def _cycle_window(shaft, law, speed: float, normal_force: float) -> float:
    """An upper bound of one stick-slip period [s]: a few shaft periods plus stick time."""
    t_n = 2 * np.pi / shaft.natural_frequency
    mu_s = getattr(law, "mu_static", getattr(law, "mu_dynamic", 0.0))
    mu_d = getattr(law, "mu_dynamic", mu_s)
    stick = 2 * normal_force * (abs(mu_s - mu_d) + 0.05 * max(mu_s, mu_d)) * shaft.radius
    return 4.0 * t_n + 3.0 * stick / (shaft.stiffness * speed)


def find_stick_slip_cycle(
    model: BrakeModel,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    initial: str = "stick",
    settings: CycleSettings | None = None,
) -> StickSlipCycle:
    """Search the stick-slip limit cycle from the ``initial`` state (Eq. 4.3 analogue).

    Smooth laws (bristle, Dahl, Prandtl-Tomlinson) by the compiled Poincare
    search; set-valued laws (Coulomb, Stribeck) by the switch method, whose
    slip-to-stick events are the returns.
    """
    settings = settings or CycleSettings()
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    return cycle_on_system(compile_model(model), model.structure.shaft, initial, settings)


def cycle_on_system(
    system, shaft, initial: str = "stick", settings: CycleSettings | None = None
) -> StickSlipCycle:
    """:func:`find_stick_slip_cycle` on an already compiled system (maps call this)."""
    settings = settings or CycleSettings()
    if system.law.set_valued:
        return _switch_cycle(system, shaft, initial, settings)
    w = float(system.speed(0.0))
    force = float(system.normal_force(0.0))
    if w <= 0:
        raise ParameterError("speed", f"the cycle search needs a motor speed > 0, got {w}")
    y0 = initial_state(system, initial).state
    r = system.mechanics.radius
    scales = system.typical_scales()
    window = _cycle_window(shaft, system.law, w, force)
    t_n = 2 * np.pi / shaft.natural_frequency
    ns = int(np.clip(settings.samples_per_period * window / t_n, 64, 200_000))
    out = np.empty(N_FIELDS)
    stick_slip_cycle(
        *system.packed,
        y0,
        settings.section_fraction * r * w,
        settings.stick_tolerance * r * w,
        window,
        ns,
        settings.rtol,
        settings.rtol * scales,
        scales,
        settings.tol,
        settings.min_cycles,
        settings.max_cycles,
        out,
    )
    res = dict(zip(CYCLE_FIELDS, out, strict=True))
    exists = bool(res["has_cycle"] > 0)
    nan = float("nan")
    return StickSlipCycle(
        exists=exists,
        converged=bool(res["converged"] > 0),
        n_cycles=int(res["n_cycles"]),
        amplitude=float(res["amplitude"]) if exists else nan,
        rate_amplitude=float(res["rate_amplitude"]) if exists else nan,
        period=float(res["period"]) if exists else nan,
        stick_fraction=float(res["stick_fraction"]) if exists else 0.0,
        friction_range=(float(res["friction_min"]), float(res["friction_max"]))
        if exists
        else (nan, nan),
        simulated_time=float(res["t_end"]),
        status=int(res["status"]),
    )


def _switch_cycle(system, shaft, initial: str, settings: CycleSettings) -> StickSlipCycle:
    """Stick-slip cycle of a set-valued law: returns are the slip-to-stick events."""

    w = float(system.speed(0.0))
    force = float(system.normal_force(0.0))
    if w <= 0:
        raise ParameterError("speed", f"the cycle search needs a motor speed > 0, got {w}")
    init = initial_state(system, initial)
    window = _cycle_window(shaft, system.law, w, force)
    t_n = 2 * np.pi / shaft.natural_frequency
    ns = int(np.clip(settings.samples_per_period * window / t_n, 64, 200_000))
    scales = system.typical_scales()[: system.mechanics.n_states]
    y, stick, t = init.state, init.stick, 0.0
    entries: list[tuple[float, np.ndarray]] = []
    chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    d_prev = -1.0
    exists = converged = False
    for _ in range(settings.max_cycles + 1):
        times = np.linspace(t, t + window, ns + 1)[1:]
        res = solve_switch(
            system.mechanics, system.law, system.speed, system.normal_force,
            y, stick, t, t + window, times, rtol=settings.rtol,
        )  # fmt: skip
        chunks = [*chunks[-1:], (res.times, res.states, res.stick)]
        new = [(e.time, e.state) for e in res.events if e.kind == "stick"]
        entries.extend(new)
        y, stick, t = res.final_state, res.final_stick, res.final_time
        if not new and not stick:
            exists = False  # no return to stick within a period bound: stick-slip ended
            break
        done = False
        for k in range(len(entries) - len(new), len(entries)):
            if k < 1:
                continue
            d = float(np.max(np.abs(entries[k][1] - entries[k - 1][1]) / scales))
            if d_prev >= 0 and k >= settings.min_cycles:
                rho = d / d_prev if d_prev > 0 else 0.0
                remaining = d * rho / (1 - rho) if rho < 1 else np.inf
                if d < settings.tol and remaining < settings.tol:
                    exists = converged = done = True
                    break
            d_prev = d
        if done:
            break
        if len(entries) > settings.max_cycles:
            exists = True  # stick-slip persisted without settling
            break
    nan = float("nan")
    if not exists or len(entries) < 2:
        return StickSlipCycle(False, False, len(entries), nan, nan, nan, 0.0, (nan, nan), t, 0)
    t_a, t_b = entries[-2][0], entries[-1][0]
    ts = np.concatenate([c[0] for c in chunks])
    ys = np.concatenate([c[1] for c in chunks])
    st = np.concatenate([c[2] for c in chunks])
    sel = (ts >= t_a) & (ts <= t_b)
    m = system.mechanics.n_positions
    fr = _cycle_friction(system, ts[sel], ys[sel], st[sel])
    return StickSlipCycle(
        exists=True,
        converged=converged,
        n_cycles=len(entries),
        amplitude=float(np.ptp(ys[sel, 0])),
        rate_amplitude=float(np.ptp(ys[sel, m])),
        period=t_b - t_a,
        stick_fraction=float(np.mean(st[sel])),
        friction_range=(float(fr.min()), float(fr.max())),
        simulated_time=t,
        status=0,
    )


def _cycle_friction(system, times, states, stick) -> np.ndarray:
    """Friction force over a stretch of a switch-method run (constraint force in stick)."""
    mech = system.mechanics
    c = mech.velocity_output
    # In stick dv/dt = 0: c.(A x + b_F F + b_a dOmega) + r dOmega = 0 (constant inputs here).
    f_stick = -(states @ (mech.state_matrix.T @ c)) / (c @ mech.force_input)
    slip = np.asarray(system.law.steady_friction(
        states @ c + mech.radius * system.speed(times), system.normal_force(times)
    ))  # fmt: skip
    return np.where(stick, f_stick, slip)


def region_of(unstable: bool, cycle_exists: bool) -> int:
    """The region code from the two criteria (thesis rules plus class 4)."""
    if unstable:
        return REGION_III if cycle_exists else REGION_SLIP_CYCLE
    return REGION_II if cycle_exists else REGION_I


@dataclass(frozen=True)
class Classification:
    """Region of one operating point with the evidence for it."""

    region: int
    max_real_eigenvalue: float
    cycle: StickSlipCycle

    @property
    def name(self) -> str:
        return REGION_NAMES[self.region]


def classify(
    model: BrakeModel,
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    settings: CycleSettings | None = None,
) -> Classification:
    """Region I, II, III or 4 of one operating point (0 if the cycle search failed)."""
    if speed is not None or pressure is not None or normal_force is not None:
        model = model.at(speed=speed, pressure=pressure, normal_force=normal_force)
    st = stability(model)
    cycle = find_stick_slip_cycle(model, settings=settings)
    region = REGION_FAILED if cycle.status != 0 else region_of(not st.stable, cycle.exists)
    return Classification(region, st.max_real_eigenvalue, cycle)


def cycle_boundary(
    model: BrakeModel,
    bracket: tuple[float, float],
    *,
    speed: float | None = None,
    pressure: float | None = None,
    normal_force: float | None = None,
    settings: CycleSettings | None = None,
    rel_tol: float = 1e-3,
) -> float:
    """Where the stick-slip cycle from stick appears or vanishes (the I/II boundary).

    Give one of ``speed`` [rad/s], ``pressure`` [bar], ``normal_force`` [N] as
    the fixed value; the other coordinate (speed if a load is given, else the
    model's load kind) is bisected inside ``bracket``, whose ends must differ in
    cycle existence.
    """
    if (speed is None) == (pressure is None and normal_force is None):
        raise ParameterError("cycle_boundary", "fix either the speed or the load")
    lo, hi = (float(bracket[0]), float(bracket[1]))
    if not 0 <= lo < hi:
        raise ParameterError("bracket", f"needs 0 <= lo < hi, got {bracket}")

    def exists(x: float) -> bool:
        if speed is None:
            kw = {"speed": x, "pressure": pressure, "normal_force": normal_force}
        elif model.operating.pressure is not None:
            kw = {"speed": speed, "pressure": x}
        else:
            kw = {"speed": speed, "normal_force": x}
        return find_stick_slip_cycle(model, settings=settings, **kw).exists

    e_lo, e_hi = exists(lo), exists(hi)
    if e_lo == e_hi:
        raise ParameterError(
            "bracket", f"the cycle {'exists' if e_lo else 'is absent'} at both ends {bracket}"
        )
    while hi - lo > rel_tol * max(abs(hi), 1e-12):
        mid = 0.5 * (lo + hi)
        if exists(mid) == e_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
