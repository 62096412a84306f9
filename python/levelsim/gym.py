"""Reinforcement-learning environments over levelsim (optional: ``pip install
'levelsim[gym]'``, Gymnasium and PettingZoo from PyPI): the plant, the motion law and the run's
end are levelsim's; the policy sets the pistons' forces each communication step.

- :class:`LevelingEnv`: a Gymnasium environment for the whole team (one policy, the centralised
  view);
- :class:`LevelingParallelEnv`: a PettingZoo parallel environment where each robot is an agent
  (the paper's decentralised scheme), each seeing the IMU and its own piston;
- :class:`LevelingVectorEnv`: many :class:`LevelingEnv` worlds as one Gymnasium vector
  environment, each world on a Rust thread of its own, stepped together with the GIL released
  (autoreset on the next step, Gymnasium's default).

Observations: the IMU's payload roll and pitch [rad], then the piston lengths [m] and velocities
[m/s] (all robots for :class:`LevelingEnv`, its own for an agent). Actions: piston forces as a
fraction of ``controller.force_max`` in [-1, 1]. Reward per step: minus the payload's tilt from
its set-point [deg] (and ``fault_penalty`` once on a fault). An episode terminates on a fault
(the payload fell or slid, a robot tipped) and is truncated at the scenario's duration or when
the route is completed. ``reset(seed=k)`` runs the scenario with ``seed = k`` (its sensor noise
and terrain sub-seeds): the same seed gives the same episode, bit for bit. The policy's start-up
is its own: the team drives once the payload is level within ``settle_tolerance_deg``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from . import FaultError, Simulation, _levelsim, _pairs, _scenario_arg

__all__ = ["LevelingEnv", "LevelingParallelEnv", "LevelingVectorEnv"]


def _low(n):
    """The observations' lower bounds for `n` pistons: roll and pitch -pi [rad], lengths -10 m,
    velocities -100 m/s (far outside anything a run that has not faulted reaches)."""
    return np.array([-np.pi, -np.pi] + [-10.0] * n + [-100.0] * n, dtype=np.float32)


class _World:
    """One levelsim run driven by forces: shared by both environments."""

    def __init__(self, scenario, overrides, fault_penalty):
        self.scenario = scenario
        self.overrides = dict(overrides or {})
        self.fault_penalty = float(fault_penalty)
        probe = Simulation(scenario, self.overrides, controller="python")
        self.n = len(probe.controller_inputs())
        self.force_max = np.array([p["force_max"] for p in probe.controller_parameters()])
        self.sim = probe

    def reset(self, seed):
        over = dict(self.overrides)
        if seed is not None:
            over["seed"] = int(seed)
        self.sim = Simulation(self.scenario, over, controller="python")
        self.fault = None

    def inputs(self):
        return self.sim.controller_inputs()

    def step(self, fractions):
        f = np.clip(np.asarray(fractions, dtype=np.float64), -1.0, 1.0) * self.force_max
        self.sim.set_controller_outputs(
            [{"piston_force": float(x), "leveling_active": True} for x in f])
        try:
            self.sim.step()
        except FaultError as e:
            self.fault = str(e)
        x = self.inputs()[0]
        tilt = math.degrees(math.hypot(x["payload_roll"] - x["target_roll"],
                                       x["payload_pitch"] - x["target_pitch"]))
        reward = -tilt - (self.fault_penalty if self.fault else 0.0)
        terminated = self.fault is not None
        truncated = not terminated and self.sim.done
        return reward, terminated, truncated


class LevelingEnv(gymnasium.Env):
    """The whole team as one agent (see the module's text).

    Args:
        scenario: a built-in name or a scenario file (default ``tilt-5-0``: a team standing on
            a 5 deg slope).
        overrides: dotted keys to values, as ``levelsim.run``'s.
        fault_penalty: subtracted from the reward of the step that faulted.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario="tilt-5-0", overrides=None, fault_penalty=100.0):
        self._w = _World(scenario, overrides, fault_penalty)
        n = self._w.n
        self.observation_space = spaces.Box(_low(n), -_low(n), (2 + 2 * n,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)

    def _obs(self):
        xs = self._w.inputs()
        v = [xs[0]["payload_roll"], xs[0]["payload_pitch"]]
        v += [x["piston_length"] for x in xs] + [x["piston_velocity"] for x in xs]
        return np.asarray(v, dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._w.reset(seed)
        return self._obs(), {}

    def step(self, action):
        reward, terminated, truncated = self._w.step(action)
        info: dict[str, Any] = {"time": self._w.sim.time}
        if self._w.fault:
            info["fault"] = self._w.fault
        return self._obs(), float(reward), terminated, truncated, info

    def metrics(self) -> dict[str, Any]:
        """The episode's metrics so far (metrics.json's keys)."""
        return self._w.sim.metrics()


try:
    from pettingzoo import ParallelEnv
except ImportError:  # pragma: no cover - the extra is optional
    ParallelEnv = object


class LevelingParallelEnv(ParallelEnv):
    """Each robot an agent (``robot_1``, ...), all stepping at once (see the module's text):
    an agent observes the IMU's roll and pitch and its own piston's length and velocity, acts
    with its own piston's force, and all share the team's reward."""

    metadata = {"render_modes": [], "name": "levelsim_leveling_v0"}

    def __init__(self, scenario="tilt-5-0", overrides=None, fault_penalty=100.0):
        self._w = _World(scenario, overrides, fault_penalty)
        self.possible_agents = [f"robot_{i + 1}" for i in range(self._w.n)]
        self.agents = []
        self._obs_space = spaces.Box(_low(1), -_low(1), (4,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def _obs(self):
        xs = self._w.inputs()
        return {a: np.asarray([x["payload_roll"], x["payload_pitch"], x["piston_length"],
                               x["piston_velocity"]], dtype=np.float32)
                for a, x in zip(self.possible_agents, xs)}

    def reset(self, seed=None, options=None):
        self._w.reset(seed)
        self.agents = list(self.possible_agents)
        return self._obs(), {a: {} for a in self.agents}

    def step(self, actions):
        f = [float(np.asarray(actions[a]).reshape(-1)[0]) if a in actions else 0.0
             for a in self.possible_agents]
        reward, terminated, truncated = self._w.step(f)
        obs = self._obs()
        agents = self.agents
        rewards = {a: float(reward) for a in agents}
        terms = {a: terminated for a in agents}
        truncs = {a: truncated for a in agents}
        infos = {a: ({"fault": self._w.fault} if self._w.fault else {}) for a in agents}
        if terminated or truncated:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def metrics(self) -> dict[str, Any]:
        """The episode's metrics so far (metrics.json's keys)."""
        return self._w.sim.metrics()


class LevelingVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` worlds of :class:`LevelingEnv` (the same observations, actions, rewards and
    episode ends, world by world bit for bit), each a levelsim simulation on a Rust thread of
    its own: one ``step`` steps them all at once with the GIL released, so N worlds on N cores
    take about the time of one. ``reset(seed=k)`` seeds world i with ``k + i``. A world whose
    episode ended is reset by the next ``step`` (its action ignored; reward 0), as Gymnasium's
    ``AutoresetMode.NEXT_STEP``; its new seed is the last one plus ``num_envs``.

    Args:
        num_envs: worlds (1 to 1024).
        scenario, overrides, fault_penalty: as :class:`LevelingEnv`'s.
    """

    metadata = {"render_modes": [], "autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs=2, scenario="tilt-5-0", overrides=None, fault_penalty=100.0):
        self.num_envs = int(num_envs)
        self._scenario = _scenario_arg(scenario)
        self._overrides = _pairs(overrides)
        self._penalty = float(fault_penalty)
        probe = _World(scenario, overrides, fault_penalty)
        n = probe.n
        self._force_max = probe.force_max
        del probe
        self.single_observation_space = spaces.Box(_low(n), -_low(n), (2 + 2 * n,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(
            self.single_action_space, self.num_envs)
        self._worlds = _levelsim.Worlds(self.num_envs)
        self._seeds = [None] * self.num_envs
        self._ended = np.zeros(self.num_envs, dtype=bool)

    def _reset_worlds(self, worlds):
        return self._worlds.reset(list(worlds), self._scenario, self._overrides,
                                  [self._seeds[i] for i in worlds])

    def reset(self, *, seed=None, options=None):
        # Gymnasium's own RNG takes an int (a list of seeds is each world's, ours)
        if isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            self._seeds = [int(seed) + i for i in range(self.num_envs)]
        elif seed is not None:
            super().reset(seed=None)
            self._seeds = [None if x is None else int(x) for x in seed]
            if len(self._seeds) != self.num_envs:
                raise ValueError(f"{len(self._seeds)} seeds for {self.num_envs} worlds")
        else:
            super().reset(seed=None)
        got = self._reset_worlds(range(self.num_envs))
        self._ended[:] = False
        obs = np.stack([np.asarray(o[0], dtype=np.float32) for o in got])
        return obs, {"time": np.array([o[4] for o in got])}

    def step(self, actions):
        a = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0) * self._force_max
        ended = np.flatnonzero(self._ended)
        # the worlds that ended last step start again (their seeds move on by num_envs)
        fresh = {}
        if len(ended):
            for i in ended:
                if self._seeds[i] is not None:
                    self._seeds[i] += self.num_envs
            fresh = dict(zip(ended, self._reset_worlds(ended)))
        # the others step (a fresh world's reset is its step)
        going = [i for i in range(self.num_envs) if i not in fresh]
        stepped = dict(zip(going, self._worlds.step([[float(x) for x in a[i]] for i in going],
                                                    going))) if going else {}
        obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, np.float32)
        rewards = np.zeros(self.num_envs)
        terms = np.zeros(self.num_envs, dtype=bool)
        truncs = np.zeros(self.num_envs, dtype=bool)
        faults = [""] * self.num_envs
        for i in range(self.num_envs):
            if i in fresh:
                obs[i] = fresh[i][0]
                continue
            o, tilt, fault, done, _ = stepped[i]
            obs[i] = o
            terms[i] = fault is not None
            truncs[i] = not terms[i] and done
            rewards[i] = -tilt - (self._penalty if terms[i] else 0.0)
            faults[i] = fault or ""
        self._ended = terms | truncs
        return obs, rewards, terms, truncs, {"fault": np.array(faults, dtype=object)}

    def metrics(self, i: int) -> dict[str, Any]:
        """World ``i``'s episode metrics so far (metrics.json's keys)."""
        import json
        return json.loads(self._worlds.metrics_json(int(i)))

    def close(self, **kwargs):
        self._worlds = None
