"""How many samples a Fourier count needs: the rule that keeps the cost integral honest."""

from __future__ import annotations

from planner.exceptions import InvalidInputError

SAMPLES_PER_TERM = 8  # samples - 1 >= 8 (K + 1): 16 samples per period of cos(K pi s), and 17 at K = 1


def min_samples(terms: int) -> int:
    """Fewest samples whose Simpson grid resolves K Fourier terms: 8 (K + 1) + 1.

    The optimiser shapes the motion between samples when they are too few: with K = 60
    on 101 samples it drives the torques to zero AT them while the true effort integral
    is thousands of times larger. Measured on Example 1 (K = 1..8), the cost on the
    samples differs from the dense-grid integral by 28-100 % at 4 K + 1 samples, by
    0.4-2.5 % at 6-10 K + 1, and by at most 1.3 % (K = 1), 0.12 % (K >= 2) at this rule.
    """
    return SAMPLES_PER_TERM * (int(terms) + 1) + 1


def max_terms_for(samples: int) -> int:
    """Most Fourier terms K that ``samples`` resolve (the inverse of :func:`min_samples`)."""
    return max(-1, (int(samples) - 1) // SAMPLES_PER_TERM - 1)


def check_resolution(terms: int, samples: int) -> None:
    """InvalidInputError unless ``samples`` resolves ``terms`` (see :func:`min_samples`)."""
    need = min_samples(terms)
    if samples < need:
        raise InvalidInputError(
            f"terms K = {terms} needs samples >= {need} (8 (K + 1) + 1, or the optimiser shapes the "
            f"motion between samples and the cost integral is wrong), got samples = {samples}; "
            "raise samples or lower terms"
        )
