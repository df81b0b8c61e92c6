"""dipe.objective against a direct computation on a tiny two-scale example.

The example uses pure lateral camera motion, for which the warp is a per-pixel horizontal shift
``u_s = u + f_x t_x / D(p)`` (rows stay put), so the direct computation below needs no camera
matrices: 1-D linear interpolation with border clamping, the masks written out from the paper's
equations, and the loss of Eq. 10 with the documented normalisation.
"""

from __future__ import annotations

import dataclasses

import pytest
import torch
import torch.nn.functional as F

from dipe.config import MethodConfig
from dipe.objective import DiPEObjective, OrdinalObjective, smoothness_loss
from dipe.photometric import photometric_error

B, H, W = 2, 8, 16
FX, FY, CX, CY = 12.0, 11.0, 7.3, 3.9
TX = {-1: 0.3, 1: -0.25}
ALL_MASKS = ["principled", "auto", "min_reprojection", "outlier"]


def method(**overrides) -> MethodConfig:
    base = dict(num_scales=2, smoothness_weight=0.05, scale_factor=0.25, masks=list(ALL_MASKS))
    base.update(overrides)
    return MethodConfig(**base)


def make_inputs(seed: int = 0, tx: dict | None = None):
    gen = torch.Generator().manual_seed(seed)
    tx = TX if tx is None else tx
    def pyramid(img):
        return [img, F.avg_pool2d(img, 2)]
    target = pyramid(torch.rand(B, 3, H, W, generator=gen))
    sources = {s: pyramid(torch.rand(B, 3, H, W, generator=gen)) for s in tx}
    disps = [(0.05 + 0.25 * torch.rand(B, 1, H >> r, W >> r, generator=gen)).requires_grad_()
             for r in range(2)]
    K = torch.eye(4).repeat(B, 1, 1)
    K[:, 0, 0], K[:, 1, 1], K[:, 0, 2], K[:, 1, 2] = FX, FY, CX, CY
    transforms = {}
    for s, t in tx.items():
        T = torch.eye(4).repeat(B, 1, 1)
        T[:, 0, 3] = torch.as_tensor(t)
        transforms[s] = T
    return target, sources, disps, transforms, K


