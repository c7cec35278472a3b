"""Generate → verify → revise failed segments locally → re-verify; keep only fully verified samples.

§3.3 "Instruction construction": segment descriptions are combined in route order, repetition is
removed and the wording refined; each segment is verified (motion, choice, stop), mismatched segments
are revised locally and re-verified, and only samples passing all three checks are retained
(Appendix A: samples that fail verification are discarded). A generator with a ``refine`` step (the
VLM generator) rewrites the verified segments, one line per segment; the refined text is what is kept,
so it goes through the same verifications and local revisions again, and a sample whose refined text
still fails — or whose refinement cannot be lined up with the segments — is discarded
(``failed_stage == "refine"``), never kept with an unverified text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from .context import RouteContext
from .template import combine
from .verify import CheckResult

STAGE_GENERATE = "generate"
STAGE_REFINE = "refine"


class Generator(Protocol):
    """``generate`` / ``revise``; optionally ``refine(sentences) -> list[str] | None`` (one refined
    sentence per segment, or ``None`` when the refinement cannot be lined up with the segments)."""

    name: str

    def generate(self, ctx: RouteContext, *, key: tuple = (), attempt: int = 0) -> list[str]: ...

    def revise(self, ctx: RouteContext, index: int, sentences: list[str], reason: str, *, key: tuple = (),
               attempt: int = 1) -> str: ...


class Verifier(Protocol):
    name: str

    def verify(self, ctx: RouteContext, sentences: list[str]) -> list[CheckResult]: ...


@dataclass
class InstructionResult:
    text: str
    sentences: list[str]
    passed: bool
    revisions: int
    failures: list[CheckResult] = field(default_factory=list)  # the last failed checks, if any
    failed_checks: dict[str, int] = field(default_factory=dict)  # check name -> times failed overall
    refined: bool = False  # the kept text is a refinement that passed the verifications again
    failed_stage: str | None = None  # "generate" | "refine" when not passed
    refine_failed_checks: dict[str, int] = field(default_factory=dict)  # re-verification failures


def verify_and_revise(ctx: RouteContext, generator: Generator, verifiers: list[Verifier], sentences: list[str],
                      *, max_revisions: int, key: tuple, counts: dict[str, int]
                      ) -> tuple[list[str], bool, int, list[CheckResult]]:
    """Verify all segments; revise the failed ones locally and re-verify, up to ``max_revisions``
    rounds. Returns ``(sentences, passed, revisions, last failures)``; ``counts`` is updated."""
    revisions = 0
    failures: list[CheckResult] = []
    for attempt in range(max_revisions + 1):
        failures = [r for v in verifiers for r in v.verify(ctx, sentences) if not r.passed]
        for f in failures:
            counts[f.check] = counts.get(f.check, 0) + 1
        if not failures:
            return sentences, True, revisions, []
        if attempt == max_revisions:
            break
        bad = sorted({f.segment for f in failures})
        for i in bad:
            reason = "; ".join(f"{f.check}: {f.reason}" for f in failures if f.segment == i)
            sentences = list(sentences)
            sentences[i] = generator.revise(ctx, i, sentences, reason, key=key, attempt=attempt + 1)
        revisions += 1
    return sentences, False, revisions, failures


def build_instruction(ctx: RouteContext, generator: Generator, verifiers: list[Verifier], *,
                      max_revisions: int = 2, key: tuple = ()) -> InstructionResult:
    counts: dict[str, int] = {}
    sentences, passed, revisions, failures = verify_and_revise(
        ctx, generator, verifiers, generator.generate(ctx, key=key), max_revisions=max_revisions, key=key,
        counts=counts)
    if not passed:
        return InstructionResult(combine(sentences), sentences, False, revisions, failures, counts,
                                 failed_stage=STAGE_GENERATE)
    refine = getattr(generator, "refine", None)
    if refine is None:
        return InstructionResult(combine(sentences), sentences, True, revisions, [], counts)
    refined = refine(sentences)
    if refined is None or len(refined) != len(sentences):
        got = "nothing" if refined is None else f"{len(refined)} sentences"
        miss = [CheckResult(STAGE_REFINE, -1, False, f"refinement gave {got} for {len(sentences)} segments")]
        return InstructionResult(combine(sentences), sentences, False, revisions, miss, counts,
                                 failed_stage=STAGE_REFINE, refine_failed_checks={STAGE_REFINE: 1})
    refined = [str(s) for s in refined]
    if refined == list(sentences):  # nothing changed: already verified
        return InstructionResult(combine(sentences), sentences, True, revisions, [], counts)
    rcounts: dict[str, int] = {}
    refined, passed, more, failures = verify_and_revise(ctx, generator, verifiers, refined,
                                                        max_revisions=max_revisions, key=key, counts=rcounts)
    return InstructionResult(combine(refined), refined, passed, revisions + more, failures, counts,
                             refined=passed, failed_stage=None if passed else STAGE_REFINE,
                             refine_failed_checks=rcounts)
