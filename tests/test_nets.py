"""dipe.nets: torchvision parameter names, weight loading, shapes, pose conventions, and the
authors' (Monodepth2-layout) checkpoints."""

from __future__ import annotations

import dataclasses

import pytest
import torch
import torch.nn as nn

from dipe import geometry
from dipe.config import MethodConfig
from dipe.nets import (DepthNet, OrdinalDepthNet, PoseNet, ResnetEncoder, build_models,
                       load_authors_checkpoint, predict_poses, save_authors_checkpoint)

H, W = 64, 96


def torchvision_resnet18_shapes() -> dict[str, tuple[int, ...]]:
    """The state-dict layout of torchvision's ``resnet18()``, written out from its architecture."""
    shapes: dict[str, tuple[int, ...]] = {"conv1.weight": (64, 3, 7, 7)}

    def bn(name: str, channels: int) -> None:
        for leaf in ("weight", "bias", "running_mean", "running_var"):
            shapes[f"{name}.{leaf}"] = (channels,)
        shapes[f"{name}.num_batches_tracked"] = ()

    bn("bn1", 64)
    inplanes = 64
    for layer, planes in enumerate((64, 128, 256, 512), start=1):
        for block in range(2):
            prefix = f"layer{layer}.{block}"
            cin = inplanes if block == 0 else planes
            shapes[f"{prefix}.conv1.weight"] = (planes, cin, 3, 3)
            bn(f"{prefix}.bn1", planes)
            shapes[f"{prefix}.conv2.weight"] = (planes, planes, 3, 3)
            bn(f"{prefix}.bn2", planes)
            if block == 0 and layer > 1:
                shapes[f"{prefix}.downsample.0.weight"] = (planes, cin, 1, 1)
                bn(f"{prefix}.downsample.1", planes)
        inplanes = planes
    shapes["fc.weight"] = (1000, 512)
    shapes["fc.bias"] = (1000,)
    return shapes


