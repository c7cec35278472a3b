import numpy as np

from panovln_cli.instructions.pipeline import build_instruction
from panovln_cli.instructions.segments import RouteTrace, relative_direction, turn_events
from panovln_cli.instructions.template import TemplateGenerator, combine
from panovln_cli.instructions.verify import ProgrammaticVerifier, mentioned_rooms, verify_segments


def test_relative_direction():
    assert relative_direction([0, 0, 0], 0.0, [0, 0, -5]) == "ahead"
    assert relative_direction([0, 0, 0], 0.0, [-5, 0, 0]) == "left"
    assert relative_direction([0, 0, 0], 0.0, [5, 0, 0]) == "right"
    assert relative_direction([0, 0, 0], 0.0, [0, 0, 5]) == "behind"


def test_turn_events():
    t = RouteTrace(np.zeros((10, 3)), np.zeros(10), [1, 3, 3, 3, 1, 2, 1, 2, 2, 2])
    assert turn_events(t, 0, 10) == ["right", "left"]


def test_segments_cover_route_in_order(ctx):
    kinds = [s.kind for s in ctx.segments]
    assert "branching" in kinds and kinds[-1] == "arrival"
    assert ctx.segments[0].start == 0 and ctx.segments[-1].end == len(ctx.trace.locations) - 1
    for a, b in zip(ctx.segments, ctx.segments[1:]):
        assert a.end == b.start


def test_branching_choice_is_the_office_on_the_right(ctx):
    seg = next(s for s in ctx.segments if s.kind == "branching")
    ch = ctx.choice(seg)
    assert ch.direction == "right" and ch.room_type == "office"
    assert "right" not in ch.alt_directions or "office" not in ch.alt_room_types


def test_template_instruction_passes_all_checks(ctx):
    gen = TemplateGenerator(seed=1)
    res = build_instruction(ctx, gen, [ProgrammaticVerifier()], key=("ep1",))
    assert res.passed, res.failures
    text = res.text.lower()
    assert "right" in text and "office" in text and ("stop" in text or "wait" in text)
    # deterministic for a seed
    assert build_instruction(ctx, TemplateGenerator(seed=1), [ProgrammaticVerifier()], key=("ep1",)).text == res.text


def test_verifiers_reject_swapped_left_right(ctx):
    sentences = TemplateGenerator(seed=1).generate(ctx)
    i = next(k for k, s in enumerate(ctx.segments) if s.kind == "branching")
    bad = list(sentences)
    bad[i] = bad[i].replace("right", "left")
    fails = [r for r in verify_segments(ctx, bad) if not r.passed]
    assert any(f.check == "motion" and f.segment == i for f in fails)


def test_verifiers_reject_wrong_room(ctx):
    sentences = TemplateGenerator(seed=1).generate(ctx)
    i = next(k for k, s in enumerate(ctx.segments) if s.kind == "branching")
    bad = list(sentences)
    bad[i] = "At the junction, take the door on your right into the kitchen."
    fails = [r for r in verify_segments(ctx, bad) if not r.passed]
    assert any(f.check == "choice" and f.segment == i for f in fails)
    j = len(ctx.segments) - 1
    bad = list(sentences)
    bad[j] = "Stop in the bedroom."
    fails = [r for r in verify_segments(ctx, bad) if not r.passed]
    assert any(f.check == "stop" and f.segment == j for f in fails)


def test_ungrounded_branching_is_rejected(ctx):
    sentences = TemplateGenerator(seed=1).generate(ctx)
    i = next(k for k, s in enumerate(ctx.segments) if s.kind == "branching")
    bad = list(sentences)
    bad[i] = "Keep going."
    assert any(f.check == "choice" for f in verify_segments(ctx, bad) if not f.passed)


def test_failed_segment_is_revised_locally(ctx):
    class Broken(TemplateGenerator):
        def generate(self, ctx, *, key=(), attempt=0):
            s = super().generate(ctx, key=key, attempt=attempt)
            return ["Turn around."] + s[1:]

    res = build_instruction(ctx, Broken(seed=1), [ProgrammaticVerifier()], max_revisions=2)
    assert res.passed and res.revisions >= 1 and res.failed_checks.get("motion", 0) >= 1


class RefiningTemplate(TemplateGenerator):
    """The tiny template generator with a refine step that breaks the first segment's motion."""

    def refine(self, sentences):
        return ["Turn around."] + [s.replace("Stop", "Then stop") for s in sentences[1:]]


def test_refined_text_is_verified_again_and_not_kept_when_it_fails(ctx):
    res = build_instruction(ctx, RefiningTemplate(seed=1), [ProgrammaticVerifier()], max_revisions=0)
    assert not res.passed and res.failed_stage == "refine" and not res.refined
    assert res.refine_failed_checks.get("motion", 0) >= 1
    assert res.failed_checks == {}  # the generated text itself had passed
    # with the local revision of §3.3 the broken refined segment is rewritten and re-verified
    res = build_instruction(ctx, RefiningTemplate(seed=1), [ProgrammaticVerifier()], max_revisions=2)
    assert res.passed and res.refined and res.revisions >= 1
    assert "Turn around." not in res.sentences
    assert not [f for f in verify_segments(ctx, res.sentences) if not f.passed]


def test_unchanged_refinement_is_kept_without_reverifying(ctx):
    class Same(TemplateGenerator):
        def refine(self, sentences):
            return list(sentences)

    class Counting(ProgrammaticVerifier):
        calls = 0

        def verify(self, ctx, sentences):
            Counting.calls += 1
            return super().verify(ctx, sentences)

    res = build_instruction(ctx, Same(seed=1), [Counting()], max_revisions=0)
    assert res.passed and Counting.calls == 1


def test_combine_removes_repetition():
    assert combine(["Walk forward.", "walk forward.", "", "Stop there."]) == "Walk forward. Stop there."


def test_mentioned_rooms():
    assert mentioned_rooms("Go into the living room and then the room") == {"living room"}
    assert mentioned_rooms("stop in the kitchen") == {"kitchen"}
