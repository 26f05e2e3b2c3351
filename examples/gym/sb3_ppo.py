#!/usr/bin/env python3
"""Training sketch (not run in CI): PPO from stable-baselines3 on ``evtraction/IPMSM-DTC-v0``.

    pip install stable-baselines3
    python examples/gym/sb3_ppo.py [--timesteps 200000]

Environments pickle, so ``SubprocVecEnv`` works as well as ``DummyVecEnv``. The reward is the
default weighted torque/flux tracking error; a useful policy needs far more steps than the default.
"""

import argparse

import gymnasium as gym

import evtraction_rs.envs  # noqa: F401


def main(argv=None) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=200_000)
    ap.add_argument("--n-envs", type=int, default=4)
    a = ap.parse_args(argv)
    venv = make_vec_env(lambda: gym.make("evtraction/IPMSM-DTC-v0"), n_envs=a.n_envs)
    model = PPO("MlpPolicy", venv, verbose=1)
    model.learn(total_timesteps=a.timesteps)
    model.save("ppo_ipmsm_dtc")


if __name__ == "__main__":
    main()
