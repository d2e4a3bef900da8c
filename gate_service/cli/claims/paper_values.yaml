# The paper's numbers (sections 4.1-4.8, Tables 2-4) and where ours come from.
# Read by `gate report` (gate_service/cli/report/), which writes docs/reproduction.md.
#
# Each entry:
#   ref          where in the paper (section, table and row)
#   label        what the number is
#   paper        value (and ci, n, verdict, text) as the paper gives them. The paper's
#                text file lost most minus signs; they are restored from the sense of the
#                sentence (e.g. 4.1 "gap 0.383 ... [0.698, 0.123]" is -0.383 in
#                [-0.698, -0.123]); where the sign cannot be read from the sentence the
#                label says so.
#   ours         where our value comes from:
#                  {claim: NAME, field: ...}   a field of that claim's verdict (paper.yaml)
#                  {claims: [A, B], field: ...} several verdicts at once
#                  {compute: ..., experiment: E, ...} a descriptive computation on E's
#                                               unit table (report/sources.py)
#                  {not_run: REASON}           not run here, with the reason
#   agree        the rule for "agree"; every condition stated must hold:
#                  verdict: same               our verdict is the paper's
#                  value: in_interval          the paper's value lies inside our 95% interval
#                  value: within               |ours - paper| <= tolerance (or rel_tolerance x |paper|)
#                  value: in_interval_or_within  either of the two
#                  value: equal                the same count
#                  value: same_side            both on the same side of threshold
#                  n: equal                    the same number of independent units
#                  interval: zero_same         our interval contains 0 exactly when the paper's does
#                  ours_above / ours_below     our value beyond a bound
#                The tolerances used throughout: 0.05 for success rates and gains (the
#                paper prints them to 0.01-0.001; our substrate differs, see below), 0.10
#                for a correlation or a share without an interval; an interval the paper
#                gives is compared with "paper in our CI".
#                Every entry is also held to the report's own rules (report/agree.py):
#                the same verdict wherever the paper gives one (ours as evaluated); no
#                agreement across opposite signs (paper.sign_unknown: true where the
#                paper's text lost the sign); where the paper's interval excludes 0, ours
#                must too; an agreement on fail counts only when the claim's positive
#                control passed ("no verdict: control not passed"); and a number shown
#                in several entries has one status in all of them.
#   why_differs  a difference that is known or likely (printed where the entry differs)
#   digits       decimals of our value (default 3)
#   trivial      why an agreement holds by construction (printed as "agree, trivially");
#                "both near 0" and "both intervals contain 0" are found by themselves
#
# Known differences of the substrate, which most entries share: our reach task runs with
# gravity and contacts off (docs/policy.md), so from-scratch success and transfer gain
# have other levels than the paper's; our 29-body suite is this project's (Table 1's
# names, our own features and normalisation, docs/features.md); the pairwise suite has one
# seed per pair, so a pair's value carries single-seed evaluation noise.

