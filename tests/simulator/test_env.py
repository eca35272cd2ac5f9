"""The PettingZoo ParallelEnv wrapper."""

import numpy as np
from pettingzoo.test import parallel_api_test

from simulator.env import RetakesParallelEnv


def test_parallel_api_conformance():
    parallel_api_test(RetakesParallelEnv(), num_cycles=300)


def test_agents_shrink_as_players_die_and_rewards_at_the_end():
    env = RetakesParallelEnv()
    obs, infos = env.reset(seed=2)
    assert env.possible_agents == [f"CT{i}" for i in range(5)] + [f"T{i}" for i in range(5)]
    assert len(env.agents) == 7 and set(obs) == set(env.agents)
    space = env.observation_space("CT0")
    assert all(space.contains(o) for o in obs.values())
    env.sim.set_state(players={"T1": {"alive": False}})
    _, _, terms, _, _ = env.step({a: env.action_space(a).sample() * 0 for a in env.agents})
    assert terms["T1"] and "T1" not in env.agents
    for name in [a for a in env.agents if a.startswith("CT")]:
        env.sim.set_state(players={name: {"alive": False}})
    _, rewards, terms, _, _ = env.step({a: np.zeros(10, np.float32) for a in env.agents})
    assert all(terms.values()) and env.agents == []
    assert {rewards[a] for a in rewards if a.startswith("T")} == {1.0}