def random_state(shapes: dict[str, tuple[int, ...]], seed: int = 0) -> dict[str, torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    state = {}
    for key, shape in shapes.items():
        if key.endswith("num_batches_tracked"):
            state[key] = torch.tensor(7)
        elif key.endswith("running_var"):
            state[key] = torch.rand(shape, generator=gen) + 0.5
        else:
            state[key] = torch.randn(shape, generator=gen) * 0.05
    return state


# The authors' layout of a ResNet-18 depth decoder and pair-mode pose decoder, written out from
# their networks/depth_decoder.py and pose_decoder.py (PoseDecoder(num_ch_enc, num_poses=1, 1) in
# their evaluate_kitti.py for pairs): (key prefix, weight shape).
AUTHORS_DEPTH_LAYOUT = {
    "decoder.0.conv.conv": (256, 512, 3, 3),   # upconv(4,0): encoder 512 -> 256
    "decoder.1.conv.conv": (256, 512, 3, 3),   # upconv(4,1): 256 + skip 256
    "decoder.2.conv.conv": (128, 256, 3, 3),
    "decoder.3.conv.conv": (128, 256, 3, 3),   # 128 + skip 128
    "decoder.4.conv.conv": (64, 128, 3, 3),
    "decoder.5.conv.conv": (64, 128, 3, 3),    # 64 + skip 64
    "decoder.6.conv.conv": (32, 64, 3, 3),
    "decoder.7.conv.conv": (32, 96, 3, 3),     # 32 + skip 64 (the first conv's feature)
    "decoder.8.conv.conv": (16, 32, 3, 3),
    "decoder.9.conv.conv": (16, 16, 3, 3),     # no skip at full resolution
    "decoder.10.conv": (1, 16, 3, 3),          # dispconv(0)
    "decoder.11.conv": (1, 32, 3, 3),
    "decoder.12.conv": (1, 64, 3, 3),
    "decoder.13.conv": (1, 128, 3, 3),         # dispconv(3)
}
AUTHORS_POSE_LAYOUT = {
    "net.0": (256, 512, 1, 1),   # squeeze
    "net.1": (256, 256, 3, 3),
    "net.2": (256, 256, 3, 3),
    "net.3": (6, 256, 1, 1),     # 6 x 1 pose in pair mode (the DiPE authors' decoder)
}
MONODEPTH2_PAIR_OUTPUT = (12, 256, 1, 1)  # Monodepth2's own pair decoder: 6 x 2, the first used


def layout_state(layout: dict[str, tuple[int, ...]], seed: int) -> dict[str, torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    state = {}
    for prefix, shape in layout.items():
        state[f"{prefix}.weight"] = torch.randn(shape, generator=gen) * 0.05
        state[f"{prefix}.bias"] = torch.randn(shape[0], generator=gen) * 0.05
    return state


# ------------------------------------------------------------------------------------------
# encoder: torchvision names and weights
# ------------------------------------------------------------------------------------------
def test_encoder_parameter_names_are_torchvisions_and_counts_match():
    shapes = torchvision_resnet18_shapes()
    encoder = ResnetEncoder(18)
    own = {k: tuple(v.shape) for k, v in encoder.state_dict().items()}
    assert own == {k: v for k, v in shapes.items() if not k.startswith("fc.")}
    # torchvision's published parameter counts, less the 1000-way classifier
    assert sum(p.numel() for p in encoder.parameters()) == 11_689_512 - (512 * 1000 + 1000)
    r50 = ResnetEncoder(50)
    assert sum(p.numel() for p in r50.parameters()) == 25_557_032 - (2048 * 1000 + 1000)
    assert tuple(r50.state_dict()["layer1.0.conv3.weight"].shape) == (256, 64, 1, 1)
    assert r50.num_ch_enc == [64, 256, 512, 1024, 2048]


def test_torchvision_state_dict_file_loads_into_both_encoders(tmp_path):
    state = random_state(torchvision_resnet18_shapes())
    path = tmp_path / "resnet18.pth"
    torch.save(state, path)
    models = build_models(MethodConfig(), weights=str(path))
    depth_state = models.depth.encoder.state_dict()
    for key, value in state.items():
        if not key.startswith("fc."):
            assert torch.equal(depth_state[key], value), key
    pose_state = models.pose.encoder.state_dict()
    conv1 = state["conv1.weight"]
    assert torch.allclose(pose_state["conv1.weight"], torch.cat([conv1, conv1], 1) / 2)
    assert torch.equal(pose_state["layer4.1.conv2.weight"], state["layer4.1.conv2.weight"])
    # the names are identical, so plain load_state_dict accepts the file less its classifier
    ResnetEncoder(18).load_state_dict({k: v for k, v in state.items() if not k.startswith("fc.")})


def test_bad_weights_are_reported_with_the_file_and_key(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothere.pth"):
        build_models(MethodConfig(), weights=str(tmp_path / "nothere.pth"))
    state = random_state(torchvision_resnet18_shapes())
    state["layer9.weight"] = state.pop("layer1.0.conv1.weight")
    path = tmp_path / "renamed.pth"
    torch.save(state, path)
    with pytest.raises(ValueError, match=r"renamed\.pth.*layer1\.0\.conv1\.weight"):
        build_models(MethodConfig(), weights=str(path))


def test_imagenet_weights_come_through_torch_hub_with_hash_check(monkeypatch):
    calls = []
    state = random_state(torchvision_resnet18_shapes())

    def fake(url, **kwargs):
        calls.append((url, kwargs))
        return state

    monkeypatch.setattr(torch.hub, "load_state_dict_from_url", fake)
    monkeypatch.setattr(torch.hub, "get_dir", lambda: "/nonexistent-hub-dir")
    models = build_models(MethodConfig(), weights="imagenet")
    assert calls and all(url == "https://download.pytorch.org/models/resnet18-f37072fd.pth"
                         for url, _ in calls)
    assert all(kw["check_hash"] is True and kw["weights_only"] is True for _, kw in calls)
    assert torch.equal(models.depth.encoder.conv1.weight, state["conv1.weight"])
    calls.clear()
    build_models(MethodConfig(), weights="scratch")
    assert not calls


# ------------------------------------------------------------------------------------------
# depth and pose networks
# ------------------------------------------------------------------------------------------
def test_depth_network_gives_four_sigmoid_scales_and_depth_in_range():
    torch.manual_seed(0)
    models = build_models(MethodConfig())
    image = torch.rand(2, 3, H, W)
    disps = models.depth(image)
    assert [tuple(d.shape) for d in disps] == [(2, 1, H >> r, W >> r) for r in range(4)]
    assert all((d > 0).all() and (d < 1).all() for d in disps)
    depth = models.depth.predict_depth(image)
    assert depth.shape == (2, 1, H, W)
    assert depth.min() >= 0.1 - 1e-6 and depth.max() <= 100.0 + 1e-3
    assert torch.allclose(depth, geometry.disp_to_depth(disps[0], 0.1, 100.0)[1])


def test_pose_decoder_outputs_axisangle_then_translation_scaled_by_001():
    models = build_models(MethodConfig())
    with torch.no_grad():
        models.pose.decoder.out.weight.zero_()
        models.pose.decoder.out.bias.copy_(torch.arange(6.0))
    axisangle, translation = models.pose(torch.rand(1, 6, H, W))
    assert axisangle.shape == translation.shape == (1, 1, 3)
    assert torch.allclose(axisangle, torch.tensor([[[0.0, 0.01, 0.02]]]))
    assert torch.allclose(translation, torch.tensor([[[0.03, 0.04, 0.05]]]))


class StubPoseNet(nn.Module):
    """Records its inputs; predicts a fixed motion per call."""

    def __init__(self, num_input_images: int, num_outputs: int):
        super().__init__()
        self.num_input_images = num_input_images
        self.num_outputs = num_outputs
        self.inputs = []

    def forward(self, x):
        self.inputs.append(x)
        k = len(self.inputs)
        axisangle = torch.tensor([0.01 * k, -0.02, 0.03]).expand(x.shape[0], self.num_outputs, 3)
        offsets = torch.arange(self.num_outputs, dtype=torch.float32).view(1, -1, 1)
        translation = torch.tensor([0.1 * k, 0.2, -0.3]).view(1, 1, 3) + offsets
        return axisangle, translation.expand(x.shape[0], -1, -1)


def test_predict_poses_feeds_pairs_in_temporal_order_and_inverts_past_frames():
    frames = {f: torch.full((2, 3, 4, 4), float(f)) for f in (0, -1, 1)}
    stub = StubPoseNet(2, 1)
    poses = predict_poses(stub, frames, [0, -1, 1], "pairs")
    first, second = stub.inputs  # frame -1 first (frame_ids order), then +1
    assert torch.equal(first[:, :3], frames[-1]) and torch.equal(first[:, 3:], frames[0])
    assert torch.equal(second[:, :3], frames[0]) and torch.equal(second[:, 3:], frames[1])
    raw_past = geometry.pose_to_matrix(torch.tensor([0.01, -0.02, 0.03]), torch.tensor([0.1, 0.2, -0.3]))
    raw_future = geometry.pose_to_matrix(torch.tensor([0.02, -0.02, 0.03]), torch.tensor([0.2, 0.2, -0.3]))
    assert torch.allclose(poses[-1], torch.linalg.inv(raw_past).expand(2, 4, 4), atol=1e-6)
    assert torch.allclose(poses[1], raw_future.expand(2, 4, 4), atol=1e-6)


def test_predict_poses_all_stacks_frames_in_temporal_order():
    frames = {f: torch.full((1, 3, 4, 4), float(f)) for f in (0, -2, -1, 1, 2)}
    stub = StubPoseNet(5, 4)
    poses = predict_poses(stub, frames, [0, -2, -1, 1, 2], "all")
    (x,) = stub.inputs
    assert [x[0, 3 * i, 0, 0].item() for i in range(5)] == [-2.0, -1.0, 0.0, 1.0, 2.0]
    for k, s in enumerate((-2, -1, 1, 2)):  # output k belongs to the k-th source in time
        expected = geometry.pose_to_matrix(torch.tensor([0.01, -0.02, 0.03]),
                                           torch.tensor([0.1 + k, 0.2 + k, -0.3 + k]))
        assert torch.allclose(poses[s][0], expected, atol=1e-6)
    with pytest.raises(ValueError, match="5-frame"):
        predict_poses(StubPoseNet(2, 1), frames, [0, -2, -1, 1, 2], "all")


def test_decoder_stages_load_into_every_depth_decoder_and_leave_heads_and_pose_alone(tmp_path):
    """A segmentation decoder's levels (19 raw scores at scale 0) start the disparity decoder of
    four sigmoid heads and the ordinal decoder: their levels become equal to the file's, their heads
    and the pose network keep what the seed gave them."""
    from dipe.nets import DepthDecoder

    torch.manual_seed(3)
    source = DepthDecoder(ResnetEncoder(18).num_ch_enc, scales=(0,), out_channels=19, sigmoid=False)
    stages = source.stages_state_dict()
    assert stages and all(k.startswith("stages.") for k in stages)
    assert not any(k.startswith("heads.") for k in stages)
    path = tmp_path / "decoder.pt"
    torch.save(stages, path)
    for method in (MethodConfig(), MethodConfig(supervision="depth", frames=[0], masks=[], ordinal_bins=8)):
        torch.manual_seed(0)
        fresh = build_models(method)
        torch.manual_seed(0)
        started = build_models(method, decoder_weights=str(path))
        state, fresh_state = started.depth.decoder.state_dict(), fresh.depth.decoder.state_dict()
        for key, value in state.items():
            if key.startswith("stages."):
                assert torch.equal(value, stages[key]) and not torch.equal(value, fresh_state[key]), key
            else:
                assert torch.equal(value, fresh_state[key]), key  # the heads: the seed's
        assert torch.equal(started.depth.encoder.conv1.weight, fresh.depth.encoder.conv1.weight)
        if method.supervision == "mono":
            for key, value in started.pose.state_dict().items():
                assert torch.equal(value, fresh.pose.state_dict()[key]), key


def test_bad_decoder_weights_are_reported_with_the_file_and_key(tmp_path):
    from dipe.nets import DepthDecoder

    with pytest.raises(FileNotFoundError, match="nothere.pt"):
        build_models(MethodConfig(), decoder_weights=str(tmp_path / "nothere.pt"))
    # levels of a decoder over ResNet-50's channels do not fit ResNet-18's
    wide = DepthDecoder(ResnetEncoder(50).num_ch_enc, scales=(0,)).stages_state_dict()
    torch.save(wide, tmp_path / "wide.pt")
    with pytest.raises(ValueError, match=r"wide\.pt: key .stages\.\d\.\w+\.conv\.weight. has shape"):
        build_models(MethodConfig(), decoder_weights=str(tmp_path / "wide.pt"))
    whole = DepthDecoder(ResnetEncoder(18).num_ch_enc).state_dict()  # heads included
    torch.save(whole, tmp_path / "whole.pt")
    with pytest.raises(ValueError, match=r"whole\.pt.*unexpected keys \['heads\.0"):
        build_models(MethodConfig(), decoder_weights=str(tmp_path / "whole.pt"))


def test_build_models_per_supervision_and_pose_input():
    stereo = build_models(MethodConfig(supervision="stereo", frames=[0]))
    assert isinstance(stereo.depth, DepthNet) and stereo.pose is None
    five = build_models(MethodConfig(pose_input="all", frames=[0, -2, -1, 1, 2], num_scales=2))
    assert five.pose.encoder.conv1.weight.shape[1] == 15 and five.pose.decoder.num_outputs == 4
    assert len(five.depth(torch.rand(1, 3, H, W))) == 2
    dorn = build_models(MethodConfig(supervision="depth", frames=[0], masks=[], ordinal_bins=8))
    assert isinstance(dorn.depth, OrdinalDepthNet) and dorn.pose is None
    out = dorn.depth(torch.rand(2, 3, H, W))
    assert out["logits"].shape == (2, 2, 8, H, W)
    depth = dorn.depth.predict_depth(torch.rand(2, 3, H, W))
    assert depth.shape == (2, 1, H, W) and depth.min() >= 0.1 and depth.max() <= 100.0


def test_ordinal_decoding_follows_the_classifiers():
    dorn = build_models(MethodConfig(supervision="depth", frames=[0], masks=[], ordinal_bins=3,
                                     min_depth=1.0, max_depth=16.0)).depth
    head = dorn.decoder.heads[0].conv
    with torch.no_grad():  # logits: "not deeper" 0; "deeper" +5, +5, -5 -> label 2 -> (4 + 8)/2
        head.weight.zero_()
        head.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 5.0, 5.0, -5.0]))
    assert torch.allclose(dorn.predict_depth(torch.rand(1, 3, H, W)), torch.full((1, 1, H, W), 6.0))


