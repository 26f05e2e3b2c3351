"""gymnasium environments over the evtraction engine — put your own controller in the loop.

Importing this module registers three environments (gymnasium >= 1.0)::

    >>> import gymnasium as gym
    >>> import evtraction_rs.envs
    >>> env = gym.make("evtraction/IPMSM-DTC-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.action_space
    ((16,), Discrete(8))
    >>> obs, reward, terminated, truncated, info = env.step(3)   # apply V3 over one 20 µs period

* ``evtraction/IPMSM-DTC-v0`` — the Table 1 IPMSM on Test 1's bench; ``Discrete(8)`` actions:
  the switch state S_abc (bit 2 = leg a, bit 1 = leg b, bit 0 = leg c) held over one control
  period.
* ``evtraction/IPMSM-Duty-v0`` — the same bench; ``Box(0, 1, (3,))`` actions: the duty cycles
  of centre-aligned PWM on the three legs (integrated exactly, switching instant by instant).
* ``evtraction/EV-SharedInverter-v0`` — the Test 2 vehicle (four in-wheel motors, two shared
  inverters); ``MultiDiscrete([8, 8])`` actions: one switch state per inverter (A: M1+M2, B: M3+M4);
  with ``action_type="duty"``, ``Box(0, 1, (2, 3))``: each inverter's three PWM duty cycles.

The built-in speed loop, MTPA, flux estimator and MRAS keep running: the agent replaces the
switching layer and can read the references T*, ψ* they make (entries ``torque_ref``,
``flux_ref``), or ignore them. ``builtin_selector=False`` skips the built-in switching selector
(its decision is replaced anyway): the same episode at a lower cost. The scenario metrics of
``run("test1")`` / ``run("test2")`` (windows, speed tracker, observer errors) are not accumulated
unless ``metrics=True`` (then ``env.unwrapped.metrics()`` returns them; the steps are the same
bits either way, with 9.5 % fewer instructions without). ``env.unwrapped.raw()`` gives the unnormalised observation in SI
units (true and estimated flux and torque, the sector, the built-in decision, ...).

Conventions (those of gym-electric-motor where sensible):

* **Observation**: float32, each entry divided by its limit and clipped to [-1, 1]
  (``observation_space = Box(-1, 1)``); names in ``env.unwrapped.obs_names``, limits in
  ``env.unwrapped.limits``.
* **Reference generator**: a new speed reference every ``ref_hold_steps`` periods, uniform in
  [-``ref_max``, ``ref_max``] rad/s (Test 1; default 150) or [0, ``ref_max``] m/s (Test 2; default
  20), seeded by ``reset(seed=...)``; ``random_reference=False`` keeps the scenario's profile.
* **Reward** (in [-1, 0]): ``-(w_torque |T*-T|/T_n + w_flux |ψ*-|ψ||/ψ_n + w_speed |Ω*-Ω|/Ω_lim
  + w_switching n_sw/3) / Σw`` from the state after the action (true torque and flux; T_n =
  1.5 p Φ_f I_max, ψ_n = Φ_f; n_sw = legs switched). Defaults: w_torque = w_flux = 1, others 0.
* **terminated** when a stator current exceeds ``current_limit_a`` (default 1.5 I_max of the
  motor preset) or a shaft speed exceeds ``speed_limit_rad_s`` (default 1.2 × base speed);
  **truncated** after ``episode_steps`` actions (default 2000 = 40 ms).
* ``reset(seed=...)`` is deterministic; ``render()`` (``render_mode="rgb_array"``) returns an
  RGB array of the last window (up to 1000 periods).
* ``snapshot()`` / ``restore(snap)`` copy and return to the complete state (cheap and exact, for
  MPC and tree search); environments pickle (config + seed + actions, rebuilt by replay).

Test 1 environments default to ``config={"control": {"controller": "dtc", "speed_source":
"encoder"}, "integrator": {"method": "rk6", "n_sub": 1}}`` (the built-in references of the
conventional DTC on the encoder; one sixth-order Runge-Kutta step per control period, more
accurate at the control instants than Test 1's four RK4 sub-steps and cheaper); a ``config`` of
one's own replaces that whole dict (and then runs the engine's defaults where it is silent: for
Test 1, the DTNC with the MRAS and four RK4 sub-steps), while keywords change single fields of it
(``integrator={"method": "rk4", "n_sub": 4}``: Test 1's plant step). Any config field of ``run("test1")`` / ``run("test2")`` can be passed as keyword
(``integrator={"n_sub": 2}``, ...). ``VectorEnv(id, num_envs=N)`` steps N environments in one call without the
GIL, writing the results straight into numpy arrays (``threads=2`` splits them over two worker
threads, ``threads=0`` chooses; results do not depend on it).
"""

from __future__ import annotations

import pickle  # noqa: F401  (documented: environments pickle)
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from .._native import EnvCore, VecEnvCore

