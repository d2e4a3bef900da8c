"""The statistics core: pure numpy/scipy functions over independent units.

Bootstrap draws are integer weight matrices (`weights`), weighted
statistics evaluate every draw of a chunk at once (`weighted`, `ranks`),
one engine bootstraps any weight statistic (`bootstrap`) with percentile or
BCa intervals (`intervals`); tests of hypotheses (`significance`,
`overdispersion`, `variance`, `homogeneity`), power (`power`) and the
two-way additive residuals of a crossed design (`residuals`) complete it. Nothing here imports anything beyond numpy and scipy.
"""

from .bootstrap import (
    BootstrapOptions,
    BootstrapResult,
    WeightStatistic,
    bootstrap_correlation,
    bootstrap_correlation_difference,
    bootstrap_mean,
    bootstrap_p_value,
    bootstrap_paired_difference,
    bootstrap_statistic,
)
from .homogeneity import HomogeneityResult, homogeneity_test, proportion_homogeneity_test
from .intervals import (
    Interval,
    IntervalMethod,
    TInterval,
    acceleration,
    bca_interval,
    mean_t_interval,
    percentile_interval,
    t_interval,
)
from .median import MedianResult, median_power, median_test
from .overdispersion import GroupDispersion, OverdispersionResult, overdispersion_test
from .permutation import PermutationResult, permutation_correlation_test
from .power import PowerResult, minimum_detectable_correlation, minimum_detectable_mean_difference
from .ranks import TieStructure, WeightedMidranks, tie_structure, weighted_midranks
from .residuals import TwoWayResiduals, two_way_residuals
from .significance import PairedTResult, SignFlipResult, paired_t_test, sign_flip_test
from .variance import (
    AnovaResult,
    VarianceDecomposition,
    one_way_anova,
    two_way_variance_decomposition,
)
from .weighted import (
    CorrelationKind,
    CorrelationStatistic,
    MeanStatistic,
    WeightedValues,
    correlation_difference_statistic,
    correlation_statistic,
    mean_statistic,
    paired_difference_statistic,
    weighted_mean,
    weighted_pearson,
    weighted_spearman,
)
from .weights import (
    ResamplingScheme,
    SchemeKind,
    chunk_rows,
    draw_weights,
    iter_jackknife_chunks,
    iter_weight_chunks,
    make_scheme,
)

__all__ = [
    "AnovaResult",
    "MedianResult",
    "median_power",
    "median_test",
    "BootstrapOptions",
    "BootstrapResult",
    "CorrelationKind",
    "CorrelationStatistic",
    "GroupDispersion",
    "HomogeneityResult",
    "Interval",
    "IntervalMethod",
    "MeanStatistic",
    "OverdispersionResult",
    "PairedTResult",
    "PermutationResult",
    "PowerResult",
    "ResamplingScheme",
    "SchemeKind",
    "SignFlipResult",
    "TInterval",
    "TieStructure",
    "TwoWayResiduals",
    "VarianceDecomposition",
    "WeightStatistic",
    "WeightedMidranks",
    "WeightedValues",
    "acceleration",
    "bca_interval",
    "bootstrap_correlation",
    "bootstrap_correlation_difference",
    "bootstrap_mean",
    "bootstrap_p_value",
    "bootstrap_paired_difference",
    "bootstrap_statistic",
    "chunk_rows",
    "correlation_difference_statistic",
    "correlation_statistic",
    "draw_weights",
    "homogeneity_test",
    "iter_jackknife_chunks",
    "iter_weight_chunks",
    "make_scheme",
    "mean_statistic",
    "mean_t_interval",
    "minimum_detectable_correlation",
    "minimum_detectable_mean_difference",
    "one_way_anova",
    "overdispersion_test",
    "paired_difference_statistic",
    "paired_t_test",
    "percentile_interval",
    "permutation_correlation_test",
    "proportion_homogeneity_test",
    "sign_flip_test",
    "t_interval",
    "tie_structure",
    "two_way_residuals",
    "two_way_variance_decomposition",
    "weighted_mean",
    "weighted_midranks",
    "weighted_pearson",
    "weighted_spearman",
]