# ------------------------------------------------------------------------------------------
# the authors' checkpoint layout
# ------------------------------------------------------------------------------------------
def test_authors_checkpoint_written_in_the_documented_layout_loads_with_identical_outputs(tmp_path):
    torch.manual_seed(1)
    models = build_models(MethodConfig())
    for net in (models.depth, models.pose):
        for module in net.modules():  # non-trivial BN statistics
            if isinstance(module, nn.BatchNorm2d):
                module.running_mean.uniform_(-0.1, 0.1)
                module.running_var.uniform_(0.5, 1.5)
    save_authors_checkpoint(models, tmp_path, height=H, width=W)
    depth_file = torch.load(tmp_path / "depth.pth", weights_only=True)
    assert {k: tuple(v.shape) for k, v in depth_file.items() if k.endswith("weight")} == {
        f"{k}.weight": v for k, v in AUTHORS_DEPTH_LAYOUT.items()}
    pose_file = torch.load(tmp_path / "pose.pth", weights_only=True)
    assert {k: tuple(v.shape) for k, v in pose_file.items() if k.endswith("weight")} == {
        f"{k}.weight": v for k, v in AUTHORS_POSE_LAYOUT.items()}
    encoder_file = torch.load(tmp_path / "encoder.pth", weights_only=True)
    assert encoder_file["height"] == H and encoder_file["width"] == W
    assert "encoder.layer4.1.bn2.running_var" in encoder_file

    loaded = load_authors_checkpoint(tmp_path)
    assert (loaded.height, loaded.width) == (H, W)
    image = torch.rand(2, 3, H, W)
    pair = torch.rand(2, 6, H, W)
    for net in (models.depth, models.pose, loaded.depth, loaded.pose):
        net.eval()
    with torch.no_grad():
        for a, b in zip(models.depth(image), loaded.depth(image)):
            assert torch.equal(a, b)
        for a, b in zip(models.pose(pair), loaded.pose(pair)):
            assert torch.equal(a, b)