__all__ = [
    "EVSharedInverterEnv",
    "IPMSMDTCEnv",
    "IPMSMDutyEnv",
    "VectorEnv",
    "register_envs",
]

_SETTINGS = (
    "episode_steps",
    "ref_hold_steps",
    "ref_max",
    "random_reference",
    "w_torque",
    "w_flux",
    "w_speed",
    "w_switching",
    "current_limit_a",
    "speed_limit_rad_s",
    "trace",
    "metrics",
    "builtin_selector",
)


def _split(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    settings = {k: kwargs.pop(k) for k in list(kwargs) if k in _SETTINGS}
    return settings, kwargs


class _Env(gym.Env):
    """Common part of the three environments (see the module documentation)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    _kind = ""

    def __init__(self, config=None, *, render_mode: str | None = None, **kwargs: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array' (got {render_mode!r})")
        if config is None:
            config = self._default_config()
        # The effective config is pickled, so that a pickle replays under the config it was made
        # with even if the defaults change.
        self._init = (config, render_mode, dict(kwargs))
        kwargs = dict(kwargs)
        self._kind = self._kind_of(kwargs)
        settings, overrides = _split(kwargs)
        self._core = EnvCore(self._kind, config, settings, **overrides)
        self.render_mode = render_mode
        self.obs_names = tuple(self._core.obs_names)
        self.raw_names = tuple(self._core.raw_names)
        self.limits = self._core.limits()
        n = len(self.obs_names)
        self.observation_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.action_space = self._action_space_of(self._kind)

    @classmethod
    def _kind_of(cls, kwargs: dict[str, Any]) -> str:
        """The native kind; removes the keywords that choose it from ``kwargs``."""
        return cls._kind

    @staticmethod
    def _action_space_of(kind: str) -> spaces.Space:
        return {
            "dtc": lambda: spaces.Discrete(8),
            "duty": lambda: spaces.Box(0.0, 1.0, (3,), np.float32),
            "ev": lambda: spaces.MultiDiscrete([8, 8]),
            "ev-duty": lambda: spaces.Box(0.0, 1.0, (2, 3), np.float32),
        }[kind]()

    @staticmethod
    def _default_config() -> dict:
        # The built-in references come from the conventional DTC on the encoder (its selector is
        # the cheapest, and the agent replaces it anyway). The plant takes one sixth-order
        # Runge-Kutta step per control period: an agent observes at control instants only, where
        # this is 14-120 times more accurate than Test 1's four RK4 sub-steps (60 times on the
        # reference case; Test 1 keeps them for its window metrics on their 5 us grid) for 7
        # right-hand sides instead of 16. The keyword ``integrator={"method": "rk4", "n_sub": 4}``
        # gives Test 1's plant step; a ``config`` of one's own replaces this whole dict.
        return {
            "control": {"controller": "dtc", "speed_source": "encoder"},
            "integrator": {"method": "rk6", "n_sub": 1},
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        s = int(self.np_random.integers(0, 2**63 - 1))
        return self._core.reset(s), {}

    def step(self, action):
        obs, reward, terminated, truncated = self._core.step(action)
        return obs, reward, terminated, truncated, {}

    def raw(self) -> dict[str, float]:
        """The unnormalised observation at the current instant (SI units), name → value."""
        return self._core.raw()

    def raw_array(self) -> np.ndarray:
        """``raw()`` as a float64 array in the order of ``raw_names``."""
        return self._core.raw_array()

    def window(self) -> dict[str, np.ndarray]:
        """The last window (up to 1000 periods) of the signals ``render()`` plots."""
        return self._core.window()

    def metrics(self) -> dict:
        """The engine's metrics of the episode so far (built with ``metrics=True``; else a
        ``ConfigError``)."""
        return self._core.metrics()

    @property
    def digest(self) -> str:
        """sha256 of the episode's trace (``""`` unless built with ``trace=True``)."""
        return self._core.digest

    def snapshot(self):
        """An exact snapshot of the complete state (``restore(snap)`` returns to it)."""
        return self._core.snapshot()

    def restore(self, snap) -> None:
        """Returns to ``snap`` (from an environment of the same kind)."""
        self._core.restore(snap)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import matplotlib

        matplotlib.use("Agg", force=False)
        from matplotlib.figure import Figure
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        w = self.window()
        names = list(w)
        t = w[names[0]] * 1e3
        fig = Figure(figsize=(6.4, 4.8), dpi=80)
        canvas = FigureCanvasAgg(fig)
        axes = fig.subplots(3, 1, sharex=True)
        for ax, (a, b) in zip(axes, [(1, 2), (3, 4), (5, 6)]):
            ax.plot(t, w[names[a]], label=names[a])
            ax.plot(t, w[names[b]], "--", label=names[b])
            ax.legend(loc="upper right", fontsize=6)
        axes[-1].set_xlabel("t [ms]")
        canvas.draw()
        img = np.asarray(canvas.buffer_rgba())[..., :3].copy()
        return img

    def __getstate__(self):
        seed, log = self._core.episode()
        return {"init": self._init, "seed": seed, "log": bytes(log), "np_random": self._np_random}

    def __setstate__(self, state):
        config, render_mode, kwargs = state["init"]
        self.__init__(config, render_mode=render_mode, **kwargs)
        self._core.restore_episode(state["seed"], state["log"])
        self._np_random = state["np_random"]


