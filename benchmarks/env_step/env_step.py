"""The batched environment stepped from Python beside the same loop in C++ (bench_env_step), in
one run: 256 usv_pursuit games on one thread, uniformly random actions drawn by numpy, the
observations written every step. Also the parallel adapter's time per step against the batched
environment of one game. Prints a JSON summary; docs/benchmarks.md quotes it.

    PYTHONPATH=build/python python3 benchmarks/env_step/env_step.py --bench build/bin/bench_env_step
"""

import argparse
import json
import statistics
import subprocess
import time

import numpy as np

import prefmarl

NUM_ENVS = 256
ACTION_SETS = 64  # as bench_env_step: pre-drawn, so the loop times the environment


def cpp_env_steps_per_s(bench):
    out = subprocess.run(
        [bench, "--benchmark_filter=BM_UsvPursuitStep/256/1/", "--benchmark_format=json", "--benchmark_min_time=1"],
        capture_output=True, text=True, check=True,
    ).stdout
    (result,) = [b for b in json.loads(out)["benchmarks"] if b["run_type"] == "iteration"]
    return result["items_per_second"]


def python_env_steps_per_s(seconds, fresh_draws):
    env = prefmarl.make_env("usv_pursuit", num_envs=NUM_ENVS, seed=1, num_threads=1)
    env.reset()
    rng = np.random.default_rng(7)
    shape = (NUM_ENVS, env.num_learning)
    sets = [rng.integers(0, env.num_actions, size=shape, dtype=np.int32) for _ in range(ACTION_SETS)]
    steps, start = 0, time.perf_counter()
    while True:
        for _ in range(100):
            actions = rng.integers(0, env.num_actions, size=shape, dtype=np.int32) if fresh_draws else sets[steps % ACTION_SETS]
            env.step(actions)
            steps += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return steps * NUM_ENVS / elapsed


def step_time_us(step, reset, seconds):
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        if not step():
            reset()
        steps += 1
    return (time.perf_counter() - start) / steps * 1e6


def adapter_overhead_us(seconds):
    adapter = prefmarl.parallel_env("usv_pursuit", seed=1)
    adapter.reset()
    action_space = adapter.action_space("pursuer_0")
    action_space.seed(3)

    def adapter_step():
        adapter.step({agent: action_space.sample() for agent in adapter.agents})
        return bool(adapter.agents)

    env = prefmarl.make_env("usv_pursuit", num_envs=1, seed=1, num_threads=1)
    env.reset()
    rng = np.random.default_rng(3)

    def env_step():
        env.step(rng.integers(0, env.num_actions, size=(1, env.num_learning), dtype=np.int32))
        return True

    adapter_us = step_time_us(adapter_step, adapter.reset, seconds)
    env_us = step_time_us(env_step, env.reset, seconds)
    return adapter_us, env_us


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", default="build/bin/bench_env_step")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()
    cpp, pre_drawn, fresh, ratios = [], [], [], []
    for _ in range(args.runs):  # alternating, so a noisy spell hits both sides
        cpp.append(cpp_env_steps_per_s(args.bench))
        pre_drawn.append(python_env_steps_per_s(args.seconds, fresh_draws=False))
        fresh.append(python_env_steps_per_s(args.seconds, fresh_draws=True))
        ratios.append(pre_drawn[-1] / cpp[-1])
    adapter_us, env_us = adapter_overhead_us(args.seconds)
    print(json.dumps({
        "num_envs": NUM_ENVS,
        "runs": args.runs,
        "cpp_env_steps_per_s": cpp,
        "python_env_steps_per_s_pre_drawn": pre_drawn,
        "python_env_steps_per_s_numpy_draws": fresh,
        "median_cpp": statistics.median(cpp),
        "median_python_pre_drawn": statistics.median(pre_drawn),
        "median_python_numpy_draws": statistics.median(fresh),
        "median_ratio_pre_drawn": statistics.median(ratios),
        "median_ratio_numpy_draws": statistics.median(f / c for f, c in zip(fresh, cpp)),
        "adapter_step_us": adapter_us,
        "env_step_us_one_game": env_us,
        "adapter_overhead_us": adapter_us - env_us,
    }, indent=2))


if __name__ == "__main__":
    main()
