"""``train.data`` entries 'SOURCE@N': N episodes of a source, seeded and nested across N."""

from __future__ import annotations

import pytest

from panovln_cli.errors import ConfigError, DataError
from panovln_cli.training.samples import split_source_limit, subset_episodes


def test_split_source_limit():
    assert split_source_limit("r2r:train") == ("r2r:train", None)
    assert split_source_limit("data/scalevln/episodes/train@25000") == ("data/scalevln/episodes/train", 25000)
    assert split_source_limit("data/x@y/train") == ("data/x@y/train", None)  # '@' in a path is not a limit
    with pytest.raises(ConfigError):
        split_source_limit("rxr:train@0")


def test_subset_is_seeded_nested_and_in_file_order():
    eps = list(range(100))
    a = subset_episodes(eps, 10, 42, "s@10")
    b = subset_episodes(eps, 30, 42, "s@30")
    assert len(a) == 10 and len(b) == 30
    assert a == sorted(a) and set(a) <= set(b)
    assert a == subset_episodes(eps, 10, 42, "s@10")
    assert a != subset_episodes(eps, 10, 7, "s@10")
    with pytest.raises(DataError, match="only 100 episodes"):
        subset_episodes(eps, 101, 42, "s@101")


def test_training_never_rebuilds_a_benchmark_built_from_other_settings(tmp_path):
    import json

    from panovln_cli.bench.manifest import SYNTHETIC_VERSION
    from panovln_cli.config import load_config
    from panovln_cli.errors import DataError
    from panovln_cli.training.samples import load_training_episodes

    bench = tmp_path / "bench"
    bench.mkdir()
    manifest = {"version": SYNTHETIC_VERSION, "config_hash": "0123456789abcdef"}
    (bench / "manifest.json").write_text(json.dumps(manifest))
    cfg = load_config("smoke/train-tiny", [f"bench.synthetic_dir={bench}"]).config
    with pytest.raises(DataError, match="other settings") as e:
        load_training_episodes(cfg)
    assert "eval.success_distance_m" in e.value.where and "bench.*" in e.value.where
    assert json.loads((bench / "manifest.json").read_text()) == manifest  # untouched


def test_training_rebuilds_a_benchmark_of_an_older_generator_version(tmp_path, monkeypatch):
    import json

    import panovln_cli.bench.synthetic as synthetic
    from panovln_cli.config import load_config
    from panovln_cli.training.samples import load_training_episodes

    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "manifest.json").write_text(json.dumps({"version": synthetic.SYNTHETIC_VERSION - 1,
                                                     "config_hash": "0123456789abcdef"}))
    calls = []

    def build(cfg, out, progress=None):
        calls.append(out)
        raise RuntimeError("built")

    monkeypatch.setattr(synthetic, "build_synthetic_benchmark", build)
    cfg = load_config("smoke/train-tiny", [f"bench.synthetic_dir={bench}"]).config
    with pytest.raises(RuntimeError, match="built"):  # stale (an older expert / wording): rebuilt, not refused
        load_training_episodes(cfg)
    assert calls == [bench]
