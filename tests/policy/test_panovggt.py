"""PanoVGGT aggregator: official names/sizes, structure, and loading the official checkpoint layout."""

from __future__ import annotations

import math

import pytest
import torch

from panovln_cli.errors import DataError
from panovln_cli.policy import panovggt as pv
from panovln_cli.policy.panovggt import Aggregator, PanoVGGTConfig, load_panovggt, spherical_features


class Opaque:  # a non-tensor object inside a checkpoint (needs unpickling)
    def __init__(self, v=1):
        self.v = v


@pytest.fixture(scope="module")
def tiny():
    torch.manual_seed(0)
    m = Aggregator(PanoVGGTConfig.tiny()).eval()
    with torch.no_grad():  # make layer scales / alpha_pos non-trivial so every path matters
        for n, p in m.named_parameters():
            if n.endswith("gamma") or n == "alpha_pos":
                p.copy_(torch.randn_like(p) * 0.5)
            if "register" in n or n.endswith("cls_token"):
                p.copy_(torch.randn_like(p))
    return m


def official_layout(model: Aggregator, nest: str = "model_state_dict") -> dict:
    sd = {f"module.aggregator.{k}": v.clone() for k, v in model.state_dict().items()}
    sd["module.point_decoder.blocks.0.attn.qkv.weight"] = torch.zeros(6, 2)
    sd["module.camera_head.fc.bias"] = torch.zeros(3)
    sd["module.pos_adapters.point.net.0.weight"] = torch.zeros(4, 4)
    return {nest: sd, "epoch": 7, "optimizer": {"lr": torch.tensor(1e-4)}}


def test_full_size_names_and_counts_on_meta():
    cfg = PanoVGGTConfig()
    assert cfg.image_size == (518, 1036) and cfg.grid_size == (37, 74) and cfg.feature_dim == 2048
    with torch.device("meta"):
        m = Aggregator(cfg)
    sd = m.state_dict()
    shapes = {k: tuple(v.shape) for k, v in sd.items()}
    assert shapes["register_token"] == (1, 1, 5, 1024)
    assert shapes["alpha_pos"] == ()
    assert shapes["patch_embed.pos_embed"] == (1, 1370, 1024)  # DINOv2 ViT-L/14 at 518: 37×37 + cls
    assert shapes["patch_embed.register_tokens"] == (1, 4, 1024)
    assert shapes["patch_embed.patch_embed.proj.weight"] == (1024, 3, 14, 14)
    assert shapes["pano_pos_mlp.0.weight"] == (1024, 4) and shapes["pano_pos_mlp.2.weight"] == (1024, 1024)
    assert shapes["decoder.35.attn.qkv.weight"] == (3072, 1024)
    assert shapes["decoder.35.attn.q_norm.weight"] == (64,)
    assert shapes["decoder.35.mlp.fc1.weight"] == (4096, 1024)
    assert "decoder.36.norm1.weight" not in sd and "patch_embed.blocks.23.ls2.gamma" in sd
    assert not any(k.startswith(("camera_token", "frame_blocks", "global_blocks")) for k in sd)
    assert "patch_embed.mask_token" not in sd  # deleted by the official code
    assert len(sd) == 997  # 7 ViT + 24·14 DINOv2-block + 36·18 RoPE-block + 4 MLP + alpha + registers
    n = sum(p.numel() for p in m.parameters())
    assert n == 758_978_561  # DINOv2 ViT-L 304,371,712 + 36 RoPE blocks 453,547,008 + pos MLP/registers


def test_spherical_features_formula():
    f = spherical_features(4, 8)
    assert f.shape == (32, 4)
    theta = (0.5 / 4 - 0.5) * math.pi  # first row: negative (official convention)
    phi = (0.5 / 8 - 0.5) * 2 * math.pi
    assert torch.allclose(f[0], torch.tensor([math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)]))
    assert torch.allclose(f[9, :2], f[8, :2]) and not torch.allclose(f[8, :2], f[0, :2])  # row-major


def test_output_is_concat_of_last_two_blocks(tiny):
    seen = []
    hooks = [b.register_forward_hook(lambda m, i, o: seen.append(o)) for b in tiny.decoder]
    x = torch.rand(2, 1, 3, 126, 252)
    with torch.no_grad():
        out = tiny(x)
    for h in hooks:
        h.remove()
    assert out.shape == (2, 1, 5 + 9 * 18, 64)
    assert torch.equal(out[0, 0, :, :32], seen[0][0]) and torch.equal(out[0, 0, :, 32:], seen[1][0])
    grid = tiny.feature_grid(x[:, 0])
    assert grid.shape == (2, 64, 9, 18)
    # grid cell (r, c) is patch token r*18 + c after the 5 registers
    assert torch.equal(grid[1, :, 2, 7], out[1, 0, 5 + 2 * 18 + 7])


def test_frame_and_global_attention(tiny):
    torch.manual_seed(1)
    a, b, c = (torch.rand(3, 126, 252) for _ in range(3))
    with torch.no_grad():
        pair = tiny(torch.stack([a, b])[None])  # S = 2: global blocks mix the two frames
        pair2 = tiny(torch.stack([a, c])[None])
        batch = tiny(torch.stack([a, b])[:, None])  # B = 2, S = 1: independent panoramas
        single = tiny(a[None, None])
    assert not torch.allclose(pair[0, 0], pair2[0, 0])
    assert torch.allclose(batch[0, 0], single[0, 0], atol=1e-5)
    assert not torch.allclose(pair[0, 0], single[0, 0])


