#!/usr/bin/env python3
"""A random-policy rollout through each of the three gymnasium environments of evtraction_rs.

    python examples/gym/random_policy.py [--steps N] [--seed S]

Prints, per environment id, the number of steps taken, episodes ended (terminated / truncated)
and the mean reward. A random switching policy drives the currents up quickly, so over-current
termination is expected; the point is that the door is open and the API is gymnasium's.
"""

import argparse

import gymnasium as gym
import numpy as np

import evtraction_rs.envs  # noqa: F401  (registers the ids)

IDS = ("evtraction/IPMSM-DTC-v0", "evtraction/IPMSM-Duty-v0", "evtraction/EV-SharedInverter-v0")


def rollout(env_id: str, steps: int, seed: int) -> dict:
    env = gym.make(env_id)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rewards, terminated, truncated = [], 0, 0
    for _ in range(steps):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        rewards.append(r)
        if term or trunc:
            terminated += term
            truncated += trunc
            obs, _ = env.reset()
    env.close()
    return {
        "id": env_id,
        "steps": steps,
        "terminated": terminated,
        "truncated": truncated,
        "mean_reward": float(np.mean(rewards)),
    }


def main(argv=None) -> list:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    out = [rollout(i, a.steps, a.seed) for i in IDS]
    for r in out:
        print(
            f"{r['id']:<34} {r['steps']:>7} steps  terminated {r['terminated']:>4}  "
            f"truncated {r['truncated']:>3}  mean reward {r['mean_reward']:+.4f}"
        )
    return out


if __name__ == "__main__":
    main()
