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


def test_the_vector_env_steps_each_world_as_its_single_env_would():
    from levelsim.gym import LevelingVectorEnv

    over = {"duration": 0.3}
    venv = LevelingVectorEnv(3, "tilt-5-0", over)
    assert venv.observation_space.shape == (3, 8) and venv.action_space.shape == (3, 3)
    obs, info = venv.reset(seed=11)
    singles = [LevelingEnv("tilt-5-0", over) for _ in range(3)]
    want = [e.reset(seed=11 + i)[0] for i, e in enumerate(singles)]
    assert np.array_equal(obs, np.stack(want))
    rng = np.random.default_rng(3)
    steps = 0
    while True:
        a = rng.uniform(-0.3, 0.3, (3, 3)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(a)
        for i, e in enumerate(singles):
            o, r, t, u, _ = e.step(a[i])
            # world by world bit for bit: observations, rewards, episode ends
            assert np.array_equal(obs[i], o) and rew[i] == r and term[i] == t and trunc[i] == u, \
                (steps, i)
        steps += 1
        if trunc.all():
            break
    assert steps == 150 and not term.any()
    # the next step starts every world again (NEXT_STEP autoreset): its reset observation,
    # reward 0, the seeds moved on by num_envs
    obs, rew, term, trunc, info = venv.step(np.zeros((3, 3), np.float32))
    again = [LevelingEnv("tilt-5-0", over).reset(seed=11 + 3 + i)[0] for i in range(3)]
    assert np.array_equal(obs, np.stack(again)) and not rew.any() and not (term | trunc).any()
    assert venv.metrics(0)["steps"] == 0
    # a numpy integer seed is an int; a list gives each world its own
    o1, _ = venv.reset(seed=np.int64(11))
    o2, _ = venv.reset(seed=[11, 12, 13])
    assert np.array_equal(o1, np.stack(want)) and np.array_equal(o2, o1)
    with pytest.raises(ValueError, match="2 seeds for 3 worlds"):
        venv.reset(seed=[1, 2])
    venv.close()


def test_the_vector_env_refuses_what_does_not_fit():
    from levelsim.gym import LevelingVectorEnv

    with pytest.raises(ValueError, match="1 to 1024"):
        LevelingVectorEnv(0)
    venv = LevelingVectorEnv(2, "tilt-5-0", {"duration": 0.1})
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="force lists for 2 worlds"):
        venv._worlds.step([[0.0, 0.0, 0.0]])
