"""Figures of the paired panoramic attention cases (:mod:`.attention` computes the maps): the heat map
over the ERP with the cropped caps dimmed and the forward sector dashed, the instruction with its route
clause in red bold, one row per checkpoint, and the ``replay --attention`` entry point
(:func:`attention_case`) for a run's episode step or a given ERP image.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..config.sections.replay import FORWARD_SECTOR_DEG
from ..errors import ConfigError, DataError
from . import style
from .attention import AttentionMap, policy_attention


# ---------------------------------------------------------------- drawing
def default_clause(instruction: str) -> str:
    """The instruction's first clause: up to the first , ; . or the word 'then'."""
    parts = re.split(r"[,;.]|\bthen\b", instruction.strip(), maxsplit=1)
    return parts[0].strip() if parts and parts[0].strip() else instruction.strip()


def heat_overlay(
    erp_img: np.ndarray, amap: AttentionMap, width: int = 960, alpha: float = 0.55
) -> np.ndarray:
    """The panorama (``width`` × ``width/2``) with the heat map blended over the encoder's latitude band."""
    import cv2
    from matplotlib import colormaps

    H = width // 2
    img = cv2.resize(erp_img, (width, H), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    v0 = int(round((0.5 - amap.lat_top / math.pi) * H))
    v1 = int(round((0.5 - amap.lat_bottom / math.pi) * H))
    band = cv2.resize(amap.heat.astype(np.float32), (width, max(1, v1 - v0)), interpolation=cv2.INTER_CUBIC)
    band = np.clip(band / max(float(band.max()), 1e-12), 0.0, 1.0)
    rgb = colormaps[style.HEAT_CMAP](band)[..., :3].astype(np.float32)
    out = img.copy()
    out[v0:v1] = (1 - alpha) * img[v0:v1] + alpha * rgb
    out[:v0] *= 0.45  # the pole caps the encoder never saw
    out[v1:] *= 0.45
    return (np.clip(out, 0, 1) * 255).astype(np.uint8)


def _draw_highlighted(fig: Any, ax: Any, text: str, clause: str, fontsize: float = 10) -> None:
    """Word-wrapped text with ``clause`` in red bold (case-insensitive first match)."""
    ax.axis("off")
    lo = text.lower().find(clause.lower()) if clause else -1
    spans = (
        [(text, False)]
        if lo < 0
        else [(text[:lo], False), (text[lo : lo + len(clause)], True), (text[lo + len(clause) :], False)]
    )
    words = [(w, hl) for s, hl in spans for w in re.findall(r"\S+\s*", s)]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax_box = ax.get_window_extent(renderer)
    x, y = 0.0, 1.0
    line_h = fontsize * 1.5 / ax_box.height * fig.dpi / 72.0
    for w, hl in words:
        t = ax.text(
            x,
            y,
            w,
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=fontsize,
            color="#d62728" if hl else "black",
            fontweight="bold" if hl else "normal",
        )
        wpx = t.get_window_extent(renderer).width / ax_box.width
        if x > 0 and x + wpx > 1.0:
            x, y = 0.0, y - line_h
            t.set_position((x, y))
        x += wpx


def _summarise_actions(actions: list[str]) -> str:
    out, i = [], 0
    while i < len(actions):
        j = i
        while j < len(actions) and actions[j] == actions[i]:
            j += 1
        out.append(f"{actions[i]}×{j - i}" if j - i > 1 else actions[i])
        i = j
    return " ".join(out)


def render_attention(
    path: Any,
    erp_img: np.ndarray,
    maps: list[AttentionMap],
    instruction: str,
    clause: str | None = None,
    *,
    dpi: int = 120,
    width_px: int = 960,
) -> dict:
    """One panel per checkpoint (side by side), the shared instruction underneath."""
    import textwrap

    n = len(maps)
    pw, gap, side = 6.0, 0.3, 0.25  # inches: panel width, gap between panels, margins
    ph = pw / 2
    lines = len(textwrap.wrap(instruction, width=int(16 * (n * pw)))) or 1
    head, ticks, text_h = 0.6, 0.4, 0.25 + 0.26 * lines
    W = 2 * side + n * pw + (n - 1) * gap
    H = head + ph + ticks + text_h
    fig = style.new_figure(W, H, dpi=dpi)
    clause = clause if clause is not None else default_clause(instruction)
    sector = FORWARD_SECTOR_DEG / 2.0
    for k, m in enumerate(maps):
        ax = fig.add_axes([(side + k * (pw + gap)) / W, (text_h + ticks) / H, pw / W, ph / H])
        ax.imshow(heat_overlay(erp_img, m, width_px), extent=(-180, 180, -90, 90), aspect="auto")
        for lon in (-sector, sector):
            ax.axvline(lon, color="white", lw=1.8, ls=(0, (5, 4)))
        ax.set_xticks([-180, -90, -sector, 0, sector, 90, 180])
        ax.set_xticklabels(
            ["back", "left", f"−{sector:g}°", "forward", f"{sector:g}°", "right", "back"], fontsize=7
        )
        ax.set_yticks([])
        acts = _summarise_actions(m.actions)
        ax.set_title(f"{m.label}\n{acts if len(acts) < 80 else acts[:77] + '…'}", fontsize=8.5)
    tax = fig.add_axes([side / W, 0.1 / H, 1 - 2 * side / W, (text_h - 0.15) / H])
    _draw_highlighted(fig, tax, instruction, clause)
    out = style.save_figure(fig, path)
    return {"png": out, "clause": clause}


# ---------------------------------------------------------------- end to end
def _read_erp(path: str | Path) -> np.ndarray:
    import imageio.v3 as iio

    p = Path(path)
    if not p.is_file():
        raise DataError(f"image not found: {p}", where="--image", fix="pass an ERP (2:1 panorama) image file")
    try:
        img = np.asarray(iio.imread(p))
    except Exception as exc:  # noqa: BLE001 - any decoder failure is bad input
        raise DataError(f"cannot read the image: {exc}", where=str(p)) from exc
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    img = img[..., :3].astype(np.uint8)
    if abs(img.shape[1] - 2 * img.shape[0]) > 1:
        raise DataError(
            f"the image is {img.shape[1]}x{img.shape[0]}, not a 2:1 ERP",
            where=str(p),
            fix="pass an equirectangular panorama (width = 2 × height)",
        )
    return img


def _from_run(
    run: str, episode: str | None, step: int | None, scenes_dir: str | None
) -> tuple[np.ndarray, str, str]:
    from ..rundir import RunDir
    from .episode import open_simulator
    from .poses import record_states

    if episode is None:
        raise ConfigError("--attention with a RUN needs --episode (and optionally --step)", where="--episode")
    rd = RunDir(run)
    rec = rd.episode(episode)
    s = 0 if step is None else int(step)
    if not 0 <= s < len(rec.positions):
        raise DataError(f"--step {s} is outside the episode (0..{len(rec.positions) - 1})", where="--step")
    sim = open_simulator(rd, rec.scene_id, scenes_dir=scenes_dir)
    try:
        st = record_states(rec, float(rd.cfg_value("sim.turn_angle_deg", 15.0)))[s]
        img = sim.render_erp(int(rd.cfg_value("sim.erp_height", 480)), depth=False, state=st).rgb
    finally:
        sim.close()
    return img, rec.instruction, f"episode {rec.episode_id} step {s}"


def attention_case(
    checkpoints: list[str],
    out: str | Path,
    *,
    image: str | None = None,
    instruction: str | None = None,
    clause: str | None = None,
    run: str | None = None,
    episode: str | None = None,
    step: int | None = None,
    policy_cfg: Any = None,
    replay_cfg: Any = None,
    scenes_dir: str | None = None,
    policies: list[Any] | None = None,
) -> dict:
    """Write ``out/attention.png`` (+ ``attention.csv`` with the heat grids) for 1–2 checkpoints."""
    from ..config.sections.policy import PolicyConfig
    from ..config.sections.replay import ReplayConfig

    rc = replay_cfg or ReplayConfig()
    if image is not None:
        img = _read_erp(image)
        source = Path(image).name
        if not instruction:
            raise ConfigError("--attention with --image needs --instruction", where="--instruction")
    elif run is not None:
        img, rec_instr, source = _from_run(run, episode, step, scenes_dir)
        instruction = instruction or rec_instr
    else:
        raise ConfigError(
            "--attention needs --image ERP.png --instruction '…', or RUN --episode ID [--step K]",
            where="panovln replay --attention",
        )
    if policies is None:
        from ..policy.model import PanoVLNPolicy

        runtime = (policy_cfg or PolicyConfig()).model_copy(update={"attn_implementation": "eager"})
        policies = [PanoVLNPolicy.from_pretrained(str(c), runtime=runtime) for c in checkpoints]
    labels = [Path(str(c)).name or str(c) for c in checkpoints]
    maps = [
        policy_attention(p, img, instruction, layers=rc.attention_layers, label=f"{lab} (H={p.horizon})")
        for p, lab in zip(policies, labels)
    ]
    outd = Path(out)
    outd.mkdir(parents=True, exist_ok=True)
    res = render_attention(outd / "attention.png", img, maps, instruction, clause, dpi=rc.dpi)
    rows = [[m.label, r, c, float(m.heat[r, c])] for m in maps for r in range(m.rows) for c in range(m.cols)]
    res["csv"] = style.write_csv(
        outd / "attention.csv", ["checkpoint", "token_row", "token_col", "attention"], rows
    )
    res["maps"] = maps
    res["source"] = source
    return res
