"""The Gymnasium and PettingZoo environments (levelsim.gym) pass the libraries' own checkers,
are reproducible per seed, end on a fault and at the scenario's duration."""
import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pettingzoo = pytest.importorskip("pettingzoo")

from levelsim.gym import LevelingEnv, LevelingParallelEnv  # noqa: E402


def test_the_gymnasium_env_passes_check_env():
    from gymnasium.utils.env_checker import check_env

    env = LevelingEnv("tilt-5-0", {"duration": 1.0})
    check_env(env, skip_render_check=True)


def test_the_pettingzoo_env_passes_the_parallel_api_test():
    from pettingzoo.test import parallel_api_test

    env = LevelingParallelEnv("tilt-5-0", {"duration": 1.0})
    parallel_api_test(env, num_cycles=200)


def test_episodes_are_reproducible_and_end_at_the_duration_or_a_fault():
    env = LevelingEnv("tilt-5-0", {"duration": 0.5})
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        trace = [obs]
        done = False
        steps = 0
        while not done:
            obs, r, term, trunc, info = env.step(np.full(3, 0.1, dtype=np.float32))
            trace.append(obs)
            steps += 1
            done = term or trunc
        assert trunc and not term and steps == 250, (steps, info)
        runs.append(np.array(trace))
    assert np.array_equal(runs[0], runs[1])
    # pistons pushed hard one way, the payload on slippery plates: a fault ends it
    env = LevelingEnv("tilt-5-0", {"duration": 20.0, "payload.mu": 0.05})
    env.reset(seed=1)
    for _ in range(10000):
        obs, r, term, trunc, info = env.step(np.array([1.0, -1.0, 1.0], dtype=np.float32))
        if term or trunc:
            break
    assert term and "fault" in info and r < -50, (term, trunc, info)
    assert env.metrics()["status"] == "failed"