sections:
  - title: "Table 2. Leave-one-morphology-out prediction of transfer gain (29 bodies, section 4.2)"
    note: "embodiment.loo.v1: each body held out, three seeds, collapsed to 29 units. Held-out Spearman rho of the predicted against the measured transfer gain."
    entries:
      - ref: Table 2 row 1
        label: full morphology features (random forest), held-out Spearman rho
        paper: {value: 0.762}
        ours: {claim: oracle-beats-class-bit, field: metric}
        agree: {value: within, tolerance: 0.10}
        why_differs: our held-out transfer gains are near zero in every class (mean about -0.01 for arms), so there is little for any predictor to rank; the paper's arms gain 0.39 (reach substrate with gravity and contacts off)
      - ref: Table 2 row 1
        label: "the same over five random-forest seeds (0-4; each seed is one claim, its forest and its bootstrap): the mean, and the range"
        paper: {value: 0.762}
        ours: {claims: [oracle-beats-class-bit, oracle-beats-class-bit-seed1, oracle-beats-class-bit-seed2, oracle-beats-class-bit-seed3, oracle-beats-class-bit-seed4], field: metric_range}
        agree: {value: within, tolerance: 0.10}
        why_differs: "as for seed 0; the forest's seed alone moves our held-out rho over the range shown"
      - ref: Table 2 row 1 note
        label: ridge, held-out Spearman rho
        paper: {value: 0.749}
        ours: {claim: oracle-ridge-beats-class-bit, field: metric}
        agree: {value: within, tolerance: 0.10}
        why_differs: as for the random forest
      - ref: Table 2 row 1 note
        label: kNN, held-out Spearman rho
        paper: {value: 0.731}
        ours: {claim: oracle-knn-beats-class-bit, field: metric}
        agree: {value: within, tolerance: 0.10}
        why_differs: as for the random forest
      - ref: Table 2 row 1 note
        label: gradient boosting, held-out Spearman rho
        paper: {value: 0.741}
        ours: {claim: oracle-gbr-beats-class-bit, field: metric}
        agree: {value: within, tolerance: 0.10}
        why_differs: as for the random forest
      - ref: Table 2 row 2
        label: scratch-only difficulty (random forest, same protocol), held-out Spearman rho
        paper: {value: 0.697}
        ours: {claim: oracle-beats-class-bit, field: baseline, name: scratch_only}
        agree: {value: within, tolerance: 0.10}
        why_differs: our transfer gain does not track scratch difficulty (the paper's mechanism, gain = ceiling minus scratch, needs the gains our substrate does not produce)
      - ref: Table 2 row 3
        label: "arm/not-arm class bit, held-out Spearman rho (strongest trivial baseline), scored by the gate's sign rule: a model of one two-valued feature can only orient it, so each held-out body gets the bit times the sign the model fitted without it gives the bit (predictors.oriented); the plain leave-one-out predictions of such a model order the bodies inside a class by minus their own outcomes, an artefact of the held-out unit, not information (next row)"
        paper: {value: 0.834}
        ours: {claim: oracle-beats-class-bit, field: baseline, name: class_bit}
        agree: {value: within, tolerance: 0.10}
        why_differs: in our data the arms do not gain more than the locomotors (both near zero), so the class bit ranks little
      - ref: Table 2 row 3
        label: "the class bit as a plain leave-one-out fit (the same random forest, seed 0, on the bit alone, its own out-of-fold predictions; descriptive, not the gate's decision)"
        paper: {value: 0.834}
        ours: {compute: loo_fit, experiment: embodiment.loo.v1, measure: transfer_gain, feature: target_class, equals: arm, model: random_forest, seed: 0}
        agree: {value: within, tolerance: 0.10}
        why_differs: "the plain fit's predictions inside each class fall as the held-out body's own gain rises (the artefact above), so on gains this flat it ranks against the outcome"
      - ref: Table 2 row 4
        label: within-arm, full features (random forest), Spearman rho over the 14 arms (sign restored from "vanishes or reverses")
        paper: {value: -0.19, n: 14}
        ours: {claim: oracle-beats-class-bit, field: test, path: [within_class, metric], ci_path: [within_class, ci], n_path: [within_class, n_units]}
        agree: {value: in_interval, n: equal}
        why_differs: single-seed noise at n = 14
      - ref: Table 2 row 5
        label: within-arm, best of nine regressor-feature variants (our interval is the Bonferroni one the decision uses)
        paper: {value: 0.25, ci: [-0.42, 0.81], n: 14, verdict: fail}
        ours: {claim: within-arm-best-of-nine, field: estimate}
        agree: {verdict: same, value: in_interval}
      - ref: Table 2 row 6
        label: oracle (random forest) minus class bit, gap and 95% CI
        paper: {value: -0.073, ci: [-0.244, 0.049], n: 29, verdict: fail}
        ours: {claim: oracle-beats-class-bit, field: gap, name: class_bit}
        agree: {verdict: same, value: in_interval}

  - title: "Table 3. Budget-matched breadth versus depth (section 4.4)"
    note: "embodiment.diversity.v1, controlled design: mean few-shot success over the seven held-out bodies (seed-means) in each cell of total source budget T and k source bodies; breadth minus depth is the mean paired (k = 6) - (k = 1) difference over held-out bodies. Why ours differ: on our substrate (reach, gravity and contacts off) multi-source pretraining does not move few-shot success: in the committed data each held-out body's few-shot success stays at its from-scratch level (about 0.3 on average, transfer gain about 0) in every cell, whatever T and k, so neither volume nor diversity has an effect to show."
    entries:
      - {ref: Table 3 T = 30, label: "k = 1, mean few-shot success", paper: {value: 0.436}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 30, k: 1}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: Table 3 T = 30, label: "k = 3, mean few-shot success", paper: {value: 0.377}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 30, k: 3}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: Table 3 T = 30, label: "k = 6, mean few-shot success", paper: {value: 0.426}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 30, k: 6}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: Table 3 T = 30, label: "breadth minus depth (k = 6 - k = 1), 95% CI", paper: {value: -0.010, ci: [-0.044, 0.024], n: 7, verdict: fail}, ours: {claim: breadth-minus-depth-t30, field: estimate}, agree: {verdict: same, value: in_interval}}
      - {ref: Table 3 T = 60, label: "k = 1, mean few-shot success", paper: {value: 0.510}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 60, k: 1}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above); our T = 60 cells have three seeds (Table 3 says two in each cell)"}
      - {ref: Table 3 T = 60, label: "k = 3, mean few-shot success", paper: {value: 0.480}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 60, k: 3}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above); our T = 60 cells have three seeds (Table 3 says two in each cell)"}
      - {ref: Table 3 T = 60, label: "k = 6, mean few-shot success", paper: {value: 0.486}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 60, k: 6}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above); our T = 60 cells have three seeds (Table 3 says two in each cell)"}
      - {ref: Table 3 T = 60, label: "breadth minus depth (k = 6 - k = 1), 95% CI", paper: {value: -0.024, ci: [-0.120, 0.060], n: 7, verdict: fail}, ours: {claim: diversity-at-fixed-volume, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "pretraining does not move our few-shot success (see the note above); our T = 60 cells have three seeds (Table 3 says two in each cell)"}
      - {ref: Table 3 T = 120, label: "k = 1, mean few-shot success", paper: {value: 0.521}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 120, k: 1}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: Table 3 T = 120, label: "k = 3, mean few-shot success", paper: {value: 0.480}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 120, k: 3}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: Table 3 T = 120, label: "k = 6, mean few-shot success", paper: {value: 0.459}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: controlled, t: 120, k: 6}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: Table 3 T = 120, label: "breadth minus depth (k = 6 - k = 1), 95% CI", paper: {value: -0.063, ci: [-0.149, 0.007], n: 7, verdict: fail}, ours: {claim: breadth-minus-depth-t120, field: estimate}, agree: {verdict: same, value: in_interval}}

  - title: "Table 4. The tested claims, each against its strongest baseline on independent units (section 4.8)"
    note: "Ours: the claim's decided quantity (the gap to the strongest baseline, a correlation, a paired difference or, for row 5, the number of flat curves) with its interval and unit count. Agree: the same verdict on the same number of units."
    entries:
      - ref: Table 4 row 1
        label: "distance predicts transfer (campaign, ridge on the pair difference vs target prior; gap CI)"
        paper: {ci: [-0.70, -0.12], n: 42, verdict: fail, text: "rho 0.283 vs target prior 0.579"}
        ours: {claim: campaign-distance-beats-target-prior, field: estimate}
        agree: {verdict: same, n: equal}
      - ref: Table 4 row 2
        label: "features predict gain (the oracle, random forest vs class bit; gap CI)"
        paper: {ci: [-0.24, 0.05], n: 29, verdict: fail, text: "rho 0.762 vs class bit 0.834"}
        ours: {claim: oracle-beats-class-bit, field: estimate}
        agree: {verdict: same, n: equal}
      - ref: Table 4 row 3
        label: "a pairwise transfer law exists (distance, class match, target learnability against transfer gain; the largest |rho|)"
        paper: {value: 0.061, n: 812, verdict: fail, text: "every interval contains 0"}
        ours: {claims: [pairwise-law-distance, pairwise-law-class-match, pairwise-law-target-learnability], field: max_abs_estimate}
        agree: {verdict: same, n: equal}
      - ref: Table 4 row 4
        label: "diversity is a transfer lever (k = 6 vs 1 at T = 60, volume controlled; paired difference)"
        paper: {value: -0.026, ci: [-0.09, 0.03], n: 7, verdict: fail}
        ours: {claim: diversity-at-fixed-volume, field: estimate}
        agree: {verdict: same, n: equal}
      - ref: Table 4 row 5
        label: "the uncontrolled curve is a law (flatness: curves flat at range < 0.06, allowance one third)"
        paper: {value: 4, n: 7, verdict: fail, text: "4/7 flat"}
        ours: {claim: uncontrolled-curve-flatness, field: test, path: [flatness, n_flat], n_path: [flatness, n_curves]}
        digits: 0
        agree: {verdict: same, n: equal}
      - ref: Table 4 row 6
        label: distance predicts locomotion transfer (section 4.5)
        paper: {value: 0.354, ci: [-0.31, 0.82], n: 12, verdict: fail}
        ours: {claim: locomotion-distance-law, field: estimate}
        agree: {verdict: same, n: equal}

  - title: "Section 4.1. Morphology distance does not beat the trivial target prior (the seven-body campaign)"
    note: "embodiment.campaign.v1: all 42 ordered pairs of ur5e, ur10e, panda, go2, anymal_c, spot, g1, three seeds each (126 rows, 42 units). The paper does not name its seven bodies."
    entries:
      - ref: "4.1 para 1"
        label: distance regressor (feature difference, leave-one-pair-out), Spearman rho
        paper: {value: 0.283}
        ours: {claim: campaign-distance-beats-target-prior, field: metric}
        agree: {value: within, tolerance: 0.10}
        why_differs: "our seven bodies are our choice (the paper does not list them) and our substrate differs (gravity and contacts off)"
      - ref: "4.1 para 1"
        label: target-only prior, Spearman rho
        paper: {value: 0.579}
        ours: {claim: campaign-distance-beats-target-prior, field: baseline, name: target_prior}
        agree: {value: within, tolerance: 0.10}
        why_differs: "our seven bodies and substrate differ from the paper's"
      - ref: "4.1 para 1"
        label: gap (distance minus prior), pairs resampled, 95% CI
        paper: {value: -0.383, ci: [-0.698, -0.123], n: 42, verdict: fail}
        ours: {claim: campaign-distance-beats-target-prior, field: estimate}
        agree: {verdict: same, value: in_interval, n: equal}
        why_differs: "our seven bodies and substrate differ from the paper's"
      - ref: "4.1 para 1"
        label: the same interval from an independent bootstrap implementation
        paper: {ci: [-0.685, -0.115]}
        ours: {not_run: "no second bootstrap implementation is run for this report (the gate's own is checked against scipy.stats.bootstrap and against directly expanded resamples in tests/stats)"}
        agree: {}
      - ref: "4.1 para 2"
        label: gap, target-cluster bootstrap, 95% CI
        paper: {ci: [-0.678, 0.022], verdict: fail}
        ours: {claim: campaign-distance-target-clusters, field: estimate}
        agree: {verdict: same, interval: zero_same}
      - ref: "4.1 para 2"
        label: gap, morphology-cluster bootstrap (one multiplicity per body in both roles), 95% CI
        paper: {ci: [-1.055, 0.348], verdict: fail}
        ours: {claim: campaign-distance-morphology-clusters, field: estimate}
        agree: {verdict: same, interval: zero_same}
      - ref: "4.1 para 2"
        label: seeds counted as units (the 126 pair-seed rows, evaluated under a stated unit_exception)
        paper: {n: 126, verdict: fail}
        ours: {claim: campaign-distance-seeds-as-units, field: estimate}
        agree: {verdict: same, n: equal}
      - ref: "4.1 para 2"
        label: seeds as units without a stated exception (the independent-units rule; the paper states the rule, the gate refuses)
        trivial: "the gate's own rule: a unit other than the experiment's needs a stated exception"
        paper: {verdict: refused}
        ours: {claim: campaign-seeds-as-units-refused, field: verdict}
        agree: {verdict: same}
      - ref: "4.1 para 2"
        label: "collapsing to the 42 pairs widens the interval (width ratio, 42 pairs over 126 rows)"
        trivial: "expected by construction: a third as many units, each a mean of three seeds"
        paper: {text: "wider; verdict unchanged"}
        ours: {claims: [campaign-distance-beats-target-prior, campaign-distance-seeds-as-units], field: ci_width_ratio}
        agree: {ours_above: 1.0}

  - title: "Section 4.2. The transferability oracle predicts robot class, not morphology"
    note: "embodiment.loo.v1 (29 units); the class means are descriptive means over the held-out bodies of each class. Table 2's numbers are in its own table above."
    entries:
      - ref: "4.2 para 2"
        label: arms, mean from-scratch success
        paper: {value: 0.12}
        ours: {compute: mean, experiment: embodiment.loo.v1, measure: success_scratch, where: {target_class: arm}}
        agree: {value: within, tolerance: 0.05}
        why_differs: "our reach task runs with gravity and contacts off: arms' from-scratch success is not a 0.12 floor"
      - ref: "4.2 para 2"
        label: arms, mean transfer gain
        paper: {value: 0.39}
        ours: {compute: mean, experiment: embodiment.loo.v1, measure: transfer_gain, where: {target_class: arm}}
        agree: {value: within, tolerance: 0.05}
        why_differs: "the shared conditioned core does not lift our arms (reach substrate, gravity and contacts off)"
      - ref: "4.2 para 2"
        label: locomotors (quadrupeds and humanoids), mean from-scratch success
        paper: {value: 0.62}
        ours: {compute: mean, experiment: embodiment.loo.v1, measure: success_scratch, where: {target_class: [quadruped, humanoid]}}
        agree: {value: within, tolerance: 0.05}
        why_differs: "reach substrate and our suite: other from-scratch levels"
      - ref: "4.2 para 2"
        label: locomotors, mean transfer gain
        paper: {value: 0.05}
        ours: {compute: mean, experiment: embodiment.loo.v1, measure: transfer_gain, where: {target_class: [quadruped, humanoid]}}
        agree: {value: within, tolerance: 0.05}
        why_differs: "reach substrate and our suite"

  - title: "Section 4.3. There is no pairwise transfer law (812 ordered pairs)"
    note: "embodiment.pairwise.v1: 812 ordered pairs, one seed each. Means and fractions are descriptive over the 812 units."
    entries:
      - {ref: "4.3 para 2", label: mean transfer gain, paper: {value: 0.0083}, digits: 4, ours: {compute: mean, experiment: embodiment.pairwise.v1, measure: transfer_gain}, agree: {value: within, tolerance: 0.01}, why_differs: "on our substrate (reach, gravity and contacts off) frozen-core transfer costs a little on average: success after transfer is below success from scratch (rows below)"}
      - {ref: "4.3 para 2", label: standard error of the mean transfer gain, paper: {value: 0.0019}, digits: 4, ours: {compute: se, experiment: embodiment.pairwise.v1, measure: transfer_gain}, agree: {value: within, tolerance: 0.002}, why_differs: "our pairs' gains spread more (single-seed noise on our substrate)"}
      - {ref: "4.3 para 2", label: median transfer gain (exactly zero), paper: {value: 0.0}, ours: {compute: median, experiment: embodiment.pairwise.v1, measure: transfer_gain}, agree: {value: within, tolerance: 0.005}, why_differs: "our gains centre below zero (transfer costs a little on our substrate), not at exactly zero"}
      - {ref: "4.3 para 2", label: fraction of pairs with gain above +0.1, paper: {value: 0.05}, ours: {compute: fraction_above, experiment: embodiment.pairwise.v1, measure: transfer_gain, threshold: 0.1}, agree: {value: within, tolerance: 0.03}, why_differs: "our pairs' gains spread more (single-seed evaluation noise at n_eval 50)"}
      - {ref: "4.3 para 2", label: pairs with gain above +0.3 (none), paper: {value: 0}, ours: {compute: count_above, experiment: embodiment.pairwise.v1, measure: transfer_gain, threshold: 0.3}, agree: {value: equal}, why_differs: "our pairs' gains spread more (single-seed evaluation noise at n_eval 50)"}
      - {ref: "4.3 para 2", label: mean success after transfer, paper: {value: 0.354}, ours: {compute: mean, experiment: embodiment.pairwise.v1, measure: success_transfer}, agree: {value: within, tolerance: 0.05}, why_differs: "our suite on the reach task (gravity and contacts off) has other success levels"}
      - {ref: "4.3 para 2", label: mean success from scratch, paper: {value: 0.346}, ours: {compute: mean, experiment: embodiment.pairwise.v1, measure: success_scratch}, agree: {value: within, tolerance: 0.05}, why_differs: "our suite on the reach task (gravity and contacts off) has other success levels"}
      - ref: "4.3 para 3"
        label: pooled variance ratio of transfer success across each target's sources (overdispersion test)
        paper: {value: 0.53, verdict: fail}
        ours: {claim: sources-differ-beyond-noise, field: estimate}
        agree: {verdict: same, value: within, tolerance: 0.2}
        why_differs: "both find no overdispersion; our sources' spread is nearer binomial noise (ratio near 1), the paper's under-dispersed"
      - ref: "4.3 para 3"
        label: median per-target variance ratio
        paper: {value: 0.09}
        ours: {claim: sources-differ-beyond-noise, field: list, path: [overdispersion, per_group], key: ratio, statistic: median}
        agree: {value: within, tolerance: 0.2}
        why_differs: "our per-target spreads are nearer binomial noise"
      - ref: "4.3 para 3"
        label: "chi-squared statistic"
        paper: {value: 413.3}
        digits: 1
        ours: {claim: sources-differ-beyond-noise, field: test, path: [overdispersion, chi2]}
        agree: {value: within, rel_tolerance: 0.25}
        why_differs: "follows the variance ratio (our spread is nearer binomial noise)"
      - ref: "4.3 para 3"
        label: "degrees of freedom (29 targets x 27)"
        trivial: "by design: 29 targets with 28 sources each"
        paper: {value: 783}
        digits: 0
        ours: {claim: sources-differ-beyond-noise, field: test, path: [overdispersion, df]}
        agree: {value: equal}
      - ref: "4.3 para 3"
        label: "p of the overdispersion test (paper: p about 1.0)"
        paper: {value: 1.0}
        ours: {claim: sources-differ-beyond-noise, field: test, path: [overdispersion, p]}
        agree: {value: same_side, threshold: 0.05}
      - ref: "4.3 para 3"
        label: targets whose variance ratio exceeds 1.5
        paper: {value: 2, n: 29}
        ours: {claim: sources-differ-beyond-noise, field: list, path: [overdispersion, per_group], key: ratio, threshold: 1.5}
        agree: {value: within, tolerance: 1}
        why_differs: "our per-target spreads are nearer binomial noise, so more targets pass 1.5 by chance"
      - {ref: "4.3 para 3, Figure 1b", label: "variance share of transfer gain: target main effect", paper: {value: 0.354}, ours: {claim: transfer-gain-variance, field: test, path: [variance_components, shares, target]}, agree: {value: within, tolerance: 0.10}, why_differs: "our targets differ more in their (scratch) level on the reach substrate"}
      - {ref: "4.3 para 3, Figure 1b", label: "variance share: source main effect", paper: {value: 0.034}, ours: {claim: transfer-gain-variance, field: test, path: [variance_components, shares, source]}, agree: {value: within, tolerance: 0.10}}
      - {ref: "4.3 para 3, Figure 1b", label: "variance share: pair interaction with single-seed noise", paper: {value: 0.612}, ours: {claim: transfer-gain-variance, field: test, path: [variance_components, shares, residual]}, agree: {value: within, tolerance: 0.10}, why_differs: "the target share is larger here, so the rest is smaller"}
      - {ref: "4.3 para 4", label: "distance against transfer gain, Spearman rho (crossed bootstrap)", paper: {value: 0.039, ci: [-0.034, 0.110], n: 812, verdict: fail}, ours: {claim: pairwise-law-distance, field: estimate}, agree: {verdict: same, value: in_interval}}
      - {ref: "4.3 para 4", label: "class match against transfer gain, Spearman rho (sign of 0.003 not readable)", paper: {value: 0.003, sign_unknown: true, ci: [-0.058, 0.083], n: 812, verdict: fail}, ours: {claim: pairwise-law-class-match, field: estimate}, agree: {verdict: same, value: in_interval}}
      - {ref: "4.3 para 4", label: "target learnability (scratch success) against transfer gain, Spearman rho", paper: {value: 0.061, ci: [-0.012, 0.139], n: 812, verdict: fail}, ours: {claim: pairwise-law-target-learnability, field: estimate}, agree: {verdict: same, value: in_interval}}
      - {ref: "4.3 para 4", label: "distance against the pair-interaction residual, Spearman rho (sign not readable)", paper: {value: 0.005, sign_unknown: true, n: 812, verdict: fail}, ours: {claim: pairwise-residual-distance, field: estimate}, agree: {verdict: same, value: in_interval}}
      - {ref: "4.3 para 4", label: "class match against the pair-interaction residual, Spearman rho (sign not readable)", paper: {value: 0.039, sign_unknown: true, n: 812, verdict: fail}, ours: {claim: pairwise-residual-class-match, field: estimate}, agree: {verdict: same, value: in_interval}}

  - title: "Section 4.4. Pretraining diversity is a data-volume effect"
    note: "embodiment.diversity.v1: seven held-out bodies (ur5e, ur10e, panda, go2, anymal_c, spot, g1). Per-body and per-class changes are descriptive: (k = 6) - (k = 1) of the seed-mean few-shot success, then averaged over the bodies of a class (and, where stated, over T). Why ours differ: on our substrate (reach, gravity and contacts off) multi-source pretraining does not move few-shot success: in the committed data each held-out body's few-shot success stays at its from-scratch level (about 0.3 on average, transfer gain about 0) in every cell, whatever T and k, so neither volume nor diversity has an effect to show."
    entries:
      - {ref: "4.4 para 1", label: "uncontrolled curve, held-out panda, k = 1", paper: {value: 0.57}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: uncontrolled, target: panda, k: 1}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 1", label: "uncontrolled curve, held-out panda, k = 6", paper: {value: 0.94}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: uncontrolled, target: panda, k: 6}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 1", label: "uncontrolled curve, held-out ur10e, k = 1", paper: {value: 0.75}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: uncontrolled, target: ur10e, k: 1}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 1", label: "uncontrolled curve, held-out ur10e, k = 6", paper: {value: 0.94}, ours: {compute: mean, experiment: embodiment.diversity.v1, measure: success_fewshot, where: {design: uncontrolled, target: ur10e, k: 6}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - ref: "4.4 para 2"
        label: "change from k = 1 to k = 6 at T = 60, volume controlled (Delta), 95% CI"
        paper: {value: -0.026, ci: [-0.092, 0.034], n: 7, verdict: fail}
        ours: {claim: diversity-at-fixed-volume, field: estimate}
        agree: {verdict: same, value: in_interval, n: equal}
      - ref: "4.4 para 2"
        label: "mean Spearman of k and few-shot success over held-out bodies, T = 60 controlled (sign uncertain; read as negative beside Delta < 0)"
        paper: {value: -0.14}
        ours: {compute: mean_spearman, experiment: embodiment.diversity.v1, measure: success_fewshot, x: k, by: [target], where: {design: controlled, t: 60}}
        agree: {value: within, tolerance: 0.15}
        why_differs: "three k values per body: a per-body Spearman is -1, -0.5, 0.5 or 1, so the mean moves in large steps"
      - {ref: "4.4 para 2", label: "Delta (k = 6 - k = 1) at T = 60, go2", paper: {value: -0.013}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: go2}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, anymal_c", paper: {value: 0.007}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: anymal_c}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, spot", paper: {value: 0.013}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: spot}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, g1", paper: {value: 0.040}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: g1}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, ur5e", paper: {value: -0.173}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: ur5e}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, ur10e", paper: {value: -0.140}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: ur10e}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, panda", paper: {value: 0.087}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target: panda}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 2", label: "Delta at T = 60, mean over the three arms (descriptive)", paper: {value: -0.076}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: controlled, t: 60, target_class: arm}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - ref: "4.4 para 2"
        label: "the uncontrolled curve as a scaling law: curves flat (range < 0.06)"
        paper: {value: 4, n: 7, verdict: fail, text: "4 of 7 flat"}
        ours: {claim: uncontrolled-curve-flatness, field: test, path: [flatness, n_flat], n_path: [flatness, n_curves]}
        digits: 0
        agree: {verdict: same, value: equal}
        why_differs: "pretraining does not move our few-shot success (see the note above)"
      - ref: "4.4 para 2, Table 4 row 5"
        label: "mean range of the seven uncontrolled curves (our reading of Table 4's 'range 0.127')"
        paper: {value: 0.127}
        ours: {claim: uncontrolled-curve-flatness, field: mean_of, path: [flatness, per_curve], key: range}
        agree: {value: within, tolerance: 0.05}
        why_differs: "pretraining does not move our few-shot success (see the note above)"
      - ref: "4.4 para 2"
        label: "the guard: a diversity contrast on the uncontrolled rows without volume control"
        trivial: "the gate's own rule: a diversity contrast must declare volume control"
        paper: {verdict: refused, text: "volume confounds diversity (the paper's point; the gate refuses)"}
        ours: {claim: diversity-without-volume-control-refused, field: verdict}
        agree: {verdict: same}
      - ref: "4.4 para 2"
        label: "the guard: volume control declared on the uncontrolled rows, whose budgets grow with k (20 against 120 episodes)"
        trivial: "the gate's own rule: the compared arms must have equal budgets"
        paper: {verdict: refused, text: "not in the paper; the gate refuses an unequal budget"}
        ours: {claim: diversity-uncontrolled-budget-refused, field: verdict}
        agree: {verdict: same}
      - ref: "4.4 para 3"
        label: "breadth minus depth is never positive (the largest of T = 30, 60, 120)"
        paper: {value: -0.010}
        ours: {claims: [breadth-minus-depth-t30, diversity-at-fixed-volume, breadth-minus-depth-t120], field: max_estimate}
        agree: {ours_below: 0.0}
        why_differs: "pretraining does not move our few-shot success (see the note above)"
      - {ref: "4.4 para 3", label: "uncontrolled curve, k = 6 - k = 1, mean over the seven held-out bodies", paper: {value: 0.003}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: uncontrolled}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 3", label: "arms, budget-matched breadth minus depth, mean over the arms and T = 30, 60, 120", paper: {value: -0.099}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target, t], where: {design: controlled, target_class: arm}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 3", label: "arms, uncontrolled curve, k = 6 - k = 1", paper: {value: 0.024}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: uncontrolled, target_class: arm}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 3", label: "quadrupeds, uncontrolled curve, k = 6 - k = 1", paper: {value: 0.003}, ours: {compute: level_difference, experiment: embodiment.diversity.v1, measure: success_fewshot, factor: k, levels: [6, 1], by: [target], where: {design: uncontrolled, target_class: quadruped}}, agree: {value: within, tolerance: 0.05}, why_differs: "pretraining does not move our few-shot success (see the note above)"}
      - {ref: "4.4 para 4", label: "companion 108-policy study, conditioned vs blind, held-out Delta (p = 0.258)", paper: {value: 0.032}, ours: {not_run: "the procedurally generated quadruped families and their locomotion training are not part of this project (not in issue 11)"}, agree: {}}
      - {ref: "4.4 para 4", label: "companion study, full-range Delta (p = 0.207)", paper: {value: 0.031}, ours: {not_run: "the companion study is not part of this project (not in issue 11)"}, agree: {}}
      - {ref: "4.4 para 4", label: "companion study, 1.25x extrapolation Delta (p = 0.043; Wilcoxon p = 0.050)", paper: {value: 0.043}, ours: {not_run: "the companion study is not part of this project (not in issue 11)"}, agree: {}}
      - {ref: "4.4 para 4", label: "pre-registered confirmation, primary Delta (n = 8 paired seeds, p = 0.19)", paper: {value: -0.069}, ours: {not_run: "the companion study is not part of this project (not in issue 11)"}, agree: {}}
      - {ref: "4.4 para 4", label: "mean-reward secondaries, full range (p = 0.032) and extrapolation (+0.287, p = 0.0075)", paper: {value: 0.244}, ours: {not_run: "the companion study is not part of this project (not in issue 11)"}, agree: {}}

  - title: "Section 4.5. A morphology-dependent locomotion task confirms the pattern"
    note: "embodiment.locomotion.v1: frozen-core transfer on the locomote-to-target task (docs/locomotion.md; MuJoCo C on CPU, the MJX backend checked against it), all 12 ordered pairs of go2, unitree_a1, unitree_go1 and anymal_c, three seeds each (36 rows, 12 units), the 812-pair suite's budget and policy code. From-scratch success per body: the mean over its three sources' units (one scratch run per target and seed)."
    entries:
      - {ref: "4.5", label: "from-scratch success, go2", paper: {value: 0.19}, ours: {compute: mean, experiment: embodiment.locomotion.v1, measure: success_scratch, where: {target: go2}}, agree: {value: within, tolerance: 0.05}, why_differs: "behaviour cloning from 30 demonstrations of our trot expert walks the three Unitree bodies to every target (scratch 1.00 at every seed); anymal_c, whose expert slips and falls (0.88), clones worst (0.33); the paper's task and demonstrator are not specified enough to copy, and we did not tune ours towards its numbers"}
      - {ref: "4.5", label: "from-scratch success, a1", paper: {value: 0.26}, ours: {compute: mean, experiment: embodiment.locomotion.v1, measure: success_scratch, where: {target: unitree_a1}}, agree: {value: within, tolerance: 0.05}, why_differs: "behaviour cloning from 30 demonstrations of our trot expert walks the three Unitree bodies to every target (scratch 1.00 at every seed); anymal_c, whose expert slips and falls (0.88), clones worst (0.33); the paper's task and demonstrator are not specified enough to copy, and we did not tune ours towards its numbers"}
      - {ref: "4.5", label: "from-scratch success, go1", paper: {value: 0.43}, ours: {compute: mean, experiment: embodiment.locomotion.v1, measure: success_scratch, where: {target: unitree_go1}}, agree: {value: within, tolerance: 0.05}, why_differs: "behaviour cloning from 30 demonstrations of our trot expert walks the three Unitree bodies to every target (scratch 1.00 at every seed); anymal_c, whose expert slips and falls (0.88), clones worst (0.33); the paper's task and demonstrator are not specified enough to copy, and we did not tune ours towards its numbers"}
      - {ref: "4.5", label: "from-scratch success, anymal_c", paper: {value: 0.83}, ours: {compute: mean, experiment: embodiment.locomotion.v1, measure: success_scratch, where: {target: anymal_c}}, agree: {value: within, tolerance: 0.05}, why_differs: "behaviour cloning from 30 demonstrations of our trot expert walks the three Unitree bodies to every target (scratch 1.00 at every seed); anymal_c, whose expert slips and falls (0.88), clones worst (0.33); the paper's task and demonstrator are not specified enough to copy, and we did not tune ours towards its numbers"}
      - {ref: "4.5, Figure 3a", label: "distance against transfer gain, Spearman rho, 12 pairs", paper: {value: 0.354, ci: [-0.311, 0.818], n: 12, verdict: fail}, ours: {claim: locomotion-distance-law, field: estimate}, agree: {verdict: same, value: in_interval, n: equal}, why_differs: "transfer gain is 0 at the ceiling into the three Unitree bodies and negative into anymal_c (-0.10 to -0.34) and from anymal_c into go2 (down to -0.64); anymal_c is far from the others, so our estimate leans negative (-0.36) where the paper's leans positive"}
      - {ref: "4.5", label: "variance components over 12 pairs x 3 seeds, F(11, 24)", paper: {value: 1.66}, ours: {claim: locomotion-transfer-gain-variance, field: test, path: [anova, F]}, agree: {value: within, tolerance: 0.5}, why_differs: "the pairs into anymal_c and from anymal_c into go2 lose at every seed while the Unitree targets sit at the ceiling: pair-level signal is large against seed noise on our data"}
      - {ref: "4.5", label: "variance components, p of the F test", paper: {value: 0.145}, ours: {claim: locomotion-transfer-gain-variance, field: test, path: [anova, p]}, agree: {value: same_side, threshold: 0.05}, why_differs: "the pairs into anymal_c and from anymal_c into go2 lose at every seed while the Unitree targets sit at the ceiling: pair-level signal is large against seed noise on our data"}
      - {ref: "4.5", label: "minimum detectable |rho| at n = 12, 80% power", paper: {value: 0.73, n: 12}, ours: {claim: locomotion-distance-law, field: power}, agree: {value: within, tolerance: 0.05}, why_differs: "our minimum detectable effect comes from the bootstrap standard error of our estimate (0.256 at r = -0.36); the paper's 0.73 is the iid Fisher-z value at n = 12"}
      - {ref: "4.5", label: "the same association over the 36 pair-seed rows (under a stated unit_exception): the paper's interval excludes 0", paper: {n: 36, text: "excludes 0"}, ours: {claim: locomotion-distance-law-seeds-as-units, field: estimate}, agree: {n: equal}}
      - {ref: "4.5", label: "pair-seed rows as units without a stated exception (the independent-units rule; the gate refuses)", trivial: "the gate's own rule: a unit other than the experiment's needs a stated exception", paper: {verdict: refused}, ours: {claim: locomotion-seeds-as-units-refused, field: verdict}, agree: {verdict: same}}
      - {ref: "4.5", label: "collapsing to the 12 pairs widens the interval (width ratio, 12 pairs over 36 rows)", trivial: "expected by construction: a third as many units, each a mean of three seeds", paper: {text: "wider: excludes 0 on rows, not on pairs"}, ours: {claims: [locomotion-distance-law, locomotion-distance-law-seeds-as-units], field: ci_width_ratio}, agree: {ours_above: 1.0}}

  - title: "Section 4.6. The assay detects transfer when it is there (the same-body control)"
    note: "embodiment.samebody.v1: ur5e, ur10e, panda, all nine ordered pairs including X -> X, ten seeds (90 rows), n_adapt 5. Same- and cross-body means are over the collapsed [source, target] units; the per-morphology differences are X -> X minus the mean of the two other arms into X. Why ours differ: at n_adapt 5 our reach policies sit at the floor whether or not the source is the same body (in the committed data mean success after transfer 0.023 and from scratch 0.015 for both), so the control cannot show a same-body bonus on this substrate (gravity and contacts off)."
    entries:
      - {ref: "4.6", label: "same-body (X -> X) mean transfer gain", paper: {value: 0.121}, ours: {compute: mean, experiment: embodiment.samebody.v1, measure: transfer_gain, where: {same_body: true}}, agree: {value: within, tolerance: 0.05}, why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"}
      - {ref: "4.6", label: "cross-body mean transfer gain", paper: {value: 0.054}, ours: {compute: mean, experiment: embodiment.samebody.v1, measure: transfer_gain, where: {same_body: false}}, agree: {value: within, tolerance: 0.05}, why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"}
      - ref: "4.6"
        label: "per-seed paired difference (same minus cross), 95% CI, ten seeds as units (disclosed exception)"
        paper: {value: 0.067, n: 10, verdict: pass}
        ours: {claim: samebody-per-seed, field: estimate}
        agree: {verdict: same, value: in_interval_or_within, tolerance: 0.05, n: equal}
        why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"
      - ref: "4.6"
        label: "per-seed paired t statistic (df 9)"
        paper: {value: 5.12}
        digits: 2
        ours: {claim: samebody-per-seed, field: test, path: [t, statistic]}
        agree: {value: same_side, threshold: 2.262}
        why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"
      - ref: "4.6"
        label: "per-seed paired t test p"
        paper: {value: 0.0006}
        digits: 4
        ours: {claim: samebody-per-seed, field: test, path: [t, p]}
        agree: {value: same_side, threshold: 0.05}
        why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"
      - ref: "4.6"
        label: "seeds whose same-body mean gain exceeds their cross-body mean gain"
        paper: {value: 10, n: 10, text: "all ten seeds positive"}
        ours: {compute: replicate_difference, experiment: embodiment.samebody.v1, measure: transfer_gain, factor: same_body, levels: [true, false], statistic: positive}
        agree: {value: equal}
        why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"
      - {ref: "4.6", label: "per-morphology difference, ur5e", paper: {value: 0.011}, ours: {compute: level_difference, experiment: embodiment.samebody.v1, measure: transfer_gain, factor: same_body, levels: [true, false], by: [target], where: {target: ur5e}}, agree: {value: within, tolerance: 0.05}, why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"}
      - {ref: "4.6", label: "per-morphology difference, ur10e", paper: {value: 0.072}, ours: {compute: level_difference, experiment: embodiment.samebody.v1, measure: transfer_gain, factor: same_body, levels: [true, false], by: [target], where: {target: ur10e}}, agree: {value: within, tolerance: 0.05}, why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"}
      - {ref: "4.6", label: "per-morphology difference, panda", paper: {value: 0.119}, ours: {compute: level_difference, experiment: embodiment.samebody.v1, measure: transfer_gain, factor: same_body, levels: [true, false], by: [target], where: {target: panda}}, agree: {value: within, tolerance: 0.05}, why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"}
      - {ref: "4.6", label: "per-morphology differences that are positive", paper: {value: 3, n: 3, text: "three of three"}, ours: {compute: level_difference, experiment: embodiment.samebody.v1, measure: transfer_gain, factor: same_body, levels: [true, false], by: [target], statistic: positive}, agree: {value: equal}, why_differs: "the control sits at the floor at n_adapt 5 on our substrate (see the note above)"}
      - ref: "4.6"
        label: "the morphology-level contrast at n = 3: paired t test p (the paper's 0.16 is a t test: its three differences give t = 2.15 at df 2)"
        paper: {value: 0.16, n: 3, verdict: fail}
        ours: {claim: samebody-per-morphology, field: test, path: [t, p]}
        agree: {verdict: same, value: same_side, threshold: 0.05, n: equal}
      - ref: "4.6"
        label: "the morphology-level contrast cannot pass at n = 3: the smallest attainable exact sign-flip p"
        trivial: "by construction: 2 / 2^3 at n = 3, whatever the data"
        paper: {n: 3, text: "not stated; 2 / 2^3 = 0.25 two-sided"}
        ours: {claim: samebody-per-morphology, field: test, path: [sign_flip, min_attainable_p]}
        agree: {ours_above: 0.05}

  - title: "Section 4.7. An equivariant graph policy does not rescue distance"
    note: "embodiment.graphpolicy.v1: one message-passing weight set over the kinematic tree (policies/graph.py), cloned on 12 of the 13 fixed-base arms (the suite's arms without the wheeled stanford_tidybot), zero-shot on the 13th, three seeds (39 rows, 13 units). The per-morphology baseline has no encoder for an unseen body: exactly 0. Signs restored where the sentence gives them (the per-seed correlations are read as negative except the explicit +0.16)."
    entries:
      - {ref: "4.7", label: "zero-shot success on held-out arms, three-seed mean", paper: {value: 0.120}, ours: {compute: mean, experiment: embodiment.graphpolicy.v1, measure: success_zero_shot}, agree: {value: within, tolerance: 0.05}, why_differs: "our graph policy reaches the held-out arm's goal only where a near twin trained (the Franka family, ur5e); elsewhere zero-shot success is 0"}
      - {ref: "4.7", label: "the per-morphology baseline on an unseen arm (no encoder exists)", trivial: "0 by construction", paper: {value: 0}, ours: {compute: mean, experiment: embodiment.graphpolicy.v1, measure: success_baseline}, agree: {value: within, tolerance: 0.0}}
      - {ref: "4.7", label: "zero-shot success, seed 0 (paper per seed 0.142, 0.113, 0.104)", paper: {value: 0.142}, ours: {compute: mean, experiment: embodiment.graphpolicy.v1, measure: success_zero_shot, rows: true, where: {replicate: 0}}, agree: {value: within, tolerance: 0.05}, why_differs: "our graph policy reaches the held-out arm's goal only where a near twin trained (the Franka family, ur5e); elsewhere zero-shot success is 0"}
      - {ref: "4.7", label: "zero-shot success, seed 1 (paper per seed 0.142, 0.113, 0.104)", paper: {value: 0.113}, ours: {compute: mean, experiment: embodiment.graphpolicy.v1, measure: success_zero_shot, rows: true, where: {replicate: 1}}, agree: {value: within, tolerance: 0.05}, why_differs: "our graph policy reaches the held-out arm's goal only where a near twin trained (the Franka family, ur5e); elsewhere zero-shot success is 0"}
      - {ref: "4.7", label: "zero-shot success, seed 2 (paper per seed 0.142, 0.113, 0.104)", paper: {value: 0.104}, ours: {compute: mean, experiment: embodiment.graphpolicy.v1, measure: success_zero_shot, rows: true, where: {replicate: 2}}, agree: {value: within, tolerance: 0.05}, why_differs: "our graph policy reaches the held-out arm's goal only where a near twin trained (the Franka family, ur5e); elsewhere zero-shot success is 0"}
      - {ref: "4.7, Figure 3d", label: "zero-shot success against mean distance to the training set, Spearman rho, seed 0 (paper -0.09, -0.18, -0.44)", paper: {value: -0.09, n: 13, verdict: fail}, ours: {claim: graph-zero-shot-mean-distance-seed0, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "our zero-shot success is nonzero only on arms whose near twins are among the training arms (panda 0.20, franka_fr3 0.08, franka_fr3_v2 0.06, ur5e 0.01; 0 on the nine others), so distance ranks it"}
      - {ref: "4.7, Figure 3d", label: "zero-shot success against mean distance to the training set, Spearman rho, seed 1 (paper -0.09, -0.18, -0.44)", paper: {value: -0.18, n: 13, verdict: fail}, ours: {claim: graph-zero-shot-mean-distance-seed1, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "our zero-shot success is nonzero only on arms whose near twins are among the training arms (panda 0.20, franka_fr3 0.08, franka_fr3_v2 0.06, ur5e 0.01; 0 on the nine others), so distance ranks it"}
      - {ref: "4.7, Figure 3d", label: "zero-shot success against mean distance to the training set, Spearman rho, seed 2 (paper -0.09, -0.18, -0.44)", paper: {value: -0.44, n: 13, verdict: fail}, ours: {claim: graph-zero-shot-mean-distance-seed2, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "our zero-shot success is nonzero only on arms whose near twins are among the training arms (panda 0.20, franka_fr3 0.08, franka_fr3_v2 0.06, ur5e 0.01; 0 on the nine others), so distance ranks it"}
      - {ref: "4.7, Figure 3d", label: "against nearest-neighbour distance, seed 0 (paper -0.08, +0.16, -0.34)", paper: {value: -0.08, n: 13, verdict: fail}, ours: {claim: graph-zero-shot-nn-distance-seed0, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "our zero-shot success is nonzero only on arms whose near twins are among the training arms (panda 0.20, franka_fr3 0.08, franka_fr3_v2 0.06, ur5e 0.01; 0 on the nine others), so distance ranks it"}
      - {ref: "4.7, Figure 3d", label: "against nearest-neighbour distance, seed 1 (paper -0.08, +0.16, -0.34)", paper: {value: 0.16, n: 13, verdict: fail}, ours: {claim: graph-zero-shot-nn-distance-seed1, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "our zero-shot success is nonzero only on arms whose near twins are among the training arms (panda 0.20, franka_fr3 0.08, franka_fr3_v2 0.06, ur5e 0.01; 0 on the nine others), so distance ranks it"}
      - {ref: "4.7, Figure 3d", label: "against nearest-neighbour distance, seed 2 (paper -0.08, +0.16, -0.34)", paper: {value: -0.34, n: 13, verdict: fail}, ours: {claim: graph-zero-shot-nn-distance-seed2, field: estimate}, agree: {verdict: same, value: in_interval}, why_differs: "our zero-shot success is nonzero only on arms whose near twins are among the training arms (panda 0.20, franka_fr3 0.08, franka_fr3_v2 0.06, ur5e 0.01; 0 on the nine others), so distance ranks it"}
      - {ref: "4.7", label: "minimum detectable |rho| at n = 13 arms, 80% power", paper: {value: 0.7, n: 13}, ours: {claim: graph-zero-shot-mean-distance-seed0, field: power}, agree: {value: within, tolerance: 0.05}}
