"""The navigation prompt of the paper (Appendix, Figure "Navigation prompt (H=18)"), word for word.

System turn::

    You are an autonomous navigation assistant. Your task is to follow the navigation
    instruction. Given the instruction, your recent observations, and your current observation,
    devise an action sequence using the four actions: left or right by 15 degrees, forward by 25
    centimeters, or stop once the task is complete. Return exactly 18 action words in execution
    order, separated by spaces. If the task is complete before 18 actions, fill the remaining
    positions with stop.

User turn (line breaks as in the figure; history lines omitted when there is no history)::

    Instruction: [navigation instruction]
    History memory observations are panoramic views ordered from older to newer:
    [history panorama 1] ⋯ [history panorama m]
    Current observation (panoramic view):
    [current panorama]
    Devise the next action sequence.

H, the turn angle and the step length are substituted from the configuration/constants. In
perspective mode (the perspective baseline) "panoramic view(s)" reads "perspective view(s)" —
our wording; the paper shows only the panoramic prompt.

Images are content parts ``{"type": "image"}``; a chat template renders each as
``<|vision_start|><|image_pad|><|vision_end|>`` (Qwen-VL convention) and the processor expands the
pad to the image's merged-token count.
"""

from __future__ import annotations

from typing import Any

from ..actions import FORWARD_STEP_M, TURN_ANGLE_DEG


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def system_prompt(horizon: int, turn_deg: float = TURN_ANGLE_DEG, step_m: float = FORWARD_STEP_M) -> str:
    if horizon < 1:
        raise ValueError("horizon must be >= 1")
    return (
        "You are an autonomous navigation assistant. "
        "Your task is to follow the navigation instruction. "
        "Given the instruction, your recent observations, and your current observation, devise an action "
        f"sequence using the four actions: left or right by {_num(turn_deg)} degrees, forward by "
        f"{_num(step_m * 100)} centimeters, or stop once the task is complete. "
        f"Return exactly {horizon} action words in execution order, separated by spaces. "
        f"If the task is complete before {horizon} actions, fill the remaining positions with stop."
    )


def _view(perspective: bool) -> str:
    return "perspective" if perspective else "panoramic"


def user_content(instruction: str, n_history: int, perspective: bool = False) -> list[dict[str, Any]]:
    """The user turn as chat content parts: text and ``{"type": "image"}`` (history first, then current)."""
    if n_history < 0:
        raise ValueError("n_history must be >= 0")
    view = _view(perspective)
    parts: list[dict[str, Any]] = []
    head = f"Instruction: {instruction.strip()}\n"
    if n_history:
        head += f"History memory observations are {view} views ordered from older to newer:\n"
        parts.append({"type": "text", "text": head})
        parts += [{"type": "image"} for _ in range(n_history)]
        parts.append({"type": "text", "text": f"\nCurrent observation ({view} view):\n"})
    else:
        parts.append({"type": "text", "text": head + f"Current observation ({view} view):\n"})
    parts.append({"type": "image"})
    parts.append({"type": "text", "text": "\nDevise the next action sequence."})
    return parts


def user_prompt_text(instruction: str, n_history: int = 0, perspective: bool = False,
                     image_marker: str = "") -> str:
    """The user turn as plain text with ``image_marker`` in place of each image."""
    return "".join(p["text"] if p["type"] == "text" else image_marker
                   for p in user_content(instruction, n_history, perspective))


def build_messages(instruction: str, n_history: int, horizon: int, perspective: bool = False,
                   target: str | None = None) -> list[dict[str, Any]]:
    """System + user turn (+ the assistant's target text when given, for display/debugging)."""
    msgs: list[dict[str, Any]] = [
        {"role": "system", "content": [{"type": "text", "text": system_prompt(horizon)}]},
        {"role": "user", "content": user_content(instruction, n_history, perspective)},
    ]
    if target is not None:
        msgs.append({"role": "assistant", "content": [{"type": "text", "text": target}]})
    return msgs


def target_text(actions: list[str]) -> str:
    """The supervised answer: ``"w1 w2 … wH"`` (single spaces, no trailing text)."""
    return " ".join(actions)


# An explicit Qwen-VL chat template (ChatML; images as vision_start/image_pad/vision_end). The
# Qwen3.5 variant opens the assistant turn with an empty think block, which is what Qwen3.5's
# template does for a non-thinking turn (enable_thinking=False).
_TEMPLATE_BODY = (
    "{%- for message in messages -%}"
    "{{- '<|im_start|>' + message['role'] + '\\n' -}}"
    "{%- if message['content'] is string -%}{{- message['content'] -}}"
    "{%- else -%}{%- for part in message['content'] -%}"
    "{%- if part['type'] == 'image' or 'image' in part -%}{{- '<|vision_start|><|image_pad|><|vision_end|>' -}}"
    "{%- elif part['type'] == 'text' -%}{{- part['text'] -}}{%- endif -%}"
    "{%- endfor -%}{%- endif -%}"
    "{{- '<|im_end|>\\n' -}}"
    "{%- endfor -%}"
)
QWEN_VL_CHAT_TEMPLATE = _TEMPLATE_BODY + "{%- if add_generation_prompt -%}{{- '<|im_start|>assistant\\n' -}}{%- endif -%}"
QWEN3_5_CHAT_TEMPLATE = _TEMPLATE_BODY + (
    "{%- if add_generation_prompt -%}{{- '<|im_start|>assistant\\n' -}}"
    "{%- if not (enable_thinking is defined and enable_thinking) -%}{{- '<think>\\n\\n</think>\\n\\n' -}}{%- endif -%}"
    "{%- endif -%}"
)


def render_prompt(processor: Any, instruction: str, n_history: int, horizon: int,
                  perspective: bool = False) -> str:
    """The chat-formatted prompt up to the assistant's answer (generation prompt included).

    Uses the processor's own chat template (the hub's for real models, the explicit template
    above for tiny ones); ``enable_thinking=False`` is passed for Qwen3.5 and ignored by others.
    """
    msgs = build_messages(instruction, n_history, horizon, perspective)
    tmpl_owner = processor if getattr(processor, "chat_template", None) else getattr(processor, "tokenizer", processor)
    return tmpl_owner.apply_chat_template(msgs, tokenize=False, add_generation_prompt=True, enable_thinking=False)