def test_foreign_authors_checkpoint_maps_each_module_to_its_place(tmp_path):
    encoder = {f"encoder.{k}": v for k, v in random_state(torchvision_resnet18_shapes(), 3).items()}
    encoder.update(height=192, width=640, use_stereo=False)  # plus the unused encoder.fc.*
    depth = layout_state(AUTHORS_DEPTH_LAYOUT, 4)
    depth["decoder.10.conv.weight"].zero_()
    depth["decoder.10.conv.bias"].fill_(3.0)   # scale 0 -> sigmoid(3) everywhere
    depth["decoder.13.conv.weight"].zero_()
    depth["decoder.13.conv.bias"].fill_(-2.0)  # scale 3 -> sigmoid(-2)
    pose_encoder = {f"encoder.{k}": v for k, v in random_state(torchvision_resnet18_shapes(), 5).items()}
    pose_encoder["encoder.conv1.weight"] = torch.randn(64, 6, 7, 7)
    pose = layout_state({**AUTHORS_POSE_LAYOUT, "net.3": MONODEPTH2_PAIR_OUTPUT}, 6)
    pose["net.3.weight"].zero_()
    pose["net.3.bias"].copy_(torch.arange(12.0))  # Monodepth2's layout: the first six are the pair's
    for name, state in [("encoder.pth", encoder), ("depth.pth", depth),
                        ("pose_encoder.pth", pose_encoder), ("pose.pth", pose)]:
        torch.save(state, tmp_path / name)
    loaded = load_authors_checkpoint(tmp_path)
    assert (loaded.height, loaded.width) == (192, 640)
    assert torch.equal(loaded.depth.encoder.layer2[0].downsample[0].weight,
                       encoder["encoder.layer2.0.downsample.0.weight"])
    loaded.depth.eval()
    loaded.pose.eval()
    with torch.no_grad():
        disps = loaded.depth(torch.rand(1, 3, H, W))
        axisangle, translation = loaded.pose(torch.rand(1, 6, H, W))
    assert torch.allclose(disps[0], torch.sigmoid(torch.tensor(3.0)).expand_as(disps[0]))
    assert torch.allclose(disps[3], torch.sigmoid(torch.tensor(-2.0)).expand_as(disps[3]))
    assert torch.allclose(axisangle, 0.01 * torch.tensor([[[0.0, 1.0, 2.0]]]))
    assert torch.allclose(translation, 0.01 * torch.tensor([[[3.0, 4.0, 5.0]]]))
    # a missing decoder key is named
    del depth["decoder.7.conv.conv.bias"]
    torch.save(depth, tmp_path / "depth.pth")
    with pytest.raises(ValueError, match=r"depth\.pth.*decoder\.7\.conv\.conv\.bias"):
        load_authors_checkpoint(tmp_path)
