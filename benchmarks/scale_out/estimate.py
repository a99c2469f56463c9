#!/usr/bin/env python3
"""Simulated scale-out of data-parallel IPPO (docs/scale-out.md) from measured figures.

An iteration of K ranks takes the compute of the whole batch divided by K (each rank its share
of the games and of every minibatch; optimistic: it ignores that small per-rank minibatches run
the cores less efficiently) plus its allreduces over the network, modelled as reduce-scatter +
allgather (recursive halving/doubling): 2 log2(K) latencies + 2 (K-1)/K of the bytes through
each rank's link. Usage:

  estimate.py COMPUTE_S ENV_STEPS BYTES GRADIENT_ALLREDUCES SMALL_ALLREDUCES [GBIT_S LATENCY_US]

COMPUTE_S: seconds of compute of one iteration of the whole batch on one core; ENV_STEPS: env
steps per iteration; BYTES: bytes of one gradient allreduce; GRADIENT_ALLREDUCES: per iteration
(epochs x minibatches); SMALL_ALLREDUCES: the few-number ones per iteration (advantage moments,
statistics, checksum); GBIT_S: the network (default 10); LATENCY_US: one message (default 25).
"""
import math
import sys


def iteration_seconds(k, compute, nbytes, big, small, gbit, latency):
    if k == 1:
        return compute, 0.0
    hops = 2 * math.log2(k) * latency
    transfer = 2 * (k - 1) / k * nbytes / (gbit * 1e9 / 8)
    comm = big * (hops + transfer) + small * hops
    return compute / k, comm


def main(argv):
    if len(argv) not in (6, 8):
        sys.exit(__doc__)
    compute, steps, nbytes, big, small = float(argv[1]), float(argv[2]), float(argv[3]), int(argv[4]), int(argv[5])
    gbit = float(argv[6]) if len(argv) == 8 else 10.0
    latency = float(argv[7]) * 1e-6 if len(argv) == 8 else 25e-6
    print("| ranks | compute s/iter | allreduce s/iter | env steps/s | speed-up | efficiency |")
    print("|---|---|---|---|---|---|")
    one = steps / compute
    for k in (1, 2, 8, 32, 128):
        c, a = iteration_seconds(k, compute, nbytes, big, small, gbit, latency)
        rate = steps / (c + a)
        print(f"| {k} | {c:.3f} | {a:.3f} | {rate:,.0f} | {rate / one:.1f} | {100 * rate / one / k:.0f} % |")


if __name__ == "__main__":
    main(sys.argv)
