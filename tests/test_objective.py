"""dipe.objective against a direct computation on a tiny two-scale example.

The example uses pure lateral camera motion, for which the warp is a per-pixel horizontal shift
``u_s = u + f_x t_x / D(p)`` (rows stay put), so the direct computation below needs no camera
matrices: 1-D linear interpolation with border clamping, the masks written out from the paper's
equations as the authors' code (HalleyJiang/DiPE, ``trainer.py: compute_losses``) evaluates them
(image box ``|x|, |y| <= 1``; minimum reprojection ``P_s <= min + 1e-7``; σ unbiased), and the
loss of Eq. 10 with the authors' normalisation (each source over the batch, sources summed) or the
``per_sample_pooled`` option.
"""

from __future__ import annotations

import dataclasses

import pytest
import torch
import torch.nn.functional as F

from dipe.config import MethodConfig
from dipe import geometry
from dipe.objective import DiPEObjective, OrdinalObjective, smoothness_loss, warp_sources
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
    inside = (u >= 0) & (u <= w - 1)  # |x| <= 1: between the border pixels' centres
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


def authors_masks(cfg: MethodConfig, P, inside, identity, outlier_enabled=True):
    """The keep mask (B,S,h,w) as the authors' ``compute_losses`` builds it, from errors ``P``,
    the image-box masks and the identity errors (each (B,S,h,w))."""
    with torch.no_grad():
        Pd = P.detach()
        keep = torch.ones_like(Pd)
        if "principled" in cfg.masks:
            keep = keep * inside.float()
        if "min_reprojection" in cfg.masks:
            keep = keep * (Pd <= Pd.min(1, keepdim=True).values + 1e-7).float()
        if "auto" in cfg.masks:
            keep = keep * (Pd < identity).float()
        if "outlier" in cfg.masks and outlier_enabled:
            flat = Pd.reshape(Pd.shape[0], -1)
            mu = flat.mean(1).view(-1, 1, 1, 1)
            sigma = flat.std(1, unbiased=True).view(-1, 1, 1, 1)
            keep = keep * ((Pd > mu - cfg.outlier_lower * sigma)
                           & (Pd < mu + cfg.outlier_upper * sigma)).float()
    return keep


def authors_term(cfg: MethodConfig, P, keep):
    """The photometric term of one scale: the authors' (a loop over sources) or the pooled one."""
    if cfg.photometric_normalisation == "per_sample_pooled":
        if not cfg.masks:
            return P.mean()
        return ((keep * P).sum(dim=(1, 2, 3)) / keep.sum(dim=(1, 2, 3)).clamp(min=1)).mean()
    term = 0.0
    for s in range(P.shape[1]):
        if not cfg.masks:  # the authors' disable_masking: plain means, summed over sources
            term = term + P[:, s].mean()
        else:
            term = term + (keep[:, s] * P[:, s]).sum() / (keep[:, s].sum() + 1e-7)
    return term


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
        keep = authors_masks(cfg, P, torch.cat(inside, 1), torch.cat(identity, 1), outlier_enabled)
        photo = authors_term(cfg, P, keep)
        w_r = cfg.scale_factor ** r if cfg.multiscale == "weighted" else 1.0
        smooth = direct_smoothness(disps[r], target[r])
        total = total + cfg.photometric_weight * w_r * photo + \
            cfg.smoothness_weight * cfg.smoothness_scale_factor ** r * smooth
    return total / cfg.num_scales


@pytest.mark.parametrize("normalisation", ["per_source", "per_sample_pooled"])
@pytest.mark.parametrize("scheme", ["standard", "weighted", "full_resolution"])
@pytest.mark.parametrize("mask_set", [[], ALL_MASKS, ["principled", "auto", "min_reprojection"]])
def test_objective_equals_direct_computation(scheme, mask_set, normalisation):
    cfg = method(multiscale=scheme, masks=mask_set, photometric_normalisation=normalisation)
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


