#!/usr/bin/python3
"""Writes torch_recurrent.json: inputs, weights and PyTorch's outputs of nn.GRU and nn.LSTM.

Made once with Debian's python3-torch (`/usr/bin/python3 make_torch_fixture.py` in this folder);
the C++ test (tests/nn/torch_fixture_test.cpp) reads the JSON and needs no torch. Sequences are
time-major (steps, batch, features), as nn.GRU/nn.LSTM take them with batch_first=False; every
array is stored flattened in row-major order with its shape.
"""
import json

import torch

STEPS, BATCH, INPUT, HIDDEN = 5, 3, 4, 6


def array(t):
    return {"shape": list(t.shape), "data": [float(v) for v in t.detach().reshape(-1).tolist()]}


def cell_case(module, with_cell):
    x = torch.randn(STEPS, BATCH, INPUT)
    h0 = torch.randn(1, BATCH, HIDDEN)
    case = {
        "x": array(x.reshape(STEPS * BATCH, INPUT)),
        "h0": array(h0[0]),
        "weight_ih": array(module.weight_ih_l0),
        "weight_hh": array(module.weight_hh_l0),
        "bias_ih": array(module.bias_ih_l0.reshape(1, -1)),
        "bias_hh": array(module.bias_hh_l0.reshape(1, -1)),
    }
    if with_cell:
        c0 = torch.randn(1, BATCH, HIDDEN)
        out, (hn, cn) = module(x, (h0, c0))
        case["c0"] = array(c0[0])
        case["c_final"] = array(cn[0])
    else:
        out, hn = module(x, h0)
    case["h"] = array(out.reshape(STEPS * BATCH, HIDDEN))
    # Gradient of sum(h * probe) with respect to the input weights, to check the backward pass.
    probe = torch.linspace(-1.0, 1.0, STEPS * BATCH * HIDDEN).reshape(STEPS, BATCH, HIDDEN)
    (out * probe).sum().backward()
    case["probe"] = array(probe.reshape(STEPS * BATCH, HIDDEN))
    case["grad_weight_ih"] = array(module.weight_ih_l0.grad)
    case["grad_weight_hh"] = array(module.weight_hh_l0.grad)
    return case


def main():
    torch.manual_seed(20240611)
    fixture = {
        "torch_version": torch.__version__,
        "steps": STEPS,
        "batch": BATCH,
        "gru": cell_case(torch.nn.GRU(INPUT, HIDDEN), False),
        "lstm": cell_case(torch.nn.LSTM(INPUT, HIDDEN), True),
    }
    with open("torch_recurrent.json", "w") as f:
        json.dump(fixture, f, indent=None, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
