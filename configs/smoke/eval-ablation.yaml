extends: smoke/eval-base
description: >-
  CPU version of the execution-strategy ablation: the tiny PanoVLN policy (base/cpu; set
  policy.checkpoint or pass --checkpoint DIR for a trained one) on 4 synthetic val_unseen episodes;
  commands/smoke_eval.sh runs it with --fixed 1/6/12/18, --random and --cge
policy:
  name: panovln
bench:
  episodes: 4
eval:
  max_steps: 120
