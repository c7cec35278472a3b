"""``policy.mirror_tta``: each call also decoded on its mirror image, the plan following the mean q."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from test_ensemble import _cfg, _forced_scores, _inputs  # noqa: E402  (tests/policy is on sys.path)

from panovln_cli.actions import ACTIONS, normalise_over_actions  # noqa: E402
from panovln_cli.erp import lonlat_to_pixel_index  # noqa: E402
from panovln_cli.policy.base import ListHistory  # noqa: E402
from panovln_cli.policy.mirror import (  # noqa: E402
    MIRROR_ACTIONS,
    MirroredHistory,
    mirror_image,
    mirror_input,
    mirror_instruction,
)
from panovln_cli.policy.model import PanoVLNPolicy, torch_threads  # noqa: E402

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_the_instruction_swaps_left_and_right_as_whole_words():
    text = "Bear LEFT, then veer Right into the bright kitchen; turn left. Leftovers stay."
    assert mirror_instruction(text) == "Bear RIGHT, then veer Left into the bright kitchen; turn right. Leftovers stay."
    assert mirror_instruction(mirror_instruction(text)) == text
    assert [ACTIONS[a] for a in MIRROR_ACTIONS] == ["stop", "forward", "right", "left"]


def test_the_flip_negates_longitude_about_the_heading():
    """A mark 60° to the left (ERP convention: ahead in the middle) lands 60° to the right."""
    h, w = 32, 64
    img = np.zeros((h, w, 3), np.uint8)
    x, y = lonlat_to_pixel_index(np.radians(60.0), 0.0, w, h)
    img[y, x] = 255
    flipped = mirror_image(img)
    fx, fy = lonlat_to_pixel_index(np.radians(-60.0), 0.0, w, h)
    assert flipped[fy, fx].max() == 255 and flipped.sum() == img.sum()
    np.testing.assert_array_equal(mirror_image(flipped), img)


def test_the_mirrored_input_flips_every_image_and_keeps_its_own_episode_key():
    inp = _inputs(1)[0]
    inp.depth = np.arange(120 * 240, dtype=np.float32).reshape(120, 240)
    m = mirror_input(inp)
    np.testing.assert_array_equal(m.observation, inp.observation[:, ::-1])
    np.testing.assert_array_equal(m.depth, inp.depth[:, ::-1])
    assert isinstance(m.history, MirroredHistory) and len(m.history) == len(inp.history)
    np.testing.assert_array_equal(m.history.frame(0), inp.history.frame(0)[:, ::-1])
    assert m.episode_id != inp.episode_id and m.instruction == inp.instruction  # no left/right in it
    assert isinstance(inp.history, ListHistory)


def test_the_plan_follows_the_mean_of_the_call_and_its_mirror(tmp_path):
    """q = mean of the policy's own q and, read through the left/right swap, its q on the mirrored call,
    each teacher-forced along the plan's words."""
    pol = PanoVLNPolicy.from_config(_cfg("policy.seed=7"))
    pol.save_pretrained(str(tmp_path / "p"))
    inputs = [_inputs(3)[k] for k in range(3)]
    for k, inp in enumerate(inputs):
        inp.instruction = "turn left, then go right" + " and left" * k
    with torch_threads(1):
        tta = PanoVLNPolicy.from_pretrained(str(tmp_path / "p"), runtime=_cfg("policy.mirror_tta=true"))
        plans = tta.plan_batch(inputs)
        alone = PanoVLNPolicy.from_pretrained(str(tmp_path / "p"), runtime=_cfg())
        own = _forced_scores(alone, inputs, [p.actions for p in plans])
        mirrored_actions = [[ACTIONS[MIRROR_ACTIONS[ACTIONS.index(a)]] for a in p.actions] for p in plans]
        alone2 = PanoVLNPolicy.from_pretrained(str(tmp_path / "p"), runtime=_cfg())
        mir = _forced_scores(alone2, [mirror_input(i) for i in inputs], mirrored_actions)
    perm = list(MIRROR_ACTIONS)
    for k, plan in enumerate(plans):
        mean_q = (normalise_over_actions(own[k]) + normalise_over_actions(mir[k])[:, perm]) / 2
        np.testing.assert_allclose(plan.q, mean_q, atol=1e-5)
        assert [ACTIONS[i] for i in mean_q.argmax(axis=1)] == plan.actions
