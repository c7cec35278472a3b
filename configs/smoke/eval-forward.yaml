extends: smoke/eval-base
description: The 'forward' reference policy with CGE on the full synthetic val_unseen split (CPU)
policy:
  name: forward
cge:
  strategy: cge