def test_per_source_normalisation_sums_the_sources_batch_wide_masked_means():
    """The authors' normalisation: with no mask the term is the SUM over the two sources of each
    source's mean (twice the mean over both); with minimum reprojection alone it is, per source,
    the sum of its kept errors over the whole batch divided by its kept count (+1e-7), summed."""
    target, sources, disps, transforms, K = make_inputs(2)
    plain = DiPEObjective(method(masks=[]))(target, sources, disps, transforms, K)
    P = plain.errors
    assert plain.terms["photometric/0"].item() == pytest.approx(2 * P.mean().item(), rel=1e-6)
    minrep = DiPEObjective(method(masks=["min_reprojection"]))(target, sources, disps, transforms, K)
    P = minrep.errors
    wins0 = P[:, 0] <= P[:, 1] + 1e-7  # two sources: source 0 is kept where it is the minimum
    wins1 = P[:, 1] <= P[:, 0] + 1e-7
    expected = P[:, 0][wins0].sum() / wins0.sum() + P[:, 1][wins1].sum() / wins1.sum()
    assert minrep.terms["photometric/0"].item() == pytest.approx(expected.item(), rel=1e-6)


def test_per_sample_pooled_normalisation_is_one_masked_mean_over_all_sources():
    """The option: no masks -> the mean over both sources' pixels; minimum reprojection alone ->
    the mean of the per-pixel minimum (ties have measure zero here)."""
    target, sources, disps, transforms, K = make_inputs(2)
    pooled = dict(photometric_normalisation="per_sample_pooled")
    plain = DiPEObjective(method(masks=[], **pooled))(target, sources, disps, transforms, K)
    assert plain.terms["photometric/0"].item() == pytest.approx(plain.errors.mean().item(), rel=1e-6)
    minrep = DiPEObjective(method(masks=["min_reprojection"], **pooled))(
        target, sources, disps, transforms, K)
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


def test_weighted_scheme_with_f_one_is_the_standard_scheme():
    """w_r = 1^r = 1: DiPE at f = 1.0 is "DiPE w/o Wt. m.s." (baseline2_outlier), which is why the
    f-sweep's f = 1.0 row reads that variant instead of training the same objective twice."""
    target, sources, disps, transforms, K = make_inputs(4)
    weighted = DiPEObjective(method(multiscale="weighted", scale_factor=1.0))(target, sources, disps, transforms, K)
    standard = DiPEObjective(method(multiscale="standard", scale_factor=0.25))(target, sources, disps, transforms, K)
    assert weighted.loss.item() == pytest.approx(standard.loss.item(), rel=1e-6)
    for g, e in zip(torch.autograd.grad(weighted.loss, disps), torch.autograd.grad(standard.loss, disps)):
        assert torch.allclose(g, e, rtol=1e-5, atol=1e-8)


def test_all_masked_sample_gives_finite_loss_and_no_photometric_gradient():
    """Sample 0 moves so far that every pixel leaves the source image (principled mask empty): it
    sends no photometric gradient; the authors' batch-wide count makes the term sample 1's own
    term (the pooled option: sample 1's term / B)."""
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
    assert out.terms["photometric/0"].item() == pytest.approx(single.terms["photometric/0"].item())
    pooled = method(masks=["principled"], smoothness_weight=0.0,
                    photometric_normalisation="per_sample_pooled")
    out = DiPEObjective(pooled)(target, sources, disps, transforms, K)
    single = DiPEObjective(pooled)([t[1:] for t in target], {1: [s[1:] for s in sources[1]]},
                                   [d[1:] for d in disps], {1: transforms[1][1:]}, K[1:])
    assert out.terms["photometric/0"].item() == pytest.approx(single.terms["photometric/0"].item() / 2)
    # everything masked in every sample: photometric 0, loss = smoothness only
    tx = {1: torch.tensor([1e4, 1e4])}
    target, sources, disps, transforms, K = make_inputs(4, tx=tx)
    out = DiPEObjective(method(masks=["principled"]))(target, sources, disps, transforms, K)
    assert out.terms["photometric"].item() == 0.0 and out.mask_fraction["final"].item() == 0.0
    assert out.loss.item() == pytest.approx(out.terms["smoothness"].item())


