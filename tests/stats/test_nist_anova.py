"""One-way ANOVA against the NIST StRD ANOVA reference datasets.

The eleven datasets (https://www.itl.nist.gov/div898/strd/anova/anova.html)
ship with scipy's own tests (`scipy/stats/tests/data/nist_anova`); they are
read here from the installed scipy, as scipy's `test_nist` reads them:
certified values on lines 41-48, data from line 61.

Two references:

- the certified values (15 significant digits, for the decimal data as
  printed), to 1e-9 relative. SmLs07-09 ("higher difficulty") are values
  like 1000000000000.4 whose doubles carry an error of up to 6e-5 (the
  spacing of doubles at 1e12 is 1.2e-4): even exact arithmetic on those
  doubles misses the certified F by 4e-5 to 7e-5 and SS_between by up to
  1.2e-4 relative. They are held to that gap plus 1e-9: no farther from
  the certified values than exact arithmetic on the same input.
- the exact ANOVA of the doubles actually passed in, computed in rational
  arithmetic (`fractions.Fraction`). This isolates the arithmetic of the
  gate from the rounding of the input and holds every dataset, the hard
  ones included, to 1e-10.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import scipy

from gate_service.stats import homogeneity_test, one_way_anova

NIST = Path(scipy.__file__).parent / "stats" / "tests" / "data" / "nist_anova"
DATASETS = (
    "SiRstv", "SmLs01", "SmLs02", "SmLs03", "AtmWtAg", "SmLs04",
    "SmLs05", "SmLs06", "SmLs07", "SmLs08", "SmLs09",
)  # fmt: skip
HIGHER_DIFFICULTY = ("SmLs07", "SmLs08", "SmLs09")


@dataclass(frozen=True)
class Anova:
    """The quantities NIST certifies."""

    df_between: int
    df_within: int
    ss_between: float
    ss_within: float
    ms_between: float
    ms_within: float
    f: float
    r_squared: float
    residual_sd: float


@dataclass(frozen=True)
class Dataset:
    values: np.ndarray
    groups: np.ndarray
    certified: Anova


def _certified(lines: list[str]) -> Anova:
    rows = [line.split() for line in lines[40:48] if line.strip()]
    between = next(row for row in rows if row[0] == "Between")
    within = next(row for row in rows if row[0] == "Within")
    r_squared = next(row for row in rows if "R-Squared" in row)
    residual_sd = next(row for row in rows if row[:2] == ["Standard", "Deviation"])
    return Anova(
        df_between=int(between[-4]),
        df_within=int(within[-3]),
        ss_between=float(between[-3]),
        ss_within=float(within[-2]),
        ms_between=float(between[-2]),
        ms_within=float(within[-1]),
        f=float(between[-1]),
        r_squared=float(r_squared[-1]),
        residual_sd=float(residual_sd[-1]),
    )


@functools.cache
def load(name: str) -> Dataset:
    path = NIST / f"{name}.dat"
    certified = _certified(path.read_text().split("\n"))
    data = np.loadtxt(path, skiprows=60)
    return Dataset(values=data[:, 1], groups=data[:, 0].astype(int), certified=certified)


@functools.cache
def exact_anova(name: str) -> Anova:
    """The ANOVA of the stored doubles in exact rational arithmetic."""
    dataset = load(name)
    values = [Fraction(float(v)) for v in dataset.values]
    members: dict[int, list[Fraction]] = {}
    for value, group in zip(values, dataset.groups.tolist(), strict=True):
        members.setdefault(group, []).append(value)
    n, k = len(values), len(members)
    grand = sum(values, Fraction(0)) / n
    ss_between = ss_within = Fraction(0)
    for group_values in members.values():
        mean = sum(group_values, Fraction(0)) / len(group_values)
        ss_between += len(group_values) * (mean - grand) ** 2
        ss_within += sum(((v - mean) ** 2 for v in group_values), Fraction(0))
    ms_between, ms_within = ss_between / (k - 1), ss_within / (n - k)
    return Anova(
        df_between=k - 1,
        df_within=n - k,
        ss_between=float(ss_between),
        ss_within=float(ss_within),
        ms_between=float(ms_between),
        ms_within=float(ms_within),
        f=float(ms_between / ms_within),
        r_squared=float(ss_between / (ss_between + ss_within)),
        residual_sd=math.sqrt(ms_within),
    )


def gate_anova(name: str) -> Anova:
    dataset = load(name)
    result = one_way_anova(dataset.values, dataset.groups)
    ss_between, ss_within = result.ss_between, result.ss_within
    return Anova(
        df_between=result.df_between,
        df_within=result.df_within,
        ss_between=ss_between,
        ss_within=ss_within,
        ms_between=ss_between / result.df_between,
        ms_within=ss_within / result.df_within,
        f=result.statistic,
        r_squared=ss_between / (ss_between + ss_within),
        residual_sd=math.sqrt(ss_within / result.df_within),
    )


FIELDS = ("ss_between", "ss_within", "ms_between", "ms_within", "f", "r_squared", "residual_sd")


def _relative_errors(ours: Anova, reference: Anova) -> dict[str, float]:
    errors = {}
    for field in FIELDS:
        expected = getattr(reference, field)
        errors[field] = abs(getattr(ours, field) - expected) / abs(expected)
    return errors


@pytest.mark.parametrize("name", DATASETS)
def test_matches_the_certified_values(name: str) -> None:
    ours, certified = gate_anova(name), load(name).certified
    assert (ours.df_between, ours.df_within) == (certified.df_between, certified.df_within)
    errors = _relative_errors(ours, certified)
    if name in HIGHER_DIFFICULTY:
        gaps = _relative_errors(exact_anova(name), certified)
        assert all(errors[field] <= gaps[field] + 1e-9 for field in FIELDS), (errors, gaps)
    else:
        assert max(errors.values()) < 1e-9, errors


@pytest.mark.parametrize("name", DATASETS)
def test_matches_the_exact_anova_of_the_stored_doubles(name: str) -> None:
    errors = _relative_errors(gate_anova(name), exact_anova(name))
    assert max(errors.values()) < 1e-10, errors


@pytest.mark.parametrize("name", HIGHER_DIFFICULTY)
def test_the_input_rounding_bounds_the_hard_datasets(name: str) -> None:
    # why SmLs07-09 get a wider tolerance: even exact arithmetic on their
    # doubles misses the certified values by far more than 1e-9
    gaps = _relative_errors(exact_anova(name), load(name).certified)
    assert 1e-9 < gaps["f"] < 1e-4 and max(gaps.values()) < 2e-4, gaps


@pytest.mark.parametrize("name", ["SmLs09", "AtmWtAg"])
def test_homogeneity_guard_uses_the_same_anova(name: str) -> None:
    dataset = load(name)
    result = homogeneity_test(dataset.values, dataset.groups)
    assert result.method == "anova"
    assert result.statistic == pytest.approx(exact_anova(name).f, rel=1e-10)


@pytest.mark.parametrize("offset", [0.0, 1e9, -1e12])
def test_a_constant_offset_changes_nothing(offset: float) -> None:
    # values on a 1/256 grid stay exact after adding the offset, so the
    # shifted data have exactly the sums of squares of the unshifted data
    rng = np.random.default_rng(3)
    groups = np.repeat(np.arange(5), [40, 37, 52, 45, 30])
    values = np.round((rng.normal(0, 1, groups.shape[0]) + 0.3 * groups) * 256) / 256
    plain = one_way_anova(values, groups)
    shifted = one_way_anova(values + offset, groups)
    assert shifted.statistic == pytest.approx(plain.statistic, rel=1e-11)
    assert shifted.ss_between == pytest.approx(plain.ss_between, rel=1e-11)
    assert shifted.ss_within == pytest.approx(plain.ss_within, rel=1e-11)
