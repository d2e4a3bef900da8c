# Positive controls on the class tasks (issue 22, paper 4.6): does the assay detect
# transfer when it is there? On the committed control rows in data/:
#   gate import data/embodiment.samebody.v2.csv --experiment embodiment.samebody.v2 --url $GATE_URL
#   gate check claims/controls.yaml --url $GATE_URL
# Each `expect` is what the committed rows give (data/README.md). alpha 0.01: the bar of
# issue 22 is a sign-flip p below 0.01 (and so a 99% interval excluding 0).
defaults:
  seed: 0
  n_boot: 10000
claims:
  # ---- 4.6 on the arm task (reach with gravity on, tasks/arm): ur5e, ur10e, panda, all
  # nine ordered pairs with X -> X, ten seeds, n_adapt 5. The control asks whether the
  # assay detects an exact body match, so it takes no morphology_varies guard.
  - name: samebody-arm-per-seed
    hypothesis: on the arm task, transferring a source back to its own body gains more than transferring it to another arm, per training seed (paper 4.6; the seed as unit is the paper's disclosed exception)
    kind: contrast
    experiment: embodiment.samebody.v2
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # Not met on the committed rows: same-body +0.056, cross-body +0.026, per-seed
    # bonus +0.030, 99% CI [-0.000, +0.059], exact sign-flip p = 20/1024 = 0.0195 (t 3.24),
    # 9 of 10 seeds positive (paper: +0.067, p 0.0006, 10 of 10).
    expect: fail
  # The same contrast at the gate's default level (95% interval, p < 0.05): not the bar of
  # issue 22, recorded so the distance to it is visible.
  - name: samebody-arm-per-seed-at-0.05
    hypothesis: the same per-seed same-body contrast on the arm task at alpha 0.05 (paper 4.6's seeds as units)
    kind: contrast
    experiment: embodiment.samebody.v2
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # 95% CI [+0.009, +0.050] on the committed rows, but the 10 paired differences are
    # skewed against the claimed side (g1 -0.52, beyond the small-n limit 0.30 of issue 25),
    # so the gate reads it inconclusive, not pass
    expect: inconclusive
  # ---- The arm control with the source cloned from 800 demonstrations (docs/policy.md,
  # "The source's demonstrations"): embodiment.samebody.v3, seeds 0-9, n_adapt 5.
  - name: samebody-arm-v3-per-seed
    hypothesis: on the arm task with the source cloned from 800 demonstrations, transferring a source back to its own body gains more than transferring it to another arm, per training seed (paper 4.6; the seed as unit is the paper's disclosed exception)
    kind: contrast
    experiment: embodiment.samebody.v3
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # Not met on the committed rows: same-body +0.083, cross-body +0.038, per-seed bonus
    # +0.044, 8 of 10 seeds positive, t 2.98, exact sign-flip p = 12/1024 = 0.0117
    expect: fail
  # ---- The arm control evaluated on 200 episodes, seeds 10-19 (embodiment.samebody.v4).
  - name: samebody-arm-v4-per-seed
    hypothesis: on the arm task with the source cloned from 800 demonstrations and each policy evaluated on 200 episodes, transferring a source back to its own body gains more than transferring it to another arm, per training seed (paper 4.6; the seed as unit is the paper's disclosed exception)
    kind: contrast
    experiment: embodiment.samebody.v4
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # Not met on the committed rows: same-body +0.064, cross-body +0.036, per-seed bonus
    # +0.028, 8 of 10 seeds positive, t 2.72, exact sign-flip p = 16/1024 = 0.0156
    expect: fail
  # ---- The arm control with a body/core interface 8 wide, seeds 20-29
  # (embodiment.samebody.v5).
  - name: samebody-arm-v5-per-seed
    hypothesis: on the arm task with the source cloned from 800 demonstrations, 200 evaluation episodes and an interface 8 wide, transferring a source back to its own body gains more than transferring it to another arm, per training seed (paper 4.6; the seed as unit is the paper's disclosed exception)
    kind: contrast
    experiment: embodiment.samebody.v5
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # Not met on the committed rows: same-body +0.136, cross-body +0.044, per-seed bonus
    # +0.092, 8 of 10 seeds positive, t 2.98, exact sign-flip p = 18/1024 = 0.0176
    expect: fail
  # ---- The arm control with each item the mean of four adaptation restarts, seeds 30-39
  # (embodiment.samebody.v6).
  - name: samebody-arm-v6-per-seed
    hypothesis: on the arm task at embodiment.samebody.v5's budget with each item the mean of four adaptation restarts under the one source, transferring a source back to its own body gains more than transferring it to another arm, per training seed (paper 4.6; the seed as unit is the paper's disclosed exception)
    kind: contrast
    experiment: embodiment.samebody.v6
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-arm suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # Met on the committed rows: same-body +0.126, cross-body +0.034, per-seed bonus
    # +0.091, 10 of 10 seeds positive, t 6.58, exact sign-flip p = 2/1024 = 0.0020
    expect: pass
  # ---- 4.6 on the humanoid task (stand and reach, tasks/humanoid): g1, robotis_op3,
  # fourier_n1, all nine ordered pairs with X -> X, ten seeds, n_adapt 5, the arm task's
  # transfer path (docs/policy.md). Rows: data/embodiment.samebody_humanoid.v1.csv.
  - name: samebody-humanoid-per-seed
    hypothesis: on the humanoid task, transferring a source back to its own body gains more than transferring it to another humanoid, per training seed (paper 4.6's design on the humanoid class)
    kind: contrast
    experiment: embodiment.samebody_humanoid.v1
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-humanoid suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    expect: pass
  # ---- 4.6 on the quadrupeds' locomotion task on the task-frame path (the observation's
  # 14 body-independent columns read by the trunk alone, the encoder's code 64 wide;
  # docs/policy.md "Fourth round"): anymal_c, anymal_b, unitree_go1 (chosen on scratch
  # under that path), all nine ordered pairs with X -> X, ten seeds, n_adapt 5.
  # Rows: data/embodiment.samebody_quadruped.v2.csv.
  - name: samebody-quadruped-v2-per-seed
    hypothesis: on the quadrupeds' locomotion task on the task-frame path, transferring a source back to its own body gains more than transferring it to another quadruped, per training seed (paper 4.6's design on the quadruped class)
    kind: contrast
    experiment: embodiment.samebody_quadruped.v2
    outcome: transfer_gain
    factor: same_body
    levels: [true, false]
    paired_by: [seed]
    unit: [source, target, seed]
    unit_exception: "assay sensitivity on a fixed three-quadruped suite (paper 4.6): each training seed's mean same-body gain paired with its mean cross-body gain; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    alpha: 0.01
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # Met on the committed rows: same-body -0.029, cross-body -0.151, per-seed bonus
    # +0.121, 10 of 10 seeds positive, t 5.18, exact sign-flip p = 2/1024 = 0.0020. The
    # bonus is mostly a foreign core hurting: same-body transfer beats scratch on
    # anymal_c only (docs/policy.md).
    expect: pass
  # ---- The dose-response check (issue 22 #4): each control arm X -> X with the source
  # cloned from 50, 200 or 800 demonstrations, ten seeds, n_adapt 5.
  # Rows: data/embodiment.samebody_dose.v1.csv. The check holds if the same-body gain does
  # not fall from 50 to 800 demonstrations: the claim that it falls must not pass.
  - name: samebody-dose-falls
    hypothesis: on the arm task, the same-body gain with the source pretrained on 800 demonstrations is below the gain with 50, per training seed (the dose-response check; it holds if this does not pass)
    kind: contrast
    experiment: embodiment.samebody_dose.v1
    outcome: transfer_gain
    factor: n_source
    levels: ["800", "50"]
    paired_by: [seed]
    unit: [target, n_source, seed]
    unit_exception: "assay sensitivity on the fixed three-arm control suite (paper 4.6): each training seed's mean same-body gain at one dose paired with its mean at the other; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: less
    requires: []
    bootstrap: {scheme: iid, keys: []}
    expect: fail
  - name: samebody-dose-rises
    hypothesis: on the arm task, the same-body gain with the source pretrained on 800 demonstrations exceeds the gain with 50, per training seed
    kind: contrast
    experiment: embodiment.samebody_dose.v1
    outcome: transfer_gain
    factor: n_source
    levels: ["800", "50"]
    paired_by: [seed]
    unit: [target, n_source, seed]
    unit_exception: "assay sensitivity on the fixed three-arm control suite (paper 4.6): each training seed's mean same-body gain at one dose paired with its mean at the other; the seed, not the body, is the unit, a disclosed exception scoped to the control"
    direction: greater
    requires: []
    bootstrap: {scheme: iid, keys: []}
    # On the committed rows, evaluated once (look 1 of the open-ended default, level
    # 0.0304): per-seed 800 - 50 gain +0.058, 9 of 10 seeds positive, exact p 0.0078
    expect: pass
