import math

import pytest
import torch

from panovln_cli.training.loss import (
    IGNORE_INDEX,
    action_sequence_loss,
    positions_from_word_starts,
    positions_single_token,
)

X = IGNORE_INDEX


def _manual(logits, labels, groups):
    """Reference: groups = list over samples of lists of token indices per position."""
    lp = torch.log_softmax(logits.double(), -1)
    per = []
    for b, g in enumerate(groups):
        tot = 0.0
        for toks in g:
            tot += sum(float(lp[b, j - 1, labels[b, j]]) for j in toks)
        per.append(-tot / len(g))
    return sum(per) / len(per), per


def test_single_token_words_mean_over_positions_then_batch():
    torch.manual_seed(0)
    logits = torch.randn(2, 7, 11)
    labels = torch.tensor([[X, X, 3, 4, 5, X, X], [X, X, X, X, 6, 7, X]])  # H=3 vs H=2 (padding)
    out = action_sequence_loss(logits, labels)
    ref, per = _manual(logits, labels, [[[2], [3], [4]], [[4], [5]]])
    assert out.loss.item() == pytest.approx(ref, rel=1e-5)
    assert out.per_sample.tolist() == pytest.approx(per, rel=1e-5)
    # mean over positions per sample, then over the batch — not a token mean
    token_mean = (per[0] * 3 + per[1] * 2) / 5
    assert abs(per[0] - per[1]) > 1e-3 and abs(out.loss.item() - token_mean) > 1e-5
    assert out.position_mask.tolist() == [[True, True, True], [True, True, False]]


def test_multi_token_word_sums_log_probs():
    torch.manual_seed(1)
    logits = torch.randn(1, 8, 9)
    labels = torch.tensor([[X, X, 2, 3, 4, 5, 6, X]])
    starts = torch.tensor([[0, 0, 1, 0, 1, 1, 0, 0]])  # words: (2,3) (4) (5,6)
    pos = positions_from_word_starts(labels, starts)
    assert pos.tolist() == [[-1, -1, 0, 0, 1, 2, 2, -1]]
    out = action_sequence_loss(logits, labels, pos)
    ref, _ = _manual(logits, labels, [[[2, 3], [4], [5, 6]]])
    assert out.loss.item() == pytest.approx(ref, rel=1e-5)
    lp = torch.log_softmax(logits, -1)
    assert out.position_logp[0, 0].item() == pytest.approx(lp[0, 1, 2].item() + lp[0, 2, 3].item(), rel=1e-5)


def test_padding_and_prompt_tokens_do_not_change_loss():
    torch.manual_seed(2)
    logits = torch.randn(1, 5, 6)
    labels = torch.tensor([[X, X, 1, 2, X]])
    base = action_sequence_loss(logits, labels).loss
    # change logits that score unlabelled tokens (prompt + pad): no effect
    l2 = logits.clone()
    l2[0, 0] += 5
    l2[0, 3:] += 7  # row 3 scores the pad at 4 (unlabelled); row 4 scores nothing
    assert action_sequence_loss(l2, labels).loss.item() == pytest.approx(base.item(), rel=1e-6)
    # extra all-ignored sample in the batch is left out of the mean
    lb = torch.cat([logits, torch.randn(1, 5, 6)])
    lab = torch.cat([labels, torch.full((1, 5), X)])
    out = action_sequence_loss(lb, lab)
    assert out.loss.item() == pytest.approx(base.item(), rel=1e-6)
    assert out.valid.tolist() == [True, False]


def test_perfect_prediction_gives_zero_and_correct():
    labels = torch.tensor([[X, 1, 2, 3]])
    logits = torch.full((1, 4, 4), -1e4)
    for j in range(1, 4):
        logits[0, j - 1, labels[0, j]] = 1e4
    out = action_sequence_loss(logits, labels)
    assert out.loss.item() == pytest.approx(0.0, abs=1e-6)
    assert out.correct.all()


def test_uniform_logits_give_log_vocab_and_gradient_flows():
    logits = torch.zeros(3, 6, 10, requires_grad=True)
    labels = torch.full((3, 6), X)
    labels[:, 2:5] = 4
    out = action_sequence_loss(logits, labels, horizon=3)
    assert out.loss.item() == pytest.approx(math.log(10), rel=1e-6)
    out.loss.backward()
    assert logits.grad is not None and logits.grad[:, 1:4].abs().sum() > 0
    assert logits.grad[:, 4:].abs().sum() == 0


def test_no_labels_is_zero_with_graph_and_errors():
    logits = torch.randn(2, 4, 5, requires_grad=True)
    out = action_sequence_loss(logits, torch.full((2, 4), X))
    assert out.loss.item() == 0.0
    out.loss.backward()
    with pytest.raises(ValueError):
        action_sequence_loss(logits, torch.zeros(2, 3, dtype=torch.long))
    with pytest.raises(ValueError):
        action_sequence_loss(logits, torch.tensor([[X, 1, 2, 3]] * 2), horizon=2)


def test_single_token_positions():
    labels = torch.tensor([[X, 5, 6, X, 7]])
    assert positions_single_token(labels).tolist() == [[-1, 0, 1, -1, 2]]


def test_position_weights_reweight_the_mean_and_uniform_weights_give_eq1():
    import torch

    from panovln_cli.training.loss import action_sequence_loss, decay_weights

    torch.manual_seed(0)
    logits = torch.randn(2, 6, 5)
    labels = torch.tensor([[-100, -100, 1, 2, 3, -100], [-100, -100, 4, 0, -100, -100]])
    base = action_sequence_loss(logits, labels, horizon=3)
    same = action_sequence_loss(logits, labels, horizon=3, position_weights=[1.0, 1.0, 1.0])
    assert torch.allclose(base.loss, same.loss)
    w = decay_weights(3, 0.5)
    assert w == [1.0, 0.5, 0.25]
    got = action_sequence_loss(logits, labels, horizon=3, position_weights=w)
    lp = base.position_logp
    want0 = -(lp[0, 0] * 1 + lp[0, 1] * 0.5 + lp[0, 2] * 0.25) / 1.75
    want1 = -(lp[1, 0] * 1 + lp[1, 1] * 0.5) / 1.5  # only the positions present count
    assert torch.allclose(got.loss, (want0 + want1) / 2)
    with pytest.raises(ValueError):
        decay_weights(3, 0.0)
