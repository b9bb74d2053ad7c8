"""Disturbances, actuator dynamics and sensing: what the envs add to the book's ideal plant when
asked (every keyword off by default), written once for the single env (one world) and the
batched env (n worlds, a leading axis).

The keywords (`PERTURBATION_ARGUMENTS`; `check_perturbations` validates them):

- ``wind`` (the aerial vehicles) or ``current`` (the torpedo): {"speed": m/s or (low, high),
  "direction": rad or None, "gust": σ m/s, "gust_time": T s}. A steady horizontal flow of that
  speed towards `direction` (from north, x, towards east, y; None: drawn uniformly at each
  reset) plus a gust on each axis, an Ornstein–Uhlenbeck process of standard deviation σ and
  correlation time T (power spectrum 2σ²T/(1 + (2πfT)²), autocorrelation σ²e^{−|τ|/T}),
  sampled exactly at the env step: g_{k+1} = a g_k + σ√(1 − a²) ξ_k, a = e^{−Δt/T}, g_0 drawn
  from its stationary law. Wind acts through the drag law `drag_force`
  F = ½ρ C_D A ‖w − v‖ (w − v) on the vehicle's centre of mass (v its velocity; the vehicle's
  `drag_area_m2` C_D A, air's density `AIR_DENSITY`), evaluated at the start of each env step
  and held over it; the torpedo's current is the water's velocity in its hull model (the hull
  and fin forces see v − c), refreshed every MuJoCo step like the hull's forces.
- ``push``: {"force": N, "torque": N m, "rate": 1/s, "duration": s}. While no push acts, one
  starts in an env step with probability rate·Δt (rate below 1/Δt; a rate whose rate·Δt is
  below float64's resolution near 1, as 1e-17 per s, is taken exactly, as pushes that come
  about never); it lasts `duration` (whole env steps) with a force of that size along a
  uniformly drawn direction and a torque likewise (world frame, at the centre of mass).
- ``actuator_lag``: τ (s) or (low, high): each action component reaches the vehicle through a
  first-order lag u' = (a − u)/τ, solved exactly at every MuJoCo step
  (u(t) = a + (u_0 − a)e^{−t/τ}: a step reaches 1 − 1/e at t = τ); τ = 0 is no lag. A rotor's
  action is its speed, so the thrust lags as a motor's speed does. The lag starts at the trim
  action (what the book's baseline commands on the target), as a vehicle hovering or cruising
  before the episode.
- ``action_delay``: k env steps (or (low, high), drawn per reset; at most `MAX_DELAY_STEPS`):
  the action applied in step t is the one given in step t − k; the first k are the trim
  action.
- ``sensor_noise``, ``sensor_bias``, ``bias_walk``: {group: σ} for the groups of
  `SENSOR_GROUPS`: position (m, world frame), attitude (rad, a rotation vector in the body
  frame: R Exp(n)), velocity (m/s, body) and rate (rad/s, body). Each observation sees
  p + n + b, ..., with n white (σ of `sensor_noise`), the bias b drawn per reset from
  N(0, σ_b²) (`sensor_bias`) and walking b_{k+1} = b_k + σ_w√Δt ξ_k (`bias_walk`, σ_w per √s).
  The observation's other values (target motion, errors) follow from the sensed state; the
  reward, the success and the info's errors read the true state.
- ``observation_delay``: d env steps (or (low, high); at most `MAX_DELAY_STEPS`): the policy
  sees the observation of d steps ago (the reset's observation until then). Both delay lines
  are rings of k + 1 (d + 1) entries per world: a step's cost does not grow with the delay.
- ``imu=True``: the rate part of the observation is MuJoCo's gyro (site ``imu`` at the centre
  of mass) and the accelerometer's specific force a_r^mes = Rᵀ(p̈ − g) (the book's (3.3), body
  frame, `IMU_DIM` values) is appended to the observation, with the ``rate`` and
  ``acceleration`` groups' noise, bias and walk: the inputs of the book's chapter-3 inertial
  unit. MuJoCo computes sensors before integrating, so the IMU's sample is that of the last
  MuJoCo step (h = one timestep old); at a reset, before any sample, the gyro reads ω_r and the
  accelerometer −Rᵀg (an unaccelerated body).

Every real number these keywords take is finite and at most `MAX_MAGNITUDE` (1e50) in size;
anything else is a ValueError or TypeError naming the keyword and key, at construction. Up to
that bound a value is taken at face value, however non-physical: a flow or a push that
overwhelms the vehicle (a 1e20 m/s wind) makes it diverge in its first steps, and the episode
ends as any divergence does (terminated, ``info["diverged"]``, the last sane observation).

Per world, the draws of an episode come in a fixed order from the env's generator at reset,
after the task and the plant (`Perturbations.draw`): the drawn values, then, if anything is
random in time, the seed of a generator of its own, which fills a table of `TABLE_STEPS`
rows of `ROW_SIZE` standard normals at a time (`NoiseTable`); a reset and each env step read
one row. So a world of the batched env draws what its single env draws, number for number.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

import numpy as np

from inertial_gym.controllers.base import ACCELEROMETER_DIM
from inertial_gym.envs.checks import check_integer, check_number
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState, flip_vector

AIR_DENSITY = 1.225
"""ρ of air at sea level and 15 °C (kg/m³, the ISA standard atmosphere)."""

SENSOR_GROUPS = ("position", "attitude", "velocity", "rate", "acceleration")
"""The state's parts that `sensor_noise`, `sensor_bias` and `bias_walk` take a σ for
(``acceleration``: the accelerometer's, with `imu`)."""
IMU_DIM = ACCELEROMETER_DIM
"""The values `imu=True` appends to the observation: the accelerometer's reading."""

FLOW_KEYS = {"speed": 0.0, "direction": None, "gust": 0.0, "gust_time": 2.0}
"""The keys of `wind` and `current`, with their defaults."""
PUSH_KEYS = {"force": 0.0, "torque": 0.0, "rate": 0.2, "duration": 0.5}
"""The keys of `push`, with their defaults."""

MAX_DELAY_STEPS = 1000
"""The longest `action_delay` and `observation_delay` (env steps): the shortest registered
time limit (a delay as long as an episode would deliver nothing in it)."""
MAX_MAGNITUDE = 1e50
"""The largest size of a perturbation keyword's real number (in its unit): far past any
physical value, and small enough that the drag law (k s²), the attitude noise's rotation (θ⁴ in
`so3.exp`) and the bias walk stay finite in float64, with no overflow. Up to it a value is
taken at face value: a flow or push that overwhelms the vehicle diverges at once, and the
episode ends with ``info["diverged"]``."""
_FOREVER = 2**62
"""A push's steps where its duration outlasts any episode (fits an int64 step counter)."""

PERTURBATION_ARGUMENTS: dict[str, Any] = {
    "wind": None,
    "current": None,
    "push": None,
    "actuator_lag": None,
    "action_delay": None,
    "sensor_noise": None,
    "sensor_bias": None,
    "bias_walk": None,
    "observation_delay": None,
    "imu": False,
}
"""The perturbation keywords every env takes (all off by default); ``wind`` only on the aerial
vehicles, ``current`` only on the torpedo (`InertialEnv.medium`)."""

# the columns of a noise row: what one env step (or a reset) draws
_GUST = slice(0, 3)
_ARRIVAL = 3
_PUSH_DIRECTIONS = slice(4, 10)
_SENSOR = slice(10, 25)
_WALK = slice(25, 40)
ROW_SIZE = 40
TABLE_STEPS = 128
"""Rows a `NoiseTable` draws at once."""


def drag_force(flow: np.ndarray, velocity: np.ndarray, coefficient: float) -> np.ndarray:
    """F = k‖w − v‖(w − v) (N), k = ½ρ C_D A: the quadratic drag of a bluff body in a flow of
    velocity w (m/s) moving at v ((..., 3) arrays in one frame; F in it). Elementwise
    arithmetic only, so one world and a batch give the same bits."""
    d = flow - velocity
    speed = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
    return (coefficient * speed)[..., None] * d


def _unit(x: np.ndarray) -> np.ndarray:
    """x/‖x‖ over the last axis of 3 (elementwise arithmetic, as `drag_force`)."""
    norm = np.sqrt(x[..., 0] * x[..., 0] + x[..., 1] * x[..., 1] + x[..., 2] * x[..., 2])
    return x / np.maximum(norm, 1e-300)[..., None]


def _real(name: str, value: Any, *, low: float = 0.0, inclusive: bool = True) -> float:
    """`check_number`'s finite real above `low`, and at most `MAX_MAGNITUDE` in size."""
    value = check_number(name, value, low=low, inclusive=inclusive)
    if abs(value) > MAX_MAGNITUDE:
        raise ValueError(
            f"{name} must be at most {MAX_MAGNITUDE:g} in size (beyond it the formulas "
            f"overflow float64), got {value!r}"
        )
    return value


def _delay(name: str, value: Any) -> int:
    """A delay in env steps: an integer in [0, `MAX_DELAY_STEPS`]."""
    value = check_integer(name, value, low=0)
    if value > MAX_DELAY_STEPS:
        raise ValueError(
            f"{name} must be at most {MAX_DELAY_STEPS} env steps (the shortest time limit: "
            f"a longer delay delivers nothing within an episode), got {value!r}"
        )
    return value


def _value_or_range(name: str, value: Any, *, integer: bool = False) -> Any:
    """A value ≥ 0 held for every episode, or a (low, high) range drawn at each reset: a
    delay (`integer`, `_delay`) or a real number (`_real`)."""
    check = _delay if integer else _real
    if isinstance(value, tuple | list):
        if len(value) != 2:
            raise ValueError(f"{name} must be a number or a (low, high) range, got {value!r}")
        low, high = check(f"{name}[0]", value[0]), check(f"{name}[1]", value[1])
        if low > high:
            raise ValueError(f"{name} range must have low <= high, got {value!r}")
        return (low, high) if low != high else low
    return check(name, value)


def _settings(name: str, value: Any, defaults: dict[str, Any]) -> dict[str, Any] | None:
    if value is None:
        return None
    if not isinstance(value, dict):
        raise TypeError(f"{name} must be a dict or None, got {type(value).__name__}")
    unknown = set(value) - set(defaults)
    if unknown:
        raise ValueError(f"unknown {name} keys {sorted(unknown)}; known: {list(defaults)}")
    return {**defaults, **value}


def _sigmas(name: str, value: Any) -> np.ndarray | None:
    """{group: σ} as 15 per-component σ's (SENSOR_GROUPS' order, 3 each); None if all 0."""
    settings = _settings(name, value, dict.fromkeys(SENSOR_GROUPS, 0.0))
    if settings is None:
        return None
    sigmas = [_real(f"{name}[{g!r}]", settings[g]) for g in SENSOR_GROUPS]
    return np.repeat(sigmas, 3) if any(sigmas) else None


@dataclass(frozen=True)
class Perturbations:
    """The checked perturbation keywords of an env (see the module docstring); `None` fields
    are off. `dt`: the env step (s); `substep`: MuJoCo's timestep (s)."""

    medium: str | None
    flow: dict[str, Any] | None
    push: dict[str, Any] | None
    actuator_lag: Any
    action_delay: Any
    noise: np.ndarray | None
    bias: np.ndarray | None
    walk: np.ndarray | None
    observation_delay: Any
    imu: bool
    dt: float
    substep: float
    frame_skip: int

    @property
    def random_in_time(self) -> bool:
        """Anything drawn at every step: gusts, pushes, sensor noise, bias (initial or walk)."""
        gusty = self.flow is not None and self.flow["gust"] > 0.0
        return gusty or any(x is not None for x in (self.push, self.noise, self.bias, self.walk))

    @property
    def senses(self) -> bool:
        """The observation reads a sensed state (noise, bias or the IMU), not the true one."""
        return self.imu or any(x is not None for x in (self.noise, self.bias, self.walk))

    @property
    def max_action_delay(self) -> int:
        d = self.action_delay
        return 0 if d is None else d[1] if isinstance(d, tuple) else d

    @property
    def max_observation_delay(self) -> int:
        d = self.observation_delay
        return 0 if d is None else d[1] if isinstance(d, tuple) else d

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """One episode's values, drawn from the env's generator `rng` in a fixed order: the
        flow's speed (a range) and direction (None), the lag's τ, the action delay, the
        observation delay (ranges), then the seed of the episode's `NoiseTable` if anything
        is random in time. Returns what the reset info reports (``info["perturbation"]``)
        and, under ``"noise_seed"``, that seed."""
        values: dict[str, Any] = {}
        if self.flow is not None:
            speed, direction = self.flow["speed"], self.flow["direction"]
            values[f"{self.medium}_speed"] = float(
                rng.uniform(*speed) if isinstance(speed, tuple) else speed
            )
            values[f"{self.medium}_direction"] = float(
                rng.uniform(-math.pi, math.pi) if direction is None else direction
            )
        for key in ("actuator_lag", "action_delay", "observation_delay"):
            value = getattr(self, key)
            if value is None:
                continue
            if isinstance(value, tuple):
                value = (
                    int(rng.integers(value[0], value[1] + 1))
                    if key != "actuator_lag"
                    else float(rng.uniform(*value))
                )
            values[key] = value
        if self.random_in_time:
            values["noise_seed"] = int(rng.integers(0, 2**63 - 1))
        return values


def check_perturbations(
    arguments: dict[str, Any], medium: str | None, dt: float, substep: float, frame_skip: int
) -> Perturbations | None:
    """The env's perturbation keywords (`PERTURBATION_ARGUMENTS`) checked: None if all off.
    `medium`: the vehicle's flow keyword ("wind", "current" or None: neither)."""
    for name in ("wind", "current"):
        if arguments.get(name) is not None and name != medium:
            allowed = f"it takes {medium!r}" if medium else "it moves in no wind or current"
            raise ValueError(f"{name} does not apply to this vehicle: {allowed}")
    flow = _settings(medium or "wind", arguments.get(medium or "wind"), FLOW_KEYS)
    if flow is not None:
        flow["speed"] = _value_or_range(f"{medium}['speed']", flow["speed"])
        if flow["direction"] is not None:
            flow["direction"] = _real(f"{medium}['direction']", flow["direction"], low=-math.inf)
        flow["gust"] = _real(f"{medium}['gust']", flow["gust"])
        flow["gust_time"] = _real(f"{medium}['gust_time']", flow["gust_time"], inclusive=False)
    push = _settings("push", arguments.get("push"), PUSH_KEYS)
    if push is not None:
        for key in PUSH_KEYS:
            push[key] = _real(f"push[{key!r}]", push[key])
        if push["rate"] * dt >= 1.0:
            raise ValueError(f"push['rate'] must be below 1/dt = {1.0 / dt:g} per s")
        # rate·dt == 0 only where it underflows (rate < 1e-300 or so): never, as rate 0
        if push["force"] == push["torque"] == 0.0 or push["rate"] * dt == 0.0:
            push = None
    lag = arguments.get("actuator_lag")
    delay = arguments.get("action_delay")
    observation_delay = arguments.get("observation_delay")
    imu = arguments.get("imu", False)
    if not isinstance(imu, bool):
        raise TypeError(f"imu must be True or False, got {imu!r}")
    config = Perturbations(
        medium=medium,
        flow=flow,
        push=push,
        actuator_lag=None if lag is None else _value_or_range("actuator_lag", lag),
        action_delay=None
        if delay is None
        else _value_or_range("action_delay", delay, integer=True),
        noise=_sigmas("sensor_noise", arguments.get("sensor_noise")),
        bias=_sigmas("sensor_bias", arguments.get("sensor_bias")),
        walk=_sigmas("bias_walk", arguments.get("bias_walk")),
        observation_delay=None
        if observation_delay is None
        else _value_or_range("observation_delay", observation_delay, integer=True),
        imu=imu,
        dt=dt,
        substep=substep,
        frame_skip=frame_skip,
    )
    fields = (config.flow, config.push, config.actuator_lag, config.action_delay)
    more = (config.noise, config.bias, config.walk, config.observation_delay)
    if not imu:
        for name, sigmas in zip(("sensor_noise", "sensor_bias", "bias_walk"), more, strict=False):
            if sigmas is not None and sigmas[12:].any():
                raise ValueError(
                    f"{name}['acceleration'] is the accelerometer's: it needs imu=True"
                )
    if all(x is None for x in (*fields, *more)) and not imu:
        return None
    return config


class NoiseTable:
    """An episode's white noise: its own generator (seeded by the episode's ``noise_seed``)
    drawing `TABLE_STEPS` rows of `ROW_SIZE` standard normals at a time; `next()` is the next
    row. The batched env keeps one per world."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.rows = self.rng.standard_normal((TABLE_STEPS, ROW_SIZE))
        self.col = 0

    def next(self) -> np.ndarray:
        if self.col == TABLE_STEPS:
            self.rows = self.rng.standard_normal((TABLE_STEPS, ROW_SIZE))
            self.col = 0
        row = self.rows[self.col]
        self.col += 1
        return row


class Disturbances:
    """The perturbation state of n worlds (the single env: n = 1) and its per-step formulas.

    Arrays have a leading world axis; `sel` picks the worlds a call concerns (a slice or an
    index array, as the batched env's stepped worlds). Per world: the flow's steady part and
    gust (book world frame), the push acting and its steps left, the sensor biases, the noise
    row of the last step, the lag's output u and factors e^{−jh/τ}, the action and observation
    delay lines.
    """

    def __init__(self, config: Perturbations, n: int, nu: int, obs_dim: int) -> None:
        self.config = config
        self.n, self.nu = n, nu
        f = config.frame_skip
        self.mean_flow = np.zeros((n, 3))
        self.gust = np.zeros((n, 3))
        self.push = np.zeros((n, 6))
        self.push_left = np.zeros(n, dtype=np.int64)
        self.bias = np.zeros((n, 15))
        self.sensor_noise = np.zeros((n, 15))
        self.lag_u = np.zeros((n, nu))
        self.lag_factors = np.ones((n, f + 1))  # e^{-j h/τ}, j = 0..frame_skip
        self.lagged = np.zeros(n, dtype=bool)
        k, d = config.max_action_delay, config.max_observation_delay
        self.action_delay = np.zeros(n, dtype=np.int64)
        self.actions = np.zeros((n, k + 1, nu))  # a ring: the newest at action_head
        self.action_head = np.zeros(n, dtype=np.int64)
        self.observation_delay = np.zeros(n, dtype=np.int64)
        self.observations = np.zeros((n, d + 1, obs_dim))  # a ring: the newest at its head
        self.observation_head = np.zeros(n, dtype=np.int64)
        self._index = np.arange(n)
        self.tables: list[NoiseTable | None] = [None] * n
        self.draws: list[dict[str, Any]] = [{} for _ in range(n)]
        flow = config.flow
        self._gust_a = math.exp(-config.dt / flow["gust_time"]) if flow else 0.0
        self._gust_b = flow["gust"] * math.sqrt(1.0 - self._gust_a**2) if flow else 0.0
        push = config.push
        if push is not None:
            # P(ξ > t) = rate·dt for a standard normal ξ; -Φ⁻¹(p), not Φ⁻¹(1 − p), which
            # rounds to Φ⁻¹(1) = inf for p below 1e-16
            self._push_threshold = -NormalDist().inv_cdf(push["rate"] * config.dt)
            self._push_steps = min(max(1, round(push["duration"] / config.dt)), _FOREVER)
        self._walk = None if config.walk is None else config.walk * math.sqrt(config.dt)

    # -- copies of one world (the batched env's call_world) -----------------------------------
    def take(self, i: int) -> Disturbances:
        """World i alone, as a single env's state (a copy)."""
        one = copy.copy(self)
        one.n, one._index = 1, np.arange(1)
        for name in self._arrays():
            setattr(one, name, getattr(self, name)[i : i + 1].copy())
        one.tables = [copy.deepcopy(self.tables[i])]
        one.draws = [dict(self.draws[i])]
        return one

    def put(self, i: int, one: Disturbances) -> None:
        """World i takes a single env's state (`take`'s inverse)."""
        for name in self._arrays():
            getattr(self, name)[i] = getattr(one, name)[0]
        self.tables[i] = copy.deepcopy(one.tables[0])
        self.draws[i] = dict(one.draws[0])

    @staticmethod
    def _arrays() -> tuple[str, ...]:
        return (
            "mean_flow",
            "gust",
            "push",
            "push_left",
            "bias",
            "sensor_noise",
            "lag_u",
            "lag_factors",
            "lagged",
            "action_delay",
            "actions",
            "action_head",
            "observation_delay",
            "observations",
            "observation_head",
        )

    # -- reset --------------------------------------------------------------------------------
    def reset(self, worlds: list[int], draws: list[dict[str, Any]], trims: np.ndarray) -> None:
        """Worlds `worlds` start their episodes with `draws` (`Perturbations.draw`) and the trim
        actions `trims` (len(worlds), nu): the flow's steady part, the lag and delay settings
        and their initial trim, then the first noise row: the gust's stationary draw, the
        initial biases and the reset observation's sensor noise (`sense_reset` follows)."""
        config, h = self.config, self.config.substep
        for i, values, trim in zip(worlds, draws, trims, strict=True):
            self.draws[i] = values
            if config.flow is not None:
                medium = config.medium
                speed, direction = values[f"{medium}_speed"], values[f"{medium}_direction"]
                self.mean_flow[i] = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
            tau = values.get("actuator_lag", 0.0)
            self.lagged[i] = tau > 0.0
            self.lag_factors[i] = [
                math.exp(-j * h / tau) if tau > 0.0 else float(j == 0)
                for j in range(config.frame_skip + 1)
            ]
            self.lag_u[i] = trim
            self.action_delay[i] = values.get("action_delay", 0)
            self.actions[i] = trim
            self.action_head[i] = 0
            self.observation_delay[i] = values.get("observation_delay", 0)
            self.push[i] = 0.0
            self.push_left[i] = 0
            if "noise_seed" in values:
                table = self.tables[i] = NoiseTable(values["noise_seed"])
                row = table.next()
                flow_sigma = config.flow["gust"] if config.flow else 0.0
                self.gust[i] = flow_sigma * row[_GUST]
                self.bias[i] = 0.0 if config.bias is None else config.bias * row[_WALK]
                self.sensor_noise[i] = 0.0 if config.noise is None else config.noise * row[_SENSOR]
            else:
                self.tables[i] = None
                self.gust[i] = self.bias[i] = self.sensor_noise[i] = 0.0

    def fill_observations(self, worlds: Any, obs: np.ndarray) -> None:
        """The observation delay lines of `worlds` start full of their reset observation."""
        self.observations[worlds] = obs[:, None, :]
        self.observation_head[worlds] = 0

    # -- one env step ---------------------------------------------------------------------------
    def actuate(self, actions: np.ndarray, sel: Any) -> np.ndarray:
        """What reaches the vehicle in each MuJoCo step of this env step: the actions
        (m, nu) delayed (`action_delay`) and lagged (`actuator_lag`), (m, frame_skip, nu).
        Advances both states."""
        if self.config.action_delay is not None:
            commanded = self._delayed(
                self.actions, self.action_head, self.action_delay, actions, sel
            )
        else:
            commanded = actions
        f = self.config.frame_skip
        if self.config.actuator_lag is None:
            return np.repeat(commanded[:, None, :], f, axis=1)
        u0, factors = self.lag_u[sel], self.lag_factors[sel]
        gap = (u0 - commanded)[:, None, :]  # u(t) = a + (u0 - a) e^{-t/τ}
        applied = commanded[:, None, :] + gap * factors[:, :f, None]
        self.lag_u[sel] = commanded + gap[:, 0] * factors[:, f, None]
        return applied

    def step_inputs(
        self, actions: np.ndarray, velocity: np.ndarray, sel: Any, wind_drag: float | None
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """One env step's inputs of the m worlds `sel` under the perturbations, for the single
        and the batched env alike, in MuJoCo's world frame: the actions (m, nu) as they reach
        the actuators in each MuJoCo step (m, frame_skip, nu; `actuate`); the wrench (m, 6) on
        the vehicle's centre of mass (its xfrc_applied): the wind's drag (`drag_force`, with
        `wind_drag` = ½ρC_D·A; None: the flow does not act as a wind) at the vehicle's
        velocities `velocity` (m, 3: the free joint's qvel) plus the push; and the flow's
        velocity (m, 3), which a vehicle's own model takes (the torpedo's current). None
        where off. Advances the actuators' state."""
        applied = self.actuate(actions, sel)
        flow, push = self.flow(sel), self.push_wrench(sel)
        drag = flow is not None and wind_drag is not None
        wrench = None
        if drag or push is not None:
            wrench = np.zeros((len(velocity), 6))
            if drag:
                wrench[:, :3] = drag_force(flip_vector(flow), velocity, wind_drag)
            if push is not None:
                wrench[:, :3] += flip_vector(push[:, :3])
                wrench[:, 3:] += flip_vector(push[:, 3:])
        return applied, wrench, None if flow is None else flip_vector(flow)

    def flow(self, sel: Any) -> np.ndarray | None:
        """The wind's or current's velocity (m, 3) in the book's world frame, this step."""
        if self.config.flow is None:
            return None
        return self.mean_flow[sel] + self.gust[sel]

    def push_wrench(self, sel: Any) -> np.ndarray | None:
        """The push's force and torque (m, 6), book world frame, this step."""
        return None if self.config.push is None else self.push[sel]

    def advance(self, sel: Any, worlds: np.ndarray) -> None:
        """After an env step of the worlds `worlds` (their indices; `sel` the same worlds as a
        selector): each reads its next noise row; the gust, the push and the biases move on,
        and the row's sensor noise is the next observation's."""
        config = self.config
        if not config.random_in_time:
            return
        rows = np.stack([self.tables[i].next() for i in worlds.tolist()])
        if config.flow is not None and config.flow["gust"] > 0.0:
            self.gust[sel] = self._gust_a * self.gust[sel] + self._gust_b * rows[:, _GUST]
        if config.push is not None:
            left = np.maximum(self.push_left[sel] - 1, 0)
            push = np.where((left > 0)[:, None], self.push[sel], 0.0)
            start = (left == 0) & (rows[:, _ARRIVAL] > self._push_threshold)
            if start.any():
                directions = rows[start, _PUSH_DIRECTIONS]
                push[start, :3] = config.push["force"] * _unit(directions[:, :3])
                push[start, 3:] = config.push["torque"] * _unit(directions[:, 3:])
                left[start] = self._push_steps
            self.push[sel], self.push_left[sel] = push, left
        if self._walk is not None:
            self.bias[sel] = self.bias[sel] + self._walk * rows[:, _WALK]
        if config.noise is not None:
            self.sensor_noise[sel] = config.noise * rows[:, _SENSOR]

    def sense(
        self, s: RigidState, sel: Any, imu: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[RigidState, np.ndarray | None]:
        """The state the observation reads: the true one (m worlds) with the sensor noise of
        this step and the biases added (attitude: R Exp(n_a + b_a), body frame), and with `imu`
        (the gyro's and the accelerometer's readings, (m, 3) each, book body frame) the gyro
        for the rate; returns it and the accelerometer's noisy reading (None without `imu`)."""
        e = self.sensor_noise[sel] + self.bias[sel]
        rate = s.omega_r if imu is None else imu[0]
        sensed = RigidState(
            s.p + e[:, 0:3], s.R @ so3.exp(e[:, 3:6]), s.v_r + e[:, 6:9], rate + e[:, 9:12]
        )
        return sensed, None if imu is None else imu[1] + e[:, 12:15]

    def delay_observation(self, obs: np.ndarray, sel: Any) -> np.ndarray:
        """The observation the policy sees: `obs` (m, dim) of this step enters the delay line,
        the one of `observation_delay` steps ago leaves it."""
        if self.config.observation_delay is None:
            return obs
        lines, heads = self.observations, self.observation_head
        return self._delayed(lines, heads, self.observation_delay, obs, sel)

    def _delayed(
        self, lines: np.ndarray, heads: np.ndarray, delays: np.ndarray, new: np.ndarray, sel: Any
    ) -> np.ndarray:
        """A step of the delay lines `lines` (n, k + 1, dim) of the worlds `sel`, rings whose
        newest entry is at `heads` (n,): `new` (m, dim) enters, and the entries `delays` steps
        older than it leave (m, dim). A step costs the same whatever k (no line is copied)."""
        worlds = self._index[sel]
        head = (heads[worlds] + 1) % lines.shape[1]
        lines[worlds, head] = new
        heads[worlds] = head
        return lines[worlds, (head - delays[worlds]) % lines.shape[1]]

    def infos(self, worlds: Any) -> dict[str, np.ndarray]:
        """The reset info's ``perturbation`` values of `worlds` (arrays), without the seed."""
        keys = [k for k in self.draws[worlds[0]] if k != "noise_seed"] if len(worlds) else []
        return {k: np.array([self.draws[i][k] for i in worlds]) for k in keys}
