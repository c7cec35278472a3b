# Training preset of PanoVLN-dagger (Table "Simulation benchmark comparison", row "PanoVLN†": no
# navigation data beyond R2R-CE and RxR-CE): the Appendix A model trained on R2R-CE + RxR-CE train,
# then DAgger. The paper gives no round count or mixing schedule; one round with beta 0.5 is this
# preset's choice (panovln train --dagger N / --set train.dagger_beta=[...] to change it). Evaluate
# with tables/main/{r2r,rxr}-panovln-dagger-only.
extends: tables/main/base
description: 'Table "Simulation benchmark comparison", row PanoVLN† (training): R2R-CE + RxR-CE train + one DAgger round'
train:
  dagger_rounds: 1
  dagger_beta: [0.5]
