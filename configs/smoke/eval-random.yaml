extends: smoke/eval-base
description: The 'random' reference policy with CGE on the full synthetic val_unseen split (CPU)
policy:
  name: random
cge:
  strategy: cge
