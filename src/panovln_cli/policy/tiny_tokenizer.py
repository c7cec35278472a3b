"""A small byte-level BPE tokenizer with the Qwen-VL special tokens, for tiny random models.

The tiny backbones (``policy/backbone.py``) use the real transformers model, processor and image
processor classes; only the vocabulary is small. This tokenizer is built with ``tokenizers`` the
way Qwen's is (NFC normaliser, Qwen's pre-tokenisation regex, byte-level BPE, byte-level decoder),
so every string is encodable (the 256-byte alphabet is always present), and it is trained on the
navigation prompt, the action words and a navigation vocabulary, so prompts stay short.
The Qwen special tokens come after the BPE vocabulary, as in Qwen's own tokenizer.

Building is deterministic (same corpus, same trainer settings) and takes ~0.1 s.
"""

from __future__ import annotations

from functools import lru_cache

from ..actions import ACTIONS

# Qwen's pre-tokenisation regex (transformers/models/qwen3_5/tokenization_qwen3_5.py; the same
# split as Qwen2's tokenizer up to the \p{M} marks).
QWEN_PRETOKENIZE_REGEX = (
    r"""(?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{L}\p{N}]?[\p{L}\p{M}]+|\p{N}| ?[^\s\p{L}\p{M}\p{N}]+[\r\n]*"""
    r"""|\s*[\r\n]+|\s+(?!\S)|\s+"""
)

ENDOFTEXT = "<|endoftext|>"
IM_START = "<|im_start|>"
IM_END = "<|im_end|>"
VISION_START = "<|vision_start|>"
VISION_END = "<|vision_end|>"
IMAGE_PAD = "<|image_pad|>"
VIDEO_PAD = "<|video_pad|>"

# special tokens in Qwen2.5-VL / Qwen3-VL / Qwen3.5 order
SPECIAL_TOKENS: tuple[str, ...] = (
    ENDOFTEXT, IM_START, IM_END,
    "<|object_ref_start|>", "<|object_ref_end|>", "<|box_start|>", "<|box_end|>",
    "<|quad_start|>", "<|quad_end|>", VISION_START, VISION_END, "<|vision_pad|>",
    IMAGE_PAD, VIDEO_PAD,
)
# added (non-special) tokens of the same tokenizers
ADDED_TOKENS: tuple[str, ...] = (
    "<tool_call>", "</tool_call>", "<|fim_prefix|>", "<|fim_middle|>", "<|fim_suffix|>",
    "<|fim_pad|>", "<|repo_name|>", "<|file_sep|>", "<tool_response>", "</tool_response>",
    "<think>", "</think>",
)

DEFAULT_VOCAB_SIZE = 1024  # BPE vocabulary before the special tokens

# words of R2R/RxR-style instructions, so instruction text encodes compactly
NAVIGATION_WORDS = """
walk go turn move head continue proceed exit enter leave pass stop wait stand face follow take
climb descend up down stairs staircase steps left right forward straight ahead back behind
around through past into out of onto toward towards until along across between beside next near
at the a an and then to in on by with from your you of is it that this there here first second
third last end room bedroom bathroom kitchen hallway hall corridor living dining office closet
door doorway entrance window wall table chair couch sofa bed desk counter sink toilet shower tub
mirror rug carpet plant painting picture lamp shelf cabinet fridge refrigerator stove oven tv
fireplace piano stairway landing balcony porch patio garage laundry pool railing arch archway
open closed small large big white black brown wooden glass red blue green gray grey round
metres meters feet steps degrees centimeters once complete task instruction observation
observations panoramic panorama perspective view views history memory current recent ordered
older newer action actions sequence words execution order separated spaces fill remaining
positions exactly return devise given using four autonomous navigation assistant your
system user assistant think
""".split()  # noqa: SIM905 - a word list reads better as text


def _corpus() -> list[str]:
    from .prompt import system_prompt, user_prompt_text  # local: prompt imports nothing heavy

    lines = [system_prompt(h) for h in (1, 4, 8, 10, 12, 16, 18, 20, 24, 32)]
    lines += [user_prompt_text("walk forward and turn left at the door", n_history=n) for n in (0, 2)]
    lines += [user_prompt_text("go up the stairs and stop", n_history=n, perspective=True) for n in (0, 1)]
    seq = " ".join(ACTIONS[i % len(ACTIONS)] for i in range(64))
    # every action word, as the answer's first word (no leading space) and as a later one, becomes a
    # single token, as in Qwen's own vocabulary
    lines += [w + " " + seq for w in ACTIONS for _ in range(20)]
    lines += [" ".join(NAVIGATION_WORDS)] * 5
    lines += [w.capitalize() for w in NAVIGATION_WORDS]
    lines += ["0 1 2 3 4 5 6 7 8 9 . , ; : ! ? ( ) ' \" - \n"]
    return lines


@lru_cache(maxsize=4)
def build_tiny_tokenizer_object(vocab_size: int = DEFAULT_VOCAB_SIZE):
    """The raw ``tokenizers.Tokenizer`` (cached; callers must not mutate it)."""
    from tokenizers import Regex, Tokenizer, decoders, normalizers, pre_tokenizers, trainers
    from tokenizers.models import BPE

    tok = Tokenizer(BPE(unk_token=None, fuse_unk=False, byte_fallback=False))
    tok.normalizer = normalizers.NFC()
    tok.pre_tokenizer = pre_tokenizers.Sequence([
        pre_tokenizers.Split(Regex(QWEN_PRETOKENIZE_REGEX), behavior="isolated", invert=False),
        pre_tokenizers.ByteLevel(add_prefix_space=False, use_regex=False),
    ])
    tok.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(
        vocab_size=vocab_size, min_frequency=1, show_progress=False,
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet(), special_tokens=[],
    )
    tok.train_from_iterator(_corpus(), trainer=trainer)
    tok.add_special_tokens(list(SPECIAL_TOKENS))
    tok.add_tokens(list(ADDED_TOKENS))
    return tok


def build_tiny_tokenizer(vocab_size: int = DEFAULT_VOCAB_SIZE, chat_template: str | None = None):
    """A ``PreTrainedTokenizerFast`` over the tiny BPE with Qwen's special tokens and names.

    ``eos``/``pad`` are ``<|im_end|>`` / ``<|endoftext|>`` as in the Qwen-VL instruct tokenizers.
    """
    import copy

    from transformers import PreTrainedTokenizerFast

    tok = PreTrainedTokenizerFast(
        tokenizer_object=copy.deepcopy(build_tiny_tokenizer_object(vocab_size)),
        eos_token=IM_END, pad_token=ENDOFTEXT, unk_token=None, bos_token=None,
        additional_special_tokens=list(SPECIAL_TOKENS[1:]),
        clean_up_tokenization_spaces=False, model_max_length=131072,
        padding_side="left",
    )
    if chat_template is not None:
        tok.chat_template = chat_template
    return tok