def test_spherical_position_is_added(tiny):
    x = torch.rand(1, 1, 3, 126, 252)
    with torch.no_grad():
        ref = tiny(x)
        old = tiny.alpha_pos.clone()
        tiny.alpha_pos.zero_()
        off = tiny(x)
        tiny.alpha_pos.copy_(old)
    assert not torch.allclose(ref, off)


@pytest.mark.parametrize("nest", ["model_state_dict", "model", "state_dict"])
def test_official_checkpoint_layout_loads_identically(tiny, tmp_path, nest):
    path = tmp_path / "model.pt"
    torch.save(official_layout(tiny, nest), path)
    loaded, report = load_panovggt(str(path), PanoVGGTConfig.tiny())
    assert report.loaded == len(tiny.state_dict())
    assert {k.split(".")[0] for k in report.unused} == {"point_decoder", "camera_head", "pos_adapters"}
    assert "camera_head" in report.summary()
    x = torch.rand(2, 1, 3, 126, 252)
    with torch.no_grad():
        assert torch.equal(loaded.eval()(x), tiny(x))
    # a directory holding model.pt works too
    again, _ = load_panovggt(str(tmp_path), PanoVGGTConfig.tiny())
    assert torch.equal(again.state_dict()["alpha_pos"], tiny.state_dict()["alpha_pos"])


def test_safetensors_and_bare_state_dict(tiny, tmp_path):
    from safetensors.torch import save_file

    p = tmp_path / "agg.safetensors"
    save_file({k: v.contiguous() for k, v in tiny.state_dict().items()}, str(p))
    loaded, report = load_panovggt(str(p), PanoVGGTConfig.tiny())
    assert report.unused == [] and torch.equal(loaded.register_token, tiny.register_token)


def test_missing_keys_and_wrong_size_are_data_errors(tiny, tmp_path):
    ck = official_layout(tiny)
    drop = [k for k in ck["model_state_dict"] if ".decoder.1." in k][:3]
    for k in drop:
        del ck["model_state_dict"][k]
    torch.save(ck, tmp_path / "broken.pt")
    with pytest.raises(DataError) as e:
        load_panovggt(str(tmp_path / "broken.pt"), PanoVGGTConfig.tiny())
    assert "decoder.1." in str(e.value) and "broken.pt" in str(e.value)
    torch.save(official_layout(tiny), tmp_path / "tiny.pt")
    with pytest.raises(DataError, match="shapes do not match"):
        load_panovggt(str(tmp_path / "tiny.pt"), PanoVGGTConfig.tiny(pos_mlp_hidden=24))
    with pytest.raises(DataError):
        load_panovggt(str(tmp_path / "missing.pt"), PanoVGGTConfig.tiny())
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(DataError, match="cannot read"):
        load_panovggt(str(tmp_path / "junk.pt"), PanoVGGTConfig.tiny())


def test_pickled_objects_are_read_inertly_without_opt_in(tiny, tmp_path):
    ck = official_layout(tiny)
    ck["extra"] = Opaque(3)
    torch.save(ck, tmp_path / "pickled.pt")
    loaded, _ = load_panovggt(str(tmp_path / "pickled.pt"), PanoVGGTConfig.tiny())  # issue 16 item 11
    assert torch.equal(loaded.alpha_pos, tiny.alpha_pos)
    loaded, _ = load_panovggt(str(tmp_path / "pickled.pt"), PanoVGGTConfig.tiny(), allow_pickle=True)
    assert torch.equal(loaded.alpha_pos, tiny.alpha_pos)


def test_hub_id_is_fetched_lazily(tiny, tmp_path, monkeypatch):
    import huggingface_hub

    torch.save(official_layout(tiny), tmp_path / "model.pt")
    calls = []

    def fake_download(repo_id, filename):
        calls.append((repo_id, filename))
        return str(tmp_path / "model.pt")

    monkeypatch.setattr(huggingface_hub, "hf_hub_download", fake_download)
    load_panovggt(pv.PANOVGGT_HUB_ID, PanoVGGTConfig.tiny())
    load_panovggt("YijingGuo/PanoVGGT:model_lowres.pt", PanoVGGTConfig.tiny())
    assert calls == [("YijingGuo/PanoVGGT", "model.pt"), ("YijingGuo/PanoVGGT", "model_lowres.pt")]


def test_load_casts_to_the_requested_dtype(tiny, tmp_path):
    torch.save(official_layout(tiny), tmp_path / "model.pt")
    m, _ = load_panovggt(str(tmp_path / "model.pt"), PanoVGGTConfig.tiny(), dtype=torch.bfloat16)
    assert {p.dtype for p in m.parameters()} == {torch.bfloat16}
    assert torch.equal(m.register_token, tiny.register_token.to(torch.bfloat16))
    with torch.no_grad():
        out = m(torch.rand(1, 1, 3, 126, 252))
    assert out.dtype == torch.bfloat16 and torch.isfinite(out.float()).all()


def test_legacy_torch_save_format_loads(tiny, tmp_path):
    torch.save(official_layout(tiny), tmp_path / "old.pt", _use_new_zipfile_serialization=False)
    m, _ = load_panovggt(str(tmp_path / "old.pt"), PanoVGGTConfig.tiny())
    assert torch.equal(m.alpha_pos, tiny.alpha_pos)
