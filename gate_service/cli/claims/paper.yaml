# The paper's claims (sections 4.1-4.7) on the embodiment producer's data.
#   gate check gate_service/cli/claims/paper.yaml --url $GATE_URL
#   (gate demo posts it by default; it ships in the package so a wheel install has it)
# Each `expect` is what the committed full data in data/ give (see data/README.md);
# CI loads those data and runs this file, so a regression in the gate or the data shows.
# Every negative claim (the paper reports it failing) names the assay's positive control,
# the 4.6 same-body contrast samebody-per-seed (`requires: [{control: ...}]`): its fail
# reads inconclusive until that control passes on current data. On the committed data the
# control fails, so each of those claims, a fail as evaluated, expects inconclusive.
defaults:
  seed: 0
  n_boot: 10000
  requires: [morphology_varies]
  # the committed data are complete (each experiment's full plan): one test at alpha, not
  # a look of a growing dataset (docs/sequential.md)
  sequential: {looks: 1}
claims:
  - name: distance-beats-target-prior
    hypothesis: a regressor on the feature difference of a pair predicts its transfer gain better than the target's features alone (paper 4.1)
    kind: beats_baseline
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior, scratch_only, class_bit]
    metric: spearman
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-beats-class-bit
    hypothesis: the 13 morphology features of a held-out body predict its few-shot transfer gain better than the arm/not-arm bit (paper 4.2)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: random_forest, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-beats-class-bit-seed1
    seed: 1
    hypothesis: the 13 morphology features of a held-out body predict its few-shot transfer gain better than the arm/not-arm bit (paper 4.2; random-forest seed 1, and bootstrap seed 1; the report gives the oracle over five forest seeds)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: random_forest, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-beats-class-bit-seed2
    seed: 2
    hypothesis: the 13 morphology features of a held-out body predict its few-shot transfer gain better than the arm/not-arm bit (paper 4.2; random-forest seed 2, and bootstrap seed 2; the report gives the oracle over five forest seeds)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: random_forest, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-beats-class-bit-seed3
    seed: 3
    hypothesis: the 13 morphology features of a held-out body predict its few-shot transfer gain better than the arm/not-arm bit (paper 4.2; random-forest seed 3, and bootstrap seed 3; the report gives the oracle over five forest seeds)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: random_forest, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-beats-class-bit-seed4
    seed: 4
    hypothesis: the 13 morphology features of a held-out body predict its few-shot transfer gain better than the arm/not-arm bit (paper 4.2; random-forest seed 4, and bootstrap seed 4; the report gives the oracle over five forest seeds)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: random_forest, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: pairwise-law-distance
    hypothesis: morphologically closer pairs transfer better (negative Spearman of distance and transfer gain, paper 4.3)
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: sources-differ-beyond-noise
    hypothesis: within a target, transfer success varies across its sources more than binomial evaluation noise (paper 4.3)
    kind: overdispersion
    experiment: embodiment.pairwise.v1
    outcome: success_transfer
    group_by: target
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: transfer-gain-variance
    hypothesis: how transfer-gain variance splits into target, source and pair shares (paper 4.3, Figure 1b)
    kind: variance_components
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    factors: [target, source]
    expect: descriptive

  # ---- 4.1 the seven-body campaign (Table 4 row 1): 42 ordered pairs of ur5e, ur10e,
  # panda, go2, anymal_c, spot, g1, three seeds each (embodiment.campaign.v1)
  - name: campaign-distance-beats-target-prior
    hypothesis: a ridge regressor on the feature difference of a pair, leave-one-pair-out, predicts its transfer gain better than the same regressor on the target's features (paper 4.1, Table 4 row 1; the paper's verdict resamples the 42 pairs)
    kind: beats_baseline
    experiment: embodiment.campaign.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    scheme_exception: "the paper's own verdict resamples the 42 ordered pairs iid (paper 4.1, Table 4 row 1); the design's shared reading is campaign-distance-morphology-clusters"
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: campaign-distance-target-clusters
    hypothesis: the same comparison with the interval resampling whole targets (paper 4.1, the target-cluster sensitivity reading)
    kind: beats_baseline
    experiment: embodiment.campaign.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior]
    metric: spearman
    bootstrap: {scheme: cluster, keys: [target]}
    scheme_exception: "the paper's target-cluster sensitivity reading (paper 4.1); the design's shared reading is campaign-distance-morphology-clusters"
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: campaign-distance-morphology-clusters
    hypothesis: the same comparison with the interval resampling morphologies, one multiplicity per body shared by its source and target roles (paper 4.1, the morphology-cluster sensitivity reading)
    kind: beats_baseline
    experiment: embodiment.campaign.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior]
    metric: spearman
    bootstrap: {scheme: shared, keys: [source, target]}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: campaign-distance-seeds-as-units
    hypothesis: the same comparison with the 126 pair-seed rows counted as independent units (paper 4.1, the independent-units rule; compare its interval with campaign-distance-beats-target-prior's)
    kind: beats_baseline
    experiment: embodiment.campaign.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    scheme_exception: "the independent-units demonstration of paper 4.1 resamples the pair-seed rows iid on purpose"
    unit: [source, target, seed]
    unit_exception: "the independent-units demonstration of paper 4.1: seeds of one pair share its source and target, so these 126 rows are not independent; evaluated only to show the narrower (wrong) interval beside the 42-pair one"
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: campaign-seeds-as-units-refused
    hypothesis: the same comparison on pair-seed rows without a stated exception, which the gate must refuse (paper 4.1, the independent-units rule)
    kind: beats_baseline
    experiment: embodiment.campaign.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    unit: [source, target, seed]
    expect: refused

  # ---- 4.2 the oracle's other model classes (Table 2 notes) and the within-arm check
  - name: oracle-ridge-beats-class-bit
    hypothesis: ridge on the 13 morphology features of a held-out body predicts its transfer gain better than the arm/not-arm bit (paper 4.2, Table 2 notes)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-knn-beats-class-bit
    hypothesis: kNN on the 13 morphology features of a held-out body predicts its transfer gain better than the arm/not-arm bit (paper 4.2, Table 2 notes)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: knn, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: oracle-gbr-beats-class-bit
    hypothesis: gradient boosting on the 13 morphology features of a held-out body predicts its transfer gain better than the arm/not-arm bit (paper 4.2, Table 2 notes)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: gradient_boosting, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  # Three regressors x three feature sets over the 14 arms (paper 4.2, Table 2 "within-arm,
  # best of nine"): all 13 features; the nine scalar descriptors (no base-type one-hot);
  # and a kinematic subset chosen here (the paper does not list its sets): degrees of
  # freedom, action dimension, kinematic-chain depth, workspace volume and maximum joint
  # velocity. Decided at the Bonferroni level 1 - 0.05/9; the plain 95% interval of the
  # selected candidate (what the paper prints) is in tests.selection.unadjusted_ci.
  - name: within-arm-best-of-nine
    hypothesis: within the 14 arms, the best of nine regressor and feature-set combinations predicts a held-out arm's transfer gain, its selection accounted for (paper 4.2, Table 2)
    kind: best_of
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    where: {target_class: arm}
    metric: spearman
    direction: positive
    bootstrap: {scheme: iid, keys: []}
    candidates:
      - {label: ridge-all13, model: ridge, features: target}
      - {label: knn-all13, model: knn, features: target}
      - {label: rf-all13, model: random_forest, features: target}
      - {label: ridge-scalar9, model: ridge, features: [target.dof, target.total_mass, target.max_payload, target.action_dim, target.sensor_modalities, target.chain_depth, target.workspace_volume, target.max_joint_velocity, target.actuation_frequency]}
      - {label: knn-scalar9, model: knn, features: [target.dof, target.total_mass, target.max_payload, target.action_dim, target.sensor_modalities, target.chain_depth, target.workspace_volume, target.max_joint_velocity, target.actuation_frequency]}
      - {label: rf-scalar9, model: random_forest, features: [target.dof, target.total_mass, target.max_payload, target.action_dim, target.sensor_modalities, target.chain_depth, target.workspace_volume, target.max_joint_velocity, target.actuation_frequency]}
      - {label: ridge-kinematic5, model: ridge, features: [target.dof, target.action_dim, target.chain_depth, target.workspace_volume, target.max_joint_velocity]}
      - {label: knn-kinematic5, model: knn, features: [target.dof, target.action_dim, target.chain_depth, target.workspace_volume, target.max_joint_velocity]}
      - {label: rf-kinematic5, model: random_forest, features: [target.dof, target.action_dim, target.chain_depth, target.workspace_volume, target.max_joint_velocity]}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive

  # ---- 4.3 row 3 in full on the 812 pairs: each predictor against raw transfer gain and
  # against the pair-interaction residual, each with the crossed bootstrap
  - name: pairwise-law-class-match
    hypothesis: pairs of the same class transfer better (positive Spearman of class match and transfer gain, paper 4.3, Figure 1c)
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {covariate: class_match}
    metric: spearman
    direction: positive
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: pairwise-law-target-learnability
    hypothesis: the target's from-scratch success predicts a pair's transfer gain (Spearman nonzero, paper 4.3 and 4.8 "target trainability does not predict the gain")
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {measure: success_scratch}
    metric: spearman
    direction: nonzero
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: pairwise-residual-distance
    hypothesis: closer pairs transfer better beyond the target and source main effects (negative Spearman of distance and the pair-interaction residual, paper 4.3, Figure 1c)
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {covariate: distance}
    residualize: [target, source]
    metric: spearman
    direction: negative
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: pairwise-residual-class-match
    hypothesis: same-class pairs transfer better beyond the target and source main effects (positive Spearman of class match and the pair-interaction residual, paper 4.3, Figure 1c)
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {covariate: class_match}
    residualize: [target, source]
    metric: spearman
    direction: positive
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive

  # ---- 4.4 diversity at fixed volume (Table 4 row 4, Table 3) on embodiment.diversity.v1:
  # seven held-out bodies; controlled rows split a total source budget t over k sources,
  # uncontrolled rows give each of k sources a fixed 20 episodes
  - name: diversity-at-fixed-volume
    hypothesis: at a fixed total source budget of 60 episodes, six source bodies (10 each) give better few-shot success on a held-out body than one (60), paired by held-out body (paper 4.4, Table 4 row 4 and Table 3's T = 60 row)
    kind: contrast
    experiment: embodiment.diversity.v1
    outcome: success_fewshot
    factor: k
    levels: [6, 1]
    paired_by: [target]
    where: {design: controlled, t: 60}
    direction: greater
    volume_control: {budget: total_episodes}
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: breadth-minus-depth-t30
    hypothesis: at a total source budget of 30 episodes, six sources beat one (paper 4.4, Table 3's T = 30 row)
    kind: contrast
    experiment: embodiment.diversity.v1
    outcome: success_fewshot
    factor: k
    levels: [6, 1]
    paired_by: [target]
    where: {design: controlled, t: 30}
    direction: greater
    volume_control: {budget: total_episodes}
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: breadth-minus-depth-t120
    hypothesis: at a total source budget of 120 episodes, six sources beat one (paper 4.4, Table 3's T = 120 row)
    kind: contrast
    experiment: embodiment.diversity.v1
    outcome: success_fewshot
    factor: k
    levels: [6, 1]
    paired_by: [target]
    where: {design: controlled, t: 120}
    direction: greater
    volume_control: {budget: total_episodes}
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: uncontrolled-curve-flatness
    hypothesis: few-shot success rises with the number of source bodies k when each source brings 20 episodes, a scaling law rather than a ceiling (paper 4.4, Table 4 row 5; flat range 0.06, allowance one third)
    kind: flatness
    experiment: embodiment.diversity.v1
    outcome: success_fewshot
    x: k
    curve_by: target
    where: {design: uncontrolled}
    flat_range: 0.06
    allowance: 0.3333
    bootstrap: {scheme: iid, keys: []}
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: diversity-without-volume-control-refused
    hypothesis: six sources beat one on the uncontrolled rows, with no volume control declared; the gate must refuse it as volume-confounded (paper 4.4)
    kind: contrast
    experiment: embodiment.diversity.v1
    outcome: success_fewshot
    factor: k
    levels: [6, 1]
    paired_by: [target]
    where: {design: uncontrolled}
    direction: greater
    bootstrap: {scheme: iid, keys: []}
    expect: refused
  - name: diversity-uncontrolled-budget-refused
    hypothesis: the same contrast declaring volume control on the uncontrolled rows, whose budgets grow with k; the gate must refuse it on these data (120 against 20 episodes)
    kind: contrast
    experiment: embodiment.diversity.v1
    outcome: success_fewshot
    factor: k
    levels: [6, 1]
    paired_by: [target]
    where: {design: uncontrolled}
    direction: greater
    volume_control: {budget: total_episodes}
    bootstrap: {scheme: iid, keys: []}
    expect: refused

  # ---- 4.6 the same-body control on embodiment.samebody.v1 (ur5e, ur10e, panda, all nine
  # ordered pairs with X -> X, ten seeds, n_adapt 5). The control asks whether the assay
  # detects an exact body match, not whether the body matters across targets, so neither
  # claim takes the default morphology_varies guard.
  - name: samebody-per-seed
    hypothesis: transferring a source back to its own body gains more than transferring it to another arm, per training seed (paper 4.6; the seed as unit is the paper's disclosed exception)
    kind: contrast
    experiment: embodiment.samebody.v1
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # the paper's +0.067 (all ten seeds positive) is not reproduced: on the committed
    # rows same-body and cross-body gains have the same mean (+0.008)
    expect: fail
  - name: samebody-per-morphology
    hypothesis: the same contrast on the independent units, one difference per target body (X -> X against the two other arms into X), n = 3 (paper 4.6); no sign-flip test at n = 3 can reach p < 0.05
    kind: contrast
    experiment: embodiment.samebody.v1
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [target]
    direction: greater
    requires: []
    bootstrap: {scheme: iid, keys: []}
    expect: fail

  # ---- 4.5 locomotion (Table 4 row 6) on embodiment.locomotion.v1: the 12 ordered pairs
  # of go2, unitree_a1, unitree_go1 and anymal_c on the locomote-to-target task, three
  # seeds each; the default morphology_varies guard asks that scratch success differ
  # across the four targets (the body demonstrably matters on this task: on the committed
  # rows scratch success is 1.00 on go2, unitree_a1 and unitree_go1 and 0.33 on anymal_c).
  # The 12 pairs' interval spans 0; the 36 pair-seed rows' excludes it (the paper's
  # independent-units demonstration, reproduced).
  - name: locomotion-distance-law
    hypothesis: on a task where the body matters, morphologically closer quadruped pairs transfer better (negative Spearman of distance and transfer gain over the 12 collapsed pairs, bodies resampled in both roles; paper 4.5, Table 4 row 6)
    kind: association
    experiment: embodiment.locomotion.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive  # 4 bodies: too few levels for the shared design (issue 25)
  - name: locomotion-transfer-gain-variance
    hypothesis: whether pair-level signal in transfer gain exceeds seed noise (variance components over 12 pairs x 3 seeds, the one-way F test; paper 4.5's F(11, 24))
    kind: variance_components
    experiment: embodiment.locomotion.v1
    outcome: transfer_gain
    factors: [target, source]
    expect: descriptive
  - name: locomotion-distance-law-seeds-as-units
    hypothesis: the same association over the 36 pair-seed rows counted as independent units (paper 4.5, the independent-units demonstration; compare its interval with locomotion-distance-law's)
    kind: association
    experiment: embodiment.locomotion.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    scheme_exception: "the independent-units demonstration of paper 4.5 resamples the pair-seed rows iid on purpose"
    unit: [source, target, seed]
    unit_exception: "the independent-units demonstration of paper 4.5: the three seeds of a pair share its source and target, so these 36 rows are not independent; evaluated only to show the (wrongly) narrower interval beside the 12-pair one"
    expect: inconclusive  # 4 bodies: too few levels for the shared design (issue 25)
  - name: locomotion-seeds-as-units-refused
    hypothesis: the same association on the 36 pair-seed rows without a stated exception, which the gate must refuse (paper 4.5, the independent-units rule)
    kind: association
    experiment: embodiment.locomotion.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    unit: [source, target, seed]
    expect: refused

  # ---- 4.7 the equivariant graph policy on embodiment.graphpolicy.v1: one message-passing
  # weight set cloned on 12 of the 13 fixed-base arms, zero-shot on the 13th, three seeds.
  # The morphology_varies guard asks that zero-shot success differ across the held-out arms.
  # The paper's per-seed analysis: each seed's 13 arms are the units (the seed is fixed by
  # `where`, so one row per arm), a non-default unit stated as such. On the committed rows
  # distance does grade zero-shot success (unlike the paper's): the policy succeeds zero-shot
  # only on arms whose near twins trained (panda, franka_fr3, franka_fr3_v2, ur5e).
  - name: graph-zero-shot-mean-distance-seed0
    hypothesis: held-out arms closer to the training arms get more zero-shot success from the graph policy (negative Spearman of mean distance to the 12 training arms and zero-shot success, training seed 0, 13 arms; paper 4.7, Figure 3d)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: mean_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    where: {seed: 0}
    unit: [heldout, seed]
    unit_exception: "the paper's per-seed analysis (4.7): `where` keeps one training seed, so each unit is one held-out arm (13 independent arms), not a seed"
    requires_measure: success_zero_shot
    expect: pass
  - name: graph-zero-shot-mean-distance-seed1
    hypothesis: held-out arms closer to the training arms get more zero-shot success from the graph policy (negative Spearman of mean distance to the 12 training arms and zero-shot success, training seed 1, 13 arms; paper 4.7, Figure 3d)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: mean_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    where: {seed: 1}
    unit: [heldout, seed]
    unit_exception: "the paper's per-seed analysis (4.7): `where` keeps one training seed, so each unit is one held-out arm (13 independent arms), not a seed"
    requires_measure: success_zero_shot
    expect: pass
  - name: graph-zero-shot-mean-distance-seed2
    hypothesis: held-out arms closer to the training arms get more zero-shot success from the graph policy (negative Spearman of mean distance to the 12 training arms and zero-shot success, training seed 2, 13 arms; paper 4.7, Figure 3d)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: mean_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    where: {seed: 2}
    unit: [heldout, seed]
    unit_exception: "the paper's per-seed analysis (4.7): `where` keeps one training seed, so each unit is one held-out arm (13 independent arms), not a seed"
    requires_measure: success_zero_shot
    expect: pass
  - name: graph-zero-shot-mean-distance
    hypothesis: the same over the three-seed mean per held-out arm (13 independent units; paper 4.7)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: mean_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    requires_measure: success_zero_shot
    expect: pass
  - name: graph-zero-shot-nn-distance-seed0
    hypothesis: held-out arms closer to the training arms get more zero-shot success from the graph policy (negative Spearman of distance to the nearest training arm and zero-shot success, training seed 0, 13 arms; paper 4.7, Figure 3d)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: nn_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    where: {seed: 0}
    unit: [heldout, seed]
    unit_exception: "the paper's per-seed analysis (4.7): `where` keeps one training seed, so each unit is one held-out arm (13 independent arms), not a seed"
    requires_measure: success_zero_shot
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
  - name: graph-zero-shot-nn-distance-seed1
    hypothesis: held-out arms closer to the training arms get more zero-shot success from the graph policy (negative Spearman of distance to the nearest training arm and zero-shot success, training seed 1, 13 arms; paper 4.7, Figure 3d)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: nn_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    where: {seed: 1}
    unit: [heldout, seed]
    unit_exception: "the paper's per-seed analysis (4.7): `where` keeps one training seed, so each unit is one held-out arm (13 independent arms), not a seed"
    requires_measure: success_zero_shot
    requires: [{control: samebody-per-seed}]
    # a fail by the event test (3 events among 13 arms: the conditional permutation
    # p = 0.075, issue 25), which reads inconclusive while the control has not passed
    expect: inconclusive
  - name: graph-zero-shot-nn-distance-seed2
    hypothesis: held-out arms closer to the training arms get more zero-shot success from the graph policy (negative Spearman of distance to the nearest training arm and zero-shot success, training seed 2, 13 arms; paper 4.7, Figure 3d)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: nn_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    where: {seed: 2}
    unit: [heldout, seed]
    unit_exception: "the paper's per-seed analysis (4.7): `where` keeps one training seed, so each unit is one held-out arm (13 independent arms), not a seed"
    requires_measure: success_zero_shot
    requires: [{control: samebody-per-seed}]
    # a fail by the event test (3 events among 13 arms: the conditional permutation
    # p = 0.075, issue 25), which reads inconclusive while the control has not passed
    expect: inconclusive
  - name: graph-zero-shot-nn-distance
    hypothesis: the same over the three-seed mean per held-out arm (13 independent units; paper 4.7)
    kind: association
    experiment: embodiment.graphpolicy.v1
    outcome: success_zero_shot
    x: {covariate: nn_distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: iid, keys: []}
    requires_measure: success_zero_shot
    requires: [morphology_varies, {control: samebody-per-seed}]
    expect: inconclusive