def test_identity_automask_is_monodepth2s_mean_of_the_per_pixel_minimum():
    """Monodepth2's loss: the mean of the per-pixel minimum over the noisy identity errors and the
    reprojection errors; the noise is the generator's first draw (scale 0 comes first)."""
    target, sources, disps, transforms, K = make_inputs(5)
    cfg = method(masks=["identity_automask", "min_reprojection"], multiscale="full_resolution")
    out = DiPEObjective(cfg, generator=torch.Generator().manual_seed(0))(
        target, sources, disps, transforms, K)
    identity = torch.cat([photometric_error(sources[s][0], target[0]) for s in (-1, 1)], 1)
    identity = identity + 1e-5 * torch.randn(identity.shape, generator=torch.Generator().manual_seed(0))
    joined = torch.cat([identity, out.errors], 1)
    monodepth2 = joined.min(1).values.mean()
    assert out.terms["photometric/0"].item() == pytest.approx(monodepth2.item(), rel=1e-6)
    wins = (out.errors.min(1).values < identity.min(1).values).float().mean()
    assert out.mask_fraction["identity_automask"].item() > 0
    assert out.mask_fraction["final"].item() == pytest.approx(wins.item() / 2, abs=1e-6)


ROWS = {  # the rows of Table III the test below covers, as params.yaml defines them
    "baseline1": dict(multiscale="standard", masks=[]),
    "baseline2": dict(multiscale="standard", masks=["principled", "auto", "min_reprojection"]),
    "dipe": dict(multiscale="weighted", masks=ALL_MASKS),
    "baseline2_fullres": dict(multiscale="full_resolution",
                              masks=["principled", "auto", "min_reprojection"]),
    "baseline2_fullres_outlier": dict(multiscale="full_resolution", masks=ALL_MASKS),
}


@pytest.mark.parametrize("row", sorted(ROWS))
def test_loss_is_the_authors_formula_on_the_objectives_own_error_maps(row):
    """The objective's loss equals the authors' ``compute_losses`` written out here (a loop over
    sources: mask = box * (P <= min + 1e-7) * (P < identity) * outlier(unbiased σ); per source
    Σ M P / (Σ M + 1e-7) over the batch, summed over sources, times f^r; plain means without
    masks; smoothness / 2^r; everything / num_scales), evaluated on the error maps and sampling
    grids of the objective's own warp (``warp_sources``) at every scale."""
    cfg = method(num_scales=2, **ROWS[row])
    target, sources, disps, transforms, K = make_inputs(8)
    out = DiPEObjective(cfg)(target, sources, disps, transforms, K)
    stacked_T = torch.stack([transforms[-1], transforms[1]], 1)
    total = 0.0
    for r in range(cfg.num_scales):
        level = 0 if cfg.multiscale == "full_resolution" else r
        disp = disps[r] if level == r else F.interpolate(disps[r], size=(H, W), mode="bilinear",
                                                         align_corners=False)
        h, w = target[level].shape[-2:]
        K_level = geometry.intrinsics_for_scale(K, H, W, h, w)
        srcs = torch.stack([sources[-1][level], sources[1][level]], 1)
        warped = warp_sources(target[level], srcs, disp, stacked_T, K_level, cfg.min_depth,
                              cfg.max_depth, cfg.alpha)
        P = warped.errors
        inside = (warped.grid.abs() <= 1 + 1e-5).all(-1)
        identity = torch.cat([photometric_error(sources[s][level], target[level]) for s in (-1, 1)], 1)
        keep = authors_masks(cfg, P, inside, identity)
        rate = cfg.scale_factor if cfg.multiscale == "weighted" else 1.0
        loss = 0.0
        for s in range(2):
            if not cfg.masks:
                loss = loss + P[:, s].mean() * rate ** level
            else:
                loss = loss + (keep[:, s] * P[:, s]).sum() / (keep[:, s].sum() + 1e-7) * rate ** level
        loss = loss + cfg.smoothness_weight * direct_smoothness(disps[r], target[r]) / 2 ** r
        total = total + loss
    total = total / cfg.num_scales
    assert out.loss.item() == pytest.approx(total.item(), rel=1e-6)
    assert torch.equal(out.errors, warp_sources(
        target[0], torch.stack([sources[-1][0], sources[1][0]], 1),
        disps[0], stacked_T, K, cfg.min_depth, cfg.max_depth, cfg.alpha).errors.detach())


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
