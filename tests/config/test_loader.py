from pathlib import Path

import pytest
import yaml

from panovln_cli.config import list_presets, load_config
from panovln_cli.config.schema import SECTIONS, PanovlnConfig
from panovln_cli.errors import ConfigError


def test_defaults_are_paper_values():
    cfg = load_config(None).config
    p = cfg.policy
    assert p.horizon == 18 and p.current_erp_size == (960, 480) and p.history_erp_size == (448, 224)
    assert p.pole_crop_deg == 20.0 and p.history_max_frames == 10 and p.history_window == 100
    assert p.geometry.alpha == 0.2 and p.geometry.input_size == (1036, 518) and p.geometry.fusion_hidden == 4096
    assert p.backbone == "qwen3_5" and p.model_id == "Qwen/Qwen3.5-4B"
    assert cfg.cge.budget == 1.2 and cfg.cge.min_execution == 4
    t = cfg.train
    assert t.vision_lr == 2e-6 and t.language_lr == 2e-5 and t.merger_lr == 2e-5 and t.projector_lr == 2e-5
    assert t.effective_batch == 128 and t.per_device_batch * t.grad_accum * t.expected_world_size == 128
    assert t.warmup_ratio == 0.03 and t.weight_decay == 0.01 and t.max_grad_norm == 10.0
    assert t.precision == "bf16" and t.seed == 42 and t.epochs == 1 and t.gradient_checkpointing
    assert t.schedule == "cosine" and t.fused
    assert cfg.data.stride == 6
    assert cfg.eval.success_distance_m == 3.0 and cfg.eval.max_steps == 500
    s = cfg.sim
    assert s.forward_step_m == 0.25 and s.turn_angle_deg == 15.0 and s.agent_radius_m == 0.1
    assert s.agent_height_m == 1.5 and s.camera_height_m == 1.25


def test_config_is_frozen():
    cfg = load_config(None).config
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        cfg.cge.budget = 2.0  # type: ignore[misc]


def test_set_overrides_parse_yaml_scalars():
    cfg = load_config(None, ["cge.budget=1.5", "cge.strategy=fixed", "policy.checkpoint=null",
                             "train.dagger_beta=[0.9, 0.5]"]).config
    assert cfg.cge.budget == 1.5 and cfg.cge.strategy == "fixed" and cfg.policy.checkpoint is None
    assert cfg.train.dagger_beta == [0.9, 0.5]


def test_unknown_section_names_allowed_sections():
    with pytest.raises(ConfigError) as e:
        load_config(None, ["nosuch.key=1"])
    msg = str(e.value)
    assert "nosuch" in msg
    for s in SECTIONS:
        assert s in msg
    assert "--set nosuch.key=1" in msg


def test_two_bad_fields_both_reported_with_file(tmp_path: Path):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump({"extends": "base/default", "cge": {"budget": "lots", "strategy": "sometimes"},
                                 "sim": {"bogus": 1}}))
    with pytest.raises(ConfigError) as e:
        load_config(str(f))
    msg = str(e.value)
    assert "3 invalid" in msg
    assert "cge.budget" in msg and "cge.strategy" in msg and "sim.bogus" in msg
    assert "'cge', 'fixed' or 'random'" in msg or "cge" in msg.split("cge.strategy")[1]
    assert str(f) in msg
    assert "allowed:" in msg and "backend" in msg  # allowed keys of sim


def test_extends_chain_and_origin(tmp_path: Path):
    (tmp_path / "parent.yaml").write_text("extends: base/cpu\ncge:\n  budget: 2.0\n")
    (tmp_path / "child.yaml").write_text("extends: parent.yaml\ncge:\n  min_execution: 2\n")
    loaded = load_config(str(tmp_path / "child.yaml"))
    assert loaded.config.cge.budget == 2.0 and loaded.config.cge.min_execution == 2
    assert loaded.config.policy.tiny  # from base/cpu
    assert len(loaded.chain) == 4  # default <- cpu <- parent <- child


def test_extends_must_be_single_parent(tmp_path: Path):
    f = tmp_path / "two.yaml"
    f.write_text("extends: [base/cpu, base/default]\n")
    with pytest.raises(ConfigError, match="exactly one parent"):
        load_config(str(f))


def test_circular_extends(tmp_path: Path):
    (tmp_path / "a.yaml").write_text("extends: b.yaml\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\n")
    with pytest.raises(ConfigError, match="circular"):
        load_config(str(tmp_path / "a.yaml"))


def test_unknown_preset_lists_presets():
    with pytest.raises(ConfigError) as e:
        load_config("no/such/preset")
    assert "presets list" in str(e.value)


def test_bad_set_syntax():
    with pytest.raises(ConfigError, match="dotted.key=value"):
        load_config(None, ["justakey"])


def test_every_shipped_preset_loads_and_validates():
    presets = list_presets()
    assert any(p.name == "base/default" for p in presets)
    for p in presets:
        cfg = load_config(p.name).config
        assert isinstance(cfg, PanovlnConfig)
        assert p.description, f"preset {p.name} needs a one-line description"


# ---- a config's name is derived from its file (issue 17)
@pytest.mark.parametrize("ref", ["smoke/eval-ablation", "eval-ablation", "base/cpu", "tables/main/r2r-panovln",
                                 "tables/cge-ablation/base"])
def test_preset_name_is_its_path_under_configs(ref):
    from panovln_cli.config.loader import presets_root, resolve_preset_path

    want = resolve_preset_path(ref).relative_to(presets_root()).with_suffix("").as_posix()
    assert load_config(ref).config.name == want and "/" in want
    assert load_config(str(presets_root() / f"{want}.yaml")).config.name == want  # the same file by path


def test_user_file_name_is_its_stem_or_its_own_name_key(tmp_path: Path):
    f = tmp_path / "my-experiment.yaml"
    f.write_text("extends: base/cpu\ncge:\n  budget: 1.5\n")
    assert load_config(str(f)).config.name == "my-experiment"  # not the parent's base/cpu
    assert load_config(str(f), ["name=explicit"]).config.name == "explicit"  # --set name=... wins
    g = tmp_path / "config.resolved.yaml"  # a run's resolved config records its preset's name
    g.write_text("extends: base/cpu\nname: smoke/eval-base\n")
    assert load_config(str(g)).config.name == "smoke/eval-base"
    assert load_config(None).config.name == "custom"


def test_no_shipped_preset_has_a_name_key():
    for p in list_presets():
        assert "name" not in (yaml.safe_load(p.path.read_text()) or {}), f"{p.name}: drop 'name:' (derived from the path)"
        assert load_config(p.name).config.name == p.name