def shift_warp(source: torch.Tensor, shift: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Sample each row of ``source`` (B,3,h,w) at ``u + shift`` (B,1,h,w), linear, clamped."""
    w = source.shape[-1]
    u = torch.arange(w, dtype=source.dtype).view(1, 1, 1, w) + shift
    inside = (u >= -0.5) & (u <= w - 0.5)  # the image box: half a pixel beyond the centres
    u = u.clamp(0, w - 1)
    u0 = u.floor().clamp(max=w - 2)
    frac = u - u0
    idx0 = u0.long().expand_as(source)
    left = source.gather(-1, idx0)
    right = source.gather(-1, idx0 + 1)
    return (1 - frac) * left + frac * right, inside


def direct_smoothness(disp, image):
    d = disp / disp.mean(dim=(2, 3), keepdim=True)
    ix = (image[..., 1:] - image[..., :-1]).abs().mean(1, keepdim=True)
    iy = (image[..., 1:, :] - image[..., :-1, :]).abs().mean(1, keepdim=True)
    return ((d[..., 1:] - d[..., :-1]).abs() * torch.exp(-ix)).mean() + \
        ((d[..., 1:, :] - d[..., :-1, :]).abs() * torch.exp(-iy)).mean()


def direct_loss(cfg: MethodConfig, target, sources, disps, tx, outlier_enabled=True):
    total = 0.0
    for r in range(cfg.num_scales):
        if cfg.multiscale == "full_resolution":
            level, disp = 0, F.interpolate(disps[r], size=(H, W), mode="bilinear", align_corners=False)
        else:
            level, disp = r, disps[r]
        tgt = target[level]
        w = tgt.shape[-1]
        depth = 1.0 / (1 / cfg.max_depth + (1 / cfg.min_depth - 1 / cfg.max_depth) * disp)
        fx = FX * w / W
        errors, inside, identity = [], [], []
        for s in tx:
            warped, box = shift_warp(sources[s][level], fx * tx[s] / depth)
            errors.append(photometric_error(warped, tgt))
            inside.append(box)
            identity.append(photometric_error(sources[s][level], tgt))
        P = torch.cat(errors, 1)
        with torch.no_grad():  # the masks, from the equations
            Pd = P.detach()
            keep = torch.ones_like(Pd, dtype=torch.bool)
            if "principled" in cfg.masks:
                keep &= torch.cat(inside, 1)
            if "auto" in cfg.masks:
                keep &= Pd < torch.cat(identity, 1)
            if "min_reprojection" in cfg.masks:
                keep &= Pd <= Pd.min(1, keepdim=True).values
            if "outlier" in cfg.masks and outlier_enabled:
                mu = Pd.mean(dim=(1, 2, 3), keepdim=True)
                sigma = ((Pd - mu) ** 2).mean(dim=(1, 2, 3), keepdim=True).sqrt()
                keep &= (Pd > mu - cfg.outlier_lower * sigma) & (Pd < mu + cfg.outlier_upper * sigma)
        kf = keep.float()
        photo = ((kf * P).sum(dim=(1, 2, 3)) / kf.sum(dim=(1, 2, 3)).clamp(min=1)).mean()
        w_r = cfg.scale_factor ** r if cfg.multiscale == "weighted" else 1.0
        smooth = direct_smoothness(disps[r], target[r])
        total = total + cfg.photometric_weight * w_r * photo + \
            cfg.smoothness_weight * cfg.smoothness_scale_factor ** r * smooth
    return total / cfg.num_scales


@pytest.mark.parametrize("scheme", ["standard", "weighted", "full_resolution"])
@pytest.mark.parametrize("mask_set", [[], ALL_MASKS, ["principled", "auto", "min_reprojection"]])
def test_objective_equals_direct_computation(scheme, mask_set):
    cfg = method(multiscale=scheme, masks=mask_set)
    target, sources, disps, transforms, K = make_inputs()
    out = DiPEObjective(cfg)(target, sources, disps, transforms, K)
    expected = direct_loss(cfg, target, sources, disps, TX)
    assert out.loss.item() == pytest.approx(expected.item(), rel=1e-5, abs=1e-6)
    # the same gradient: in particular none flows through a mask
    grad = torch.autograd.grad(out.loss, disps)
    grad_expected = torch.autograd.grad(expected, disps)
    for g, e in zip(grad, grad_expected):
        assert torch.allclose(g, e, rtol=1e-4, atol=1e-7)
    assert out.errors.shape == (B, 2, H, W) and not out.errors.requires_grad
    assert out.source_ids == [-1, 1]
    assert set(out.mask_fraction) == set(mask_set) | {"final"}
    if mask_set:
        assert 0 < out.mask_fraction["final"] < 1


def test_outlier_warm_up_switch_leaves_the_outlier_mask_out():
    cfg = method(multiscale="weighted")
    target, sources, disps, transforms, K = make_inputs(1)
    off = DiPEObjective(cfg)(target, sources, disps, transforms, K, outlier_enabled=False)
    expected = direct_loss(cfg, target, sources, disps, TX, outlier_enabled=False)
    assert off.loss.item() == pytest.approx(expected.item(), rel=1e-5)
    on = DiPEObjective(cfg)(target, sources, disps, transforms, K)
    assert on.mask_fraction["final"] < off.mask_fraction["final"]
    assert off.mask_fraction["outlier"] == on.mask_fraction["outlier"]  # still reported
    assert torch.allclose(on.bounds, torch.stack([on.mu - on.sigma, on.mu + 0.5 * on.sigma], 1))


def test_per_source_normalisation_is_one_masked_mean_over_all_sources():
    """No masks: the photometric term is the mean over both sources' pixels (not their sum); with
    minimum reprojection alone it is the mean of the per-pixel minimum."""
    target, sources, disps, transforms, K = make_inputs(2)
    plain = DiPEObjective(method(masks=[]))(target, sources, disps, transforms, K)
    assert plain.terms["photometric/0"].item() == pytest.approx(plain.errors.mean().item(), rel=1e-6)
    minrep = DiPEObjective(method(masks=["min_reprojection"]))(target, sources, disps, transforms, K)
    per_pixel_min = minrep.errors.min(1).values.mean()
    assert minrep.terms["photometric/0"].item() == pytest.approx(per_pixel_min.item(), rel=1e-6)


def test_weighted_scheme_weights_scales_by_f_to_the_r():
    target, sources, disps, transforms, K = make_inputs(3)
    cfg = method(multiscale="weighted", scale_factor=0.3, masks=[])
    out = DiPEObjective(cfg)(target, sources, disps, transforms, K)
    photo = (out.terms["photometric/0"] + 0.3 * out.terms["photometric/1"]) / 2
    smooth = (0.05 * out.terms["smoothness/0"] + 0.05 * 0.5 * out.terms["smoothness/1"]) / 2
    assert out.terms["photometric"].item() == pytest.approx(photo.item(), rel=1e-6)
    assert out.terms["smoothness"].item() == pytest.approx(smooth.item(), rel=1e-6)
    assert out.loss.item() == pytest.approx((photo + smooth).item(), rel=1e-6)
    standard = DiPEObjective(dataclasses.replace(cfg, multiscale="standard"))(
        target, sources, disps, transforms, K)
    assert standard.terms["photometric/1"].item() == pytest.approx(out.terms["photometric/1"].item())


def test_all_masked_sample_gives_finite_loss_and_no_photometric_gradient():
    """Sample 0 moves so far that every pixel leaves the source image (principled mask empty);
    its photometric term is 0 by definition and the batch term is sample 1's term / B."""
    tx = {1: torch.tensor([1e4, 0.2])}
    target, sources, disps, transforms, K = make_inputs(4, tx=tx)
    cfg = method(masks=["principled"], smoothness_weight=0.0)
    out = DiPEObjective(cfg)(target, sources, disps, transforms, K)
    assert torch.isfinite(out.loss)
    grads = torch.autograd.grad(out.loss, disps)
    assert all(torch.isfinite(g).all() for g in grads)
    assert all(g[0].abs().max() == 0 for g in grads)  # the all-masked sample gets no gradient
    assert all(g[1].abs().max() > 0 for g in grads)
    single = DiPEObjective(cfg)([t[1:] for t in target], {1: [s[1:] for s in sources[1]]},
                                [d[1:] for d in disps], {1: transforms[1][1:]}, K[1:])
    assert out.terms["photometric/0"].item() == pytest.approx(single.terms["photometric/0"].item() / 2)
    # everything masked in every sample: photometric 0, loss = smoothness only
    tx = {1: torch.tensor([1e4, 1e4])}
    target, sources, disps, transforms, K = make_inputs(4, tx=tx)
    out = DiPEObjective(method(masks=["principled"]))(target, sources, disps, transforms, K)
    assert out.terms["photometric"].item() == 0.0 and out.mask_fraction["final"].item() == 0.0
    assert out.loss.item() == pytest.approx(out.terms["smoothness"].item())


def test_identity_automask_is_monodepth2s_mean_of_the_per_pixel_minimum():
    target, sources, disps, transforms, K = make_inputs(5)
    cfg = method(masks=["identity_automask", "min_reprojection"], multiscale="full_resolution")
    out = DiPEObjective(cfg, generator=torch.Generator().manual_seed(0))(
        target, sources, disps, transforms, K)
    identity = torch.cat([photometric_error(sources[s][0], target[0]) for s in (-1, 1)], 1)
    joined = torch.cat([identity, out.errors], 1)
    monodepth2 = joined.min(1).values.mean()
    assert out.terms["photometric/0"].item() == pytest.approx(monodepth2.item(), abs=1e-4)
    wins = (out.errors.min(1).values < identity.min(1).values).float().mean()
    assert out.mask_fraction["identity_automask"].item() > 0
    assert out.mask_fraction["final"].item() == pytest.approx(wins.item() / 2, abs=0.01)


def test_stereo_source_uses_the_same_warping():
    target, sources, disps, transforms, K = make_inputs(6)
    cfg = method(masks=["principled", "min_reprojection"])
    mono = DiPEObjective(cfg)(target, {1: sources[1]}, disps, {1: transforms[1]}, K)
    stereo = DiPEObjective(cfg)(target, {"s": sources[1]}, disps, {"s": transforms[1]}, K)
    assert stereo.loss.item() == pytest.approx(mono.loss.item())
    assert stereo.source_ids == ["s"]


def test_smoothness_hand_case():
    disp = torch.tensor([[[[1.0, 2.0], [3.0, 4.0]]]])
    flat = torch.zeros(1, 3, 2, 2)
    # d* = d / 2.5: |dx| = 0.4 everywhere, |dy| = 0.8 everywhere, flat image -> weights 1
    assert smoothness_loss(disp, flat).item() == pytest.approx(1.2)
    edge = torch.zeros(1, 3, 2, 2)
    edge[..., 1] = 1.0  # a vertical edge: the x term is damped by e^-1
    assert smoothness_loss(disp, edge).item() == pytest.approx(0.4 * torch.exp(torch.tensor(-1.0)).item() + 0.8)


def test_objective_rejects_inconsistent_inputs():
    target, sources, disps, transforms, K = make_inputs(7)
    obj = DiPEObjective(method())
    with pytest.raises(ValueError, match="no transform"):
        obj(target, sources, disps, {-1: transforms[-1]}, K)
    with pytest.raises(ValueError, match="disparity maps"):
        obj(target, sources, disps[:1], transforms, K)
    with pytest.raises(ValueError, match="does not match"):
        obj(target, sources, [disps[1], disps[1]], transforms, K)


def test_ordinal_objective_hand_case():
    """K = 3 thresholds (2, 4, 8) on [1, 16]; a pixel at 5 m has label 2: loss
    -log P0 - log P1 - log(1 - P2). A pixel without ground truth does not count."""
    cfg = method(supervision="depth", ordinal_bins=3, min_depth=1.0, max_depth=16.0, masks=[])
    logits = torch.zeros(1, 2, 3, 1, 2)
    logits[0, 1, :, 0, 0] = torch.tensor([2.0, 0.5, -1.0])  # "deeper" logits, "not deeper" = 0
    logits.requires_grad_()
    target = torch.tensor([[[[5.0, 0.0]]]])
    out = OrdinalObjective(cfg)({"logits": logits}, target)
    p = torch.sigmoid(torch.tensor([2.0, 0.5, -1.0]))
    expected = -(torch.log(p[0]) + torch.log(p[1]) + torch.log(1 - p[2]))
    assert out.loss.item() == pytest.approx(expected.item(), rel=1e-6)
    assert out.mask_fraction["valid"].item() == 0.5
    out.loss.backward()
    assert logits.grad[..., 0, 1].abs().max() == 0  # the pixel without ground truth
    empty = OrdinalObjective(cfg)({"logits": logits}, torch.zeros(1, 1, 1, 2))
    assert empty.loss.item() == 0.0
    with pytest.raises(ValueError, match="ordinal_bins"):
        OrdinalObjective(dataclasses.replace(cfg, ordinal_bins=4))({"logits": logits}, target)