class IPMSMDTCEnv(_Env):
    """``evtraction/IPMSM-DTC-v0``: Test 1's bench, ``Discrete(8)`` switch-state actions."""

    _kind = "dtc"


class IPMSMDutyEnv(_Env):
    """``evtraction/IPMSM-Duty-v0``: Test 1's bench, ``Box(0, 1, (3,))`` PWM duty cycles."""

    _kind = "duty"

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        obs, reward, terminated, truncated = self._core.step(a)
        return obs, reward, terminated, truncated, {}


class EVSharedInverterEnv(_Env):
    """``evtraction/EV-SharedInverter-v0``: the Test 2 vehicle. ``action_type="switch"``
    (default): ``MultiDiscrete([8, 8])``, one switch state per inverter; ``action_type="duty"``:
    ``Box(0, 1, (2, 3))``, the duty cycles [d_a, d_b, d_c] of each inverter's centre-aligned PWM
    (row 0: inverter A, M1 + M2; row 1: inverter B, M3 + M4), integrated exactly over the switching
    instants of both inverters."""

    _kind = "ev"

    @classmethod
    def _kind_of(cls, kwargs: dict[str, Any]) -> str:
        t = kwargs.pop("action_type", "switch")
        if t not in ("switch", "duty"):
            raise ValueError(f"action_type must be 'switch' or 'duty' (got {t!r})")
        return "ev" if t == "switch" else "ev-duty"

    @staticmethod
    def _default_config() -> dict:
        return {}

    def step(self, action):
        dtype = np.int64 if self._kind == "ev" else np.float32
        obs, reward, terminated, truncated = self._core.step(np.asarray(action, dtype=dtype))
        return obs, reward, terminated, truncated, {}


_IDS = {
    "evtraction/IPMSM-DTC-v0": IPMSMDTCEnv,
    "evtraction/IPMSM-Duty-v0": IPMSMDutyEnv,
    "evtraction/EV-SharedInverter-v0": EVSharedInverterEnv,
}


def register_envs() -> None:
    """Registers the three ids with gymnasium (done on import; idempotent)."""
    for env_id, cls in _IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=f"{__name__}:{cls.__name__}")


class VectorEnv(gym.vector.VectorEnv):
    """``VectorEnv(id, num_envs=N, threads=1, **kwargs)``: N environments of ``id`` stepped in one
    Rust call with the GIL released (``threads`` > 1: split over that many worker threads, same
    results). gymnasium's ``VectorEnv`` API with next-step autoreset: the step after an episode
    ended resets that environment (its action ignored, reward 0). After ``reset(seed=s)``
    environment i runs the episode of a single environment reset with ``seed=s + i``; later
    autoresets draw their seeds deterministically from the last one."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, id: str, num_envs: int = 1, threads: int = 1, config=None, **kwargs: Any):
        cls = _IDS.get(id)
        if cls is None:
            raise ValueError(f"unknown environment id {id!r} (one of {sorted(_IDS)})")
        kwargs = dict(kwargs)
        self._kind = cls._kind_of(kwargs)
        settings, overrides = _split(kwargs)
        if config is None:
            config = cls._default_config()
        self._core = VecEnvCore(self._kind, num_envs, threads, config, settings, **overrides)
        self.num_envs = num_envs
        n = self._core.obs_len
        self.single_observation_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.single_action_space = cls._action_space_of(self._kind)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self.spec = None

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        if isinstance(seed, (list, tuple)):
            seeds = [int(s) for s in seed]
            super().reset(seed=seeds[0])
        else:
            super().reset(seed=seed)
            if seed is None:
                seeds = [int(s) for s in self.np_random.integers(0, 2**31 - 1, self.num_envs)]
            else:
                seeds = [int(seed) + i for i in range(self.num_envs)]
        # The engine seed of each environment as a single environment would draw it after
        # ``reset(seed=s)``: environment i of the vector is that environment.
        engine = [int(seeding.np_random(s)[0].integers(0, 2**63 - 1)) for s in seeds]
        return self._core.reset(engine), {}

    def step(self, actions):
        dtype = np.float64 if self._kind in ("duty", "ev-duty") else np.int64
        obs, reward, terminated, truncated = self._core.step(np.asarray(actions, dtype=dtype))
        return obs, reward, terminated, truncated, {}

    def raw_array(self, i: int) -> np.ndarray:
        """The raw observation of environment ``i``."""
        return self._core.raw_array(i)


register_envs()
