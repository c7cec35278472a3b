extends: smoke/eval-base
description: The 'oracle' reference policy with CGE on the full synthetic val_unseen split (CPU)
policy:
  name: oracle
cge:
  strategy: cge
