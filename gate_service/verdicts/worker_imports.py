"""What an evaluation worker needs, imported once by the pool's fork server (`pool.PRELOAD`).

Every worker is a fork of that server, so these imports (numpy, scipy.stats, pydantic
and the schemas, the claim evaluators, scikit-learn's tree builder that the forests
and boosting use) happen once, not once per worker, and not on a worker's first claim.
Importing this module has no other effect.
"""

from __future__ import annotations

from ..claims import ClaimRefused, evaluate_claim, predictors, trees

__all__ = ["ClaimRefused", "evaluate_claim", "predictors", "trees"]
