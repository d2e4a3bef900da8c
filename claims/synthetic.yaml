# Claims on the synthetic producer's "planted" plan:
#   gate produce synthetic --plan planted --url $GATE_URL && gate check claims/synthetic.yaml --url $GATE_URL
# Each expect is what the planted effects should give; CI runs this file against a fresh run.
defaults:
  n_boot: 2000
  seed: 0
claims:
  - name: synthetic-distance-law
    kind: association
    experiment: synthetic.pairwise.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    expect: pass
  - name: synthetic-sources-differ
    kind: overdispersion
    experiment: synthetic.pairwise.v1
    outcome: success_transfer
    group_by: target
    expect: pass
  - name: synthetic-diversity-at-fixed-budget
    kind: contrast
    experiment: synthetic.diversity.v1
    outcome: success_fewshot
    factor: k
    levels: [6, 1]
    paired_by: [heldout]
    direction: greater
    volume_control: {budget: total_episodes}
    # the planted plan holds 7 held-out bodies: interim until all 7 pairs are in, then one
    # test at alpha (without a plan, look 1 would be tested at 6 alpha / pi^2, and 7 pairs
    # cannot reach an exact sign-flip p below 0.030: docs/sequential.md)
    plan: {units: 7}
    expect: pass
  - name: synthetic-same-body
    kind: contrast
    experiment: synthetic.samebody.v1
    measures: [gain_same, gain_cross]
    direction: greater
    expect: pass
  - name: synthetic-variance
    kind: variance_components
    experiment: synthetic.pairwise.v1
    outcome: transfer_gain
    factors: [target, source]
    expect: descriptive
