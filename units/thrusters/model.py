"""Reaction-control thruster assembly: geometry, wrench allocation, PWPF modulation,
valve dynamics and propellant use (paper §2.2, §6.1.2).

Plain Python, no FMI: the slave (slave.py) only maps ports to this class.

Geometry. 24 thrusters, three at each of the 8 corners of the bus box, one per body
axis ("XYZ" arrangement). The thruster on axis j at the corner with signs
s = (sx, sy, sz) sits at r_i = s * size / 2 (in C, whose origin is the bus geometric
centre) and fires its plume outward along s_j e_j, so its force on the bus is
-s_j e_j. Torques are taken about the nominal centre of mass r_com_C.

Chain per thruster, in time order:
  allocation (commanded F, tau -> non-negative thrust levels u_i in [0, F_max])
  -> PWPF modulator (prefilter Km/(Tm s + 1) on r - y, Schmitt trigger U_on/U_off,
     minimum on-time) -> valve (opening / closing delay) -> thrust (magnitude and
     direction errors) -> force, torque and mass flow F / (Isp g0).
The modulator and the valves run on an internal clock (``tick_s``, 1 ms default);
the outputs are averages over the communication step, so the plant, which holds its
inputs over a step, receives exactly the impulse the valves delivered.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csc_array

# HiGHS through its own Python package, pinned in pyproject.toml (the solver
# linprog(method="highs") also runs, scipy bundling its own copy): the per-step
# equality LP calls it directly; the tests check that it returns linprog's vertex
# bit for bit.
import highspy

from proxops.units.common import quaternion as quat
from proxops.units.common.sampling import TickClock

G0_M_S2 = 9.80665  # standard gravity, defines Isp
N_THRUSTERS = 24


def corner_xyz_layout(bus_size_m) -> tuple[np.ndarray, np.ndarray]:
    """Positions r_i (m, in C) and unit force directions d_i (in C) of the 24 thrusters.

    Index i = 3 * corner + axis, corners in itertools.product((-1, 1), repeat=3)
    order (x slowest), axis 0/1/2 = x/y/z.
    """
    half = 0.5 * np.asarray(bus_size_m, dtype=float)
    if half.shape != (3,) or np.any(half <= 0.0):
        raise ValueError(f"bus size must be three positive lengths in m, got {bus_size_m!r}")
    positions, directions = [], []
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        s = np.array(signs)
        for axis in range(3):
            positions.append(s * half)
            d = np.zeros(3)
            d[axis] = -s[axis]  # plume outward, force inward
            directions.append(d)
    return np.array(positions), np.array(directions)


def wrench_matrix(positions_C, directions_C, r_com_C) -> np.ndarray:
    """6 x n matrix B with [F; tau] = B @ thrust, tau about r_com_C."""
    arms = np.asarray(positions_C) - np.asarray(r_com_C, dtype=float)
    torques = np.cross(arms, directions_C)
    return np.vstack((np.asarray(directions_C).T, torques.T))


class WrenchAllocator:
    """Fuel-minimising allocation of a body wrench to non-negative, bounded thrusts.

    Solves  min sum(u)  s.t.  B u = w,  0 <= u <= u_max  (an LP; HiGHS via scipy).
    When w is outside the attainable set, it delivers the largest fraction alpha of
    the commanded wrench (same direction in wrench space), fuel-minimal at that alpha,
    and reports saturation. Results are cached: controllers update commands at
    10-20 Hz, the unit steps at 100 Hz.
    """

    def __init__(self, B: np.ndarray, u_max_N: float, disabled=()):
        self.B = np.asarray(B, dtype=float)
        self.u_max_N = float(u_max_N)
        # thrusters flight software knows to be failed get an upper bound of zero
        self.upper_N = np.full(self.B.shape[1], self.u_max_N)
        self.upper_N[list(disabled)] = 0.0
        self.bounds = [(0.0, float(ub)) for ub in self.upper_N]
        self._last_w: np.ndarray | None = None
        self._last: tuple[np.ndarray, float] | None = None
        self._exact_lp: _EqualityLP | None = None  # built on first use

    def allocate(self, w) -> tuple[np.ndarray, float]:
        """Thrust levels (N) and the achieved fraction alpha in [0, 1] of w."""
        w = np.asarray(w, dtype=float)
        if not np.all(np.isfinite(w)):
            raise ValueError(f"commanded wrench is not finite: {w!r}")
        if self._last_w is not None and np.array_equal(w, self._last_w):
            return self._last[0].copy(), self._last[1]
        result = self._solve(w)
        self._last_w, self._last = w.copy(), result
        return result[0].copy(), result[1]

    def _solve(self, w: np.ndarray) -> tuple[np.ndarray, float]:
        n = self.B.shape[1]
        if not np.any(w):
            return np.zeros(n), 1.0
        if self._exact_lp is None:
            self._exact_lp = _EqualityLP(np.ones(n), self.B, self.bounds)
        exact = self._exact_lp.solve(w)
        if exact is not None:
            return np.clip(exact, 0.0, self.upper_N), 1.0
        # Saturated: maximise alpha, with a small fuel penalty to pick the cheapest
        # solution among those reaching it (the penalty can cost at most ~1e-6 in alpha).
        # The LP is posed on the wrench direction scaled to the thrusters' own size,
        # beta = alpha * scale: posed on w itself, a command 1e9 times too large
        # makes alpha ~ 1e-9, inside the solver's feasibility tolerance, and the
        # "best" answer would be no thrust at all.
        scale = float(np.max(np.abs(w))) / self.u_max_N
        fuel_weight = 1e-6 / (n * self.u_max_N)
        c = np.concatenate((np.full(n, fuel_weight), [-1.0]))
        A_eq = np.hstack((self.B, -(w / scale)[:, None]))
        bounds = self.bounds + [(0.0, scale)]
        scaled = linprog(c, A_eq=A_eq, b_eq=np.zeros(6), bounds=bounds, method="highs")
        if scaled.status != 0:
            raise RuntimeError(f"thruster allocation failed for the wrench {w.tolist()}: {scaled.message}")
        return np.clip(scaled.x[:n], 0.0, self.upper_N), min(float(scaled.x[n]) / scale, 1.0)


class _EqualityLP:
    """min c.x s.t. A x = b, bounds on x, for a fixed c, A and bounds and a new b
    each call: what ``linprog(c, A_eq=A, b_eq=b, bounds=bounds, method="highs")``
    solves, with the same HiGHS model and options (so the same vertex, bit for
    bit), without linprog's per-call input cleaning, option validation and
    result packing, which cost ~4x the 24-variable solve itself (the command
    changes at every 100 Hz step, so the allocation runs every step).
    """

    def __init__(self, c, A, bounds):
        self.c, self.A, self.bounds = c, A, bounds
        A_csc = csc_array(np.asarray(A, dtype=float))
        n_row, n_col = A_csc.shape
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = n_col, n_row
        lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = n_col, n_row
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_ = A_csc.indptr, A_csc.indices
        lp.a_matrix_.value_ = A_csc.data
        lp.col_cost_ = np.asarray(c, dtype=float)
        lp.col_lower_ = np.array([lo for lo, _ in bounds], dtype=float)
        lp.col_upper_ = np.array([hi for _, hi in bounds], dtype=float)
        options = highspy.HighsOptions()  # the ones linprog(method="highs") sets
        options.presolve = "on"
        options.highs_debug_level = 0
        options.log_to_console = False
        options.output_flag = False
        options.simplex_strategy = highspy.simplex_constants.SimplexStrategy.kSimplexStrategyDual
        self._lp = lp
        # passModel discards the previous basis and solution: each solve starts
        # cold, as a fresh linprog call does (checked against linprog in the tests)
        # highspy._Highs (exported in highspy's __all__) is the solver binding
        # itself; highspy.Highs wraps it with Python callbacks that print the
        # HiGHS banner on stdout for every instance and run per solve
        self._solver = highspy._Highs()
        self._solver.passOptions(options)

    def solve(self, b: np.ndarray) -> np.ndarray | None:
        """The optimal x, or None when the problem is infeasible."""
        self._lp.row_lower_ = b
        self._lp.row_upper_ = b
        self._solver.passModel(self._lp)
        self._solver.run()
        if self._solver.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        return np.array(self._solver.getSolution().col_value)


@dataclass
class PWPFParams:
    """Pulse-width pulse-frequency modulator, one per thruster (normalised units)."""

    # Defaults: the 1 N thruster set of Sci. Rep. 14, 15133 (2024), Table 3 (doi
    # 10.1038/s41598-024-65807-6); with the 20 ms minimum on-time the duty cycle is
    # within 0.02 of the demand for demands 0.05..0.95 (see README.md).
    gain: float = 10.0             # prefilter gain Km
    time_constant_s: float = 0.2   # prefilter time constant Tm
    u_on: float = 0.25             # Schmitt trigger on level
    u_off: float = 0.15            # Schmitt trigger off level
    min_on_time_s: float = 0.020  # minimum valve-open command

    def check(self) -> None:
        if not (self.gain > 0 and self.time_constant_s > 0):
            raise ValueError("PWPF gain and time constant must be positive")
        if not (0.0 <= self.u_off < self.u_on):
            raise ValueError(f"PWPF needs 0 <= u_off < u_on, got u_off={self.u_off}, u_on={self.u_on}")
        if self.u_on >= self.gain:
            raise ValueError(f"PWPF u_on ({self.u_on}) must be below the gain ({self.gain}) or it never fires")
        if self.min_on_time_s < 0:
            raise ValueError("minimum on-time must be >= 0 s")


class PWPFModulator:
    """PWPF: filter f' = (Km (r - y) - f) / Tm, y = Schmitt(f), sampled at the
    internal tick with the exact zero-order-hold discretisation of the filter.

    The state is kept per thruster in Python floats and a step runs one thruster
    at a time through its ticks (`commands`): the thrusters are independent given
    their demands, and 24 thrusters x 10 ticks of scalar arithmetic cost less
    than the ~10 numpy calls per tick a vectorised update needs on arrays this
    small (a firing step: 436 -> 152 us, README "Cost"). Python floats are IEEE
    doubles and the operations are the vectorised update's, in its order, so
    the results are the same bit for bit.
    """

    def __init__(self, params: PWPFParams, n: int, tick_s: float):
        params.check()
        self.p = params
        self.decay = float(np.exp(-tick_s / params.time_constant_s))
        # (1 - decay) * Km, grouped as the filter update below always evaluated it
        self._input_gain = (1.0 - self.decay) * params.gain
        self._min_on_s = params.min_on_time_s - 1e-12
        self.tick_s = tick_s
        self.f = [0.0] * n
        self.on = [False] * n
        self.on_time_s = [0.0] * n

    def commands(self, i: int, r: float, n_ticks: int) -> list[bool]:
        """Thruster i through n_ticks samples at demand r in [0, 1]: the valve
        command after each (f = decay f + (1 - decay) Km (r - y) per sample)."""
        decay, u_on, u_off, min_on_s, tick_s = (self.decay, self.p.u_on, self.p.u_off,
                                                self._min_on_s, self.tick_s)
        drive_off, drive_on = self._input_gain * (r - 0.0), self._input_gain * (r - 1.0)
        f, on, on_time = self.f[i], self.on[i], self.on_time_s[i]
        out = []
        for _ in range(n_ticks):
            f = f * decay + (drive_on if on else drive_off)
            if on:
                on = not (f <= u_off and on_time >= min_on_s)
            elif f >= u_on:
                on, on_time = True, 0.0
            # time the command has been on at the end of this tick's interval
            on_time = on_time + tick_s if on else 0.0
            out.append(on)
        self.f[i], self.on[i], self.on_time_s[i] = f, on, on_time
        return out

    def at_rest(self, i: int, r: float) -> bool:
        """No demand and the command off: then no tick can switch thruster i on
        (its filter only decays, and f < u_on while it is off)."""
        return r == 0.0 and not self.on[i]

    def decay_at_rest(self, i: int, n_ticks: int) -> None:
        """commands(i, 0.0, n_ticks) while at_rest: the same filter arithmetic
        (f = decay f + 0.0), without the switching logic, whose outcome is known
        (off). Post-capture the thrusters idle for most of the run."""
        decay, f = self.decay, self.f[i]
        for _ in range(n_ticks):
            f = f * decay + 0.0
        self.f[i] = f

    def tick(self, r) -> np.ndarray:
        """One sample of every thruster for demands r; returns the valve commands."""
        return np.array([self.commands(i, float(ri), 1)[0] for i, ri in enumerate(r)])


class ValveBank:
    """Opening/closing delays as delay lines on the valve command (in ticks).

    With n_close >= n_open the valve is open when either delayed copy of the command
    is on, else when both are: a pulse then starts n_open ticks after the command
    rises and ends n_close ticks after it falls (pulses shorter than the delay
    difference are swallowed, as a real valve does).
    """

    def __init__(self, n: int, open_delay_ticks: int, close_delay_ticks: int):
        self.n_open, self.n_close = int(open_delay_ticks), int(close_delay_ticks)
        self.depth = max(self.n_open, self.n_close) + 1
        self._mask = (1 << self.depth) - 1
        # per valve, an integer whose bit k is the command of k ticks ago: a tick
        # is a shift, the two delayed commands one mask
        self._delayed = (1 << self.n_open) | (1 << self.n_close)
        self.history = [0] * n
        self.open = [False] * n

    def closed_and_idle(self, i: int) -> bool:
        """Valve i closed and no command in its delay line."""
        return self.history[i] == 0

    def states(self, i: int, commands) -> list[bool]:
        """Valve i through one tick per command: whether it is open after each."""
        mask, delayed = self._mask, self._delayed
        # open when either delayed command is on (n_close >= n_open), else both
        needed = 1 if self.n_close >= self.n_open else delayed
        history, is_open = self.history[i], self.open[i]
        out = []
        for command in commands:
            history = ((history << 1) | command) & mask
            is_open = (history & delayed) >= needed
            out.append(is_open)
        self.history[i], self.open[i] = history, is_open
        return out

    def tick(self, command) -> np.ndarray:
        """One tick of every valve; returns which are open."""
        return np.array([self.states(i, [bool(c)])[0] for i, c in enumerate(command)])


@dataclass
class ThrusterParams:
    # the spacecraft's, no default: the scenario's [system] (README.md, Parameters)
    bus_size_m: tuple                            # bus box edges along x, y, z of C, m
    thrust_N: float                              # nominal thrust of one thruster
    isp_s: float                                 # specific impulse, s
    r_com_C: tuple = (0.0, 0.0, 0.0)             # nominal CoM, m, in C
    open_delay_s: float = 0.010                  # valve opening delay
    close_delay_s: float = 0.010                 # valve closing delay
    tick_s: float = 0.001                        # modulator / valve clock
    thrust_error_sigma: float = 0.02             # 1-sigma relative magnitude error, per thruster
    misalignment_sigma_rad: float = 0.0044       # 1-sigma direction error per axis (0.25 deg)
    failed_thruster: int = 0                     # 1..24: that thruster is stuck closed; 0: none
    failure_known: bool = False                  # the allocator (FDIR) knows and avoids it
    seed: int = 0
    pwpf: PWPFParams = field(default_factory=PWPFParams)


class ThrusterAssembly:
    """The whole unit: call step(t, dt, F_cmd_C, tau_cmd_C) once per communication step."""

    def __init__(self, p: ThrusterParams, t0_s: float = 0.0):
        if p.thrust_N <= 0 or p.isp_s <= 0:
            raise ValueError(f"thrust_N and isp_s must be positive, got {p.thrust_N} N, {p.isp_s} s")
        if p.tick_s <= 0:
            raise ValueError(f"tick_s must be positive, got {p.tick_s}")
        if p.open_delay_s < 0 or p.close_delay_s < 0:
            raise ValueError("valve delays must be >= 0 s")
        if not 0 <= p.failed_thruster <= N_THRUSTERS:
            raise ValueError(f"failed_thruster must be 0 (none) or 1..{N_THRUSTERS}, got {p.failed_thruster}")
        failed = [p.failed_thruster - 1] if p.failed_thruster else []
        self.p = p
        self.positions_C, self.directions_C = corner_xyz_layout(p.bus_size_m)
        self.r_com_C = np.asarray(p.r_com_C, dtype=float)
        # the allocator knows the nominal thrusters; the hardware has the errors
        self.allocator = WrenchAllocator(wrench_matrix(self.positions_C, self.directions_C, self.r_com_C),
                                         p.thrust_N, disabled=failed if p.failure_known else ())
        self.force_vectors_C = self._actual_force_vectors(np.random.default_rng(p.seed))
        self.force_vectors_C[failed] = 0.0  # stuck closed: its valve still cycles, nothing comes out
        arms = self.positions_C - self.r_com_C
        self.torque_vectors_C = np.cross(arms, self.force_vectors_C)
        self.thrust_magnitudes_N = np.linalg.norm(self.force_vectors_C, axis=1)
        self.modulator = PWPFModulator(p.pwpf, N_THRUSTERS, p.tick_s)
        self.valves = ValveBank(N_THRUSTERS, round(p.open_delay_s / p.tick_s), round(p.close_delay_s / p.tick_s))
        self.clock = TickClock(p.tick_s, t0_s)  # modulator samples at t0 + k tick
        self.levels_N = np.zeros(N_THRUSTERS)
        self.alpha = 1.0
        self.m_prop_used_kg = 0.0
        self.on_time_total_s = np.zeros(N_THRUSTERS)  # valve-open time per thruster (diagnostic)

    def _actual_force_vectors(self, rng: np.random.Generator) -> np.ndarray:
        scale = 1.0 + self.p.thrust_error_sigma * rng.standard_normal(N_THRUSTERS)
        tilts = self.p.misalignment_sigma_rad * rng.standard_normal((N_THRUSTERS, 3))
        vectors = np.empty((N_THRUSTERS, 3))
        for i in range(N_THRUSTERS):
            d = self.directions_C[i]
            tilt = tilts[i] - np.dot(tilts[i], d) * d  # rotation about the thrust axis changes nothing
            vectors[i] = self.p.thrust_N * scale[i] * quat.rotate(quat.from_rotvec(tilt), d)
        return vectors

    @property
    def saturated(self) -> bool:
        return self.alpha < 1.0 - 1e-6

    def command(self, F_cmd_C, tau_cmd_C) -> None:
        """Allocate a new commanded wrench (N, N m about the nominal CoM, in C)."""
        self.levels_N, self.alpha = self.allocator.allocate(np.concatenate((F_cmd_C, tau_cmd_C)))

    def step(self, t_s: float, dt_s: float, F_cmd_C, tau_cmd_C) -> dict:
        """Advance from t to t + dt; returns the step-averaged force/torque and flags."""
        if dt_s <= 0:
            raise ValueError(f"communication step must be positive, got {dt_s} s")
        self.command(F_cmd_C, tau_cmd_C)
        spans = list(self.clock.advance(t_s + dt_s))
        n_ticks = sum(tick for _, tick in spans)
        demand = (self.levels_N / self.p.thrust_N).tolist()
        open_time = np.array([self._open_time(i, r, spans, n_ticks) for i, r in enumerate(demand)])
        return self._outputs(open_time, dt_s)

    def _open_time(self, i: int, r: float, spans, n_ticks: int) -> float:
        """Thruster i at demand r through this step's ticks: the time (s) its
        valve is open, summed span by span in time order."""
        if self.modulator.at_rest(i, r) and self.valves.closed_and_idle(i):
            # nothing firing or in the delay line, and no demand: no tick can
            # open the valve, so only the filter decay is computed
            self.modulator.decay_at_rest(i, n_ticks)
            return 0.0
        is_open = self.valves.open[i]
        states = iter(self.valves.states(i, self.modulator.commands(i, r, n_ticks)))
        open_time = 0.0
        for span, tick in spans:
            if tick:
                is_open = next(states)
            if is_open:
                open_time += span
        return open_time

    def _outputs(self, open_time_s: np.ndarray, dt_s: float) -> dict:
        impulse = open_time_s @ self.force_vectors_C
        angular_impulse = open_time_s @ self.torque_vectors_C
        self.m_prop_used_kg += float(open_time_s @ self.thrust_magnitudes_N) / (self.p.isp_s * G0_M_S2)
        self.on_time_total_s += open_time_s
        return {
            "F_C": impulse / dt_s,
            "tau_C": angular_impulse / dt_s,
            "m_prop_used": self.m_prop_used_kg,
            "saturated": self.saturated,
            "thruster_on": np.array(self.valves.open),
        }

    def idle_outputs(self) -> dict:
        """Outputs before the first step (all valves closed)."""
        return {"F_C": np.zeros(3), "tau_C": np.zeros(3), "m_prop_used": self.m_prop_used_kg,
                "saturated": self.saturated, "thruster_on": np.array(self.valves.open)}
