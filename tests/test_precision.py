"""The networks' arithmetic (dipe.train.precision): fp32 untouched, bf16 autocast with float32
outputs and float32 gradients, channels-last the same function, checkpoints contiguous."""

from __future__ import annotations

import torch

from dipe.config import load_config
from dipe.train.precision import NetworkPrecision, precision_notice, to_float32
from dipe.train.state import make_checkpoint
from dipe.train.tasks import build_training_module


def _flat(out):
    """The tensors of a network's output (a tensor, a list or a dict of them), in order."""
    if isinstance(out, torch.Tensor):
        return [out]
    values = out.values() if isinstance(out, dict) else out
    return [t for v in values for t in _flat(v)]


def _depth_net():
    cfg = load_config("dipe", "smoke")
    torch.manual_seed(0)
    return build_training_module(cfg.method, weights="scratch").depth


def test_fp32_is_the_network_itself():
    net = _depth_net()
    x = torch.rand(1, 3, 64, 96)
    plain = NetworkPrecision()
    assert plain.plain and plain.wrap(net) is net
    out = plain.run(net, x)
    ref = net(x)
    assert all(torch.equal(a, b) for a, b in zip(_flat(out), _flat(ref), strict=True))


def test_bf16_outputs_and_gradients_are_float32_and_close():
    net = _depth_net()
    x = torch.rand(1, 3, 64, 96)
    ref = net(x)
    out = NetworkPrecision("bf16").run(net, x)
    for a, b in zip(_flat(out), _flat(ref), strict=True):
        assert a.dtype == torch.float32
        # disparity sigmoids in (0, 1): bfloat16's 8-bit mantissa keeps them within a few per cent
        assert (a - b).abs().max() < 0.05
    sum(v.mean() for v in _flat(out)).backward()
    grads = [p.grad for p in net.parameters() if p.grad is not None]
    assert grads and all(g.dtype == torch.float32 for g in grads)
    assert all(p.dtype == torch.float32 for p in net.parameters())


def test_channels_last_computes_the_same_depth_and_checkpoints_contiguous():
    cfg = load_config("dipe", "smoke")
    torch.manual_seed(0)
    plain = build_training_module(cfg.method, weights="scratch")
    torch.manual_seed(0)
    nhwc = build_training_module(cfg.method, weights="scratch",
                                 precision=NetworkPrecision("fp32", channels_last=True))
    conv = next(p for p in nhwc.depth.parameters() if p.dim() == 4)
    assert conv.is_contiguous(memory_format=torch.channels_last) and not conv.is_contiguous()
    x = torch.rand(2, 3, 64, 96)
    a, b = plain.depth(x), nhwc.precision.run(nhwc.depth, x)
    assert all(torch.allclose(u, v, atol=1e-5) for u, v in zip(_flat(a), _flat(b), strict=True))
    opt = torch.optim.Adam(nhwc.depth.parameters())
    ck = make_checkpoint(epoch=0, step=0, nets={"depth": nhwc.depth}, optimizer=opt, scheduler={},
                         cfg=cfg, val={}, best={}, world_size=1)
    assert all(v.is_contiguous() for v in ck["depth"].values())


def test_to_float32_walks_nested_outputs():
    nested = {"a": [torch.ones(2, dtype=torch.bfloat16), (torch.zeros(1, dtype=torch.float16),)],
              "b": torch.arange(3)}
    out = to_float32(nested)
    assert out["a"][0].dtype == torch.float32 and out["a"][1][0].dtype == torch.float32
    assert out["b"].dtype == torch.int64 and isinstance(out["a"][1], tuple)


def test_a_bf16_run_without_native_bf16_says_so():
    assert precision_notice(NetworkPrecision("fp32"), torch.device("cpu")) is None
    # this suite's processes run with the kernels pinned to AVX2 (tests/conftest.py): emulated
    line = precision_notice(NetworkPrecision("bf16"), torch.device("cpu"))
    assert line is not None and "slower than fp32" in line
