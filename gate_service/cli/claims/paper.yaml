# The paper's headline claims (sections 4.1-4.3) on the embodiment producer's data.
#   gate check gate_service/cli/claims/paper.yaml --url $GATE_URL
#   (gate demo posts it by default; it ships in the package so a wheel install has it)
# Each `expect` is what the committed full data in data/ give (see data/README.md);
# CI loads those data and runs this file, so a regression in the gate or the data shows.
defaults:
  seed: 0
  n_boot: 10000
  requires: [morphology_varies]
claims:
  - name: distance-beats-target-prior
    hypothesis: a regressor on the feature difference of a pair predicts its transfer gain better than the target's features alone (paper 4.1)
    kind: beats_baseline
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    predictor: {model: ridge, features: pair_difference, cv: leave_one_unit_out}
    baselines: [target_prior, scratch_only, class_bit]
    metric: spearman
    bootstrap: {scheme: cluster, keys: [target]}
    expect: fail
  - name: oracle-beats-class-bit
    hypothesis: the 13 morphology features of a held-out body predict its few-shot transfer gain better than the arm/not-arm bit (paper 4.2)
    kind: beats_baseline
    experiment: embodiment.loo.v1
    outcome: transfer_gain
    predictor: {model: random_forest, features: target, cv: leave_one_unit_out}
    baselines: [class_bit, scratch_only, within_class]
    metric: spearman
    bootstrap: {scheme: iid, keys: []}
    expect: fail
  - name: pairwise-law-distance
    hypothesis: morphologically closer pairs transfer better (negative Spearman of distance and transfer gain, paper 4.3)
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    bootstrap: {scheme: crossed, keys: [source, target]}
    expect: fail
  - name: sources-differ-beyond-noise
    hypothesis: within a target, transfer success varies across its sources more than binomial evaluation noise (paper 4.3)
    kind: overdispersion
    experiment: embodiment.pairwise.v1
    outcome: success_transfer
    group_by: target
    expect: fail
  - name: transfer-gain-variance
    hypothesis: how transfer-gain variance splits into target, source and pair shares (paper 4.3, Figure 1b)
    kind: variance_components
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    factors: [target, source]
    expect: descriptive
