"""Classification of a steady response, shared by :func:`geardyn.simulate` and the sweeps.

Rules (in this order):

0. ``non-periodic`` when the response has not settled (:func:`is_settled` is False): its last
   Poincare samples repeat with some period n, but the whole kept window still drifts (a slow
   transient, e.g. at a high w_bar, where many mesh periods are little physical time).
1. ``period-n`` when the Poincare sequence (y, y') repeats after n samples
   (:func:`geardyn.analysis.periodicity.detect_period` on the last ``DETECT_WINDOW`` samples,
   tolerance relative to the response amplitude).
2. Otherwise, with a largest Lyapunov exponent ``lam`` [1/t_bar] over a kept time ``t_keep``,
   and the tolerance ``tol = max(LYAPUNOV_TOL_FLOOR, LYAPUNOV_TOL_TIME / t_keep)`` (the
   finite-time estimate of a zero exponent decays like 1/t):
   ``lam > tol``: ``chaotic``; ``|lam| <= tol``: ``quasi-periodic`` when the kept time is long
   enough for the tolerance to mean something (``tol <= QUASI_PERIODIC_MAX_TOL``), otherwise
   ``non-periodic``; ``lam < -tol``: ``non-periodic`` (contracting, but no period <=
   ``MAX_PERIOD`` found: a long period or a transient not yet over).
3. Without an exponent, the 0-1 test statistic K of the Poincare samples of y decides, given at
   least ``ZERO_ONE_MIN_SAMPLES`` samples: ``K > ZERO_ONE_THRESHOLD``: ``chaotic``, otherwise
   ``quasi-periodic``. With fewer samples K is not reported at all (:func:`zero_one_K` gives
   NaN): over a short record even a converging period-1 response gives K close to 1.
4. Without either (too few samples): ``non-periodic``.
"""

from __future__ import annotations

import math

from .periodicity import DEFAULT_MAX_PERIOD, detect_period
from .zero_one import zero_one_test

#: Poincare samples (the last ones) the period detector looks at
DETECT_WINDOW = 64
MAX_PERIOD = DEFAULT_MAX_PERIOD
#: smallest |lambda| [1/t_bar] taken as nonzero
LYAPUNOV_TOL_FLOOR = 1e-3
#: a zero exponent estimated over t_keep is typically within a few / t_keep of zero
LYAPUNOV_TOL_TIME = 10.0
ZERO_ONE_THRESHOLD = 0.5
#: a zero exponent is told from a slow transient only when the tolerance is this fine
#: (10 / t_keep <= 0.01: at least 1000 units of t_bar kept); shorter runs stay non-periodic
QUASI_PERIODIC_MAX_TOL = 0.01
#: the 0-1 test classifies, and K is reported, only with at least this many Poincare samples
#: (n_cut = N/10 >= 10 lags for the growth-rate correlation)
ZERO_ONE_MIN_SAMPLES = 100
#: an apparent period-n response is settled when the means of y and y' over the first and the
#: last half of the kept Poincare samples (each a whole number of periods) differ by at most
#: this fraction of the peak-to-peak of y and y' over the kept time (the period detector lets
#: consecutive samples differ by 1e-4 of the amplitude: a drift within it over 64 samples is
#: ~6e-3)
SETTLE_RTOL = 1e-2
#: a transient shorter than this many slowest decay times tau
#: (:func:`geardyn.numerics.linear.decay_time`) is warned about: a transient of the linear
#: system decays to e^-5 = 0.7 % in 5 tau
SETTLE_DECAY_TIMES = 5.0


def is_settled(poincare_y, poincare_y_dot, period: int, y_ptp: float, y_dot_ptp: float,
               rtol: float = SETTLE_RTOL) -> bool:
    """Whether a response whose Poincare samples repeat with period ``period`` (in the last
    samples) is steady over all of them: the means of y and y' over the first and the last
    ``L`` samples (L = the largest multiple of the period <= half the samples) differ by at
    most ``rtol`` times ``y_ptp`` and ``y_dot_ptp`` (peak-to-peak over the kept time)."""
    import numpy as np
    P = np.column_stack([np.asarray(poincare_y, float), np.asarray(poincare_y_dot, float)])
    K = P.shape[0]
    L = (K // 2 // period) * period
    if L < 1 or not np.all(np.isfinite(P)):
        return True  # too few samples to tell
    drift = np.abs(P[K - L:].mean(axis=0) - P[:L].mean(axis=0))
    floor = 1e-12 * max(1.0, float(np.max(np.abs(P))))
    scale = np.maximum(np.array([y_ptp, y_dot_ptp], dtype=float), floor)
    return bool(np.all(drift <= rtol * scale))


def settling_drift(poincare_y, period: int, y_ptp: float) -> float:
    """The change of the mean of y between the two halves of the Poincare samples (as in
    :func:`is_settled`) over ``y_ptp``, for messages."""
    import numpy as np
    Y = np.asarray(poincare_y, float)
    K = Y.size
    L = max(1, (K // 2 // period) * period)
    return float(abs(Y[K - L:].mean() - Y[:L].mean()) / max(y_ptp, 1e-300))


def transient_needed(tau: float, omega: float) -> int | None:
    """Mesh periods (T = 2 pi / w_bar) that last ``SETTLE_DECAY_TIMES`` decay times ``tau``
    [t_bar]; None when tau is infinite (an undamped mode)."""
    if not math.isfinite(tau):
        return None
    return int(math.ceil(SETTLE_DECAY_TIMES * tau * omega / (2 * math.pi)))


def response_period(poincare_y, poincare_y_dot, scale: float | None = None,
                    window: int = DETECT_WINDOW) -> int | None:
    """Period n of the Poincare sequence (y, y'), or None.

    ``scale``: response amplitude the tolerance is relative to (e.g. the larger of the
    peak-to-peak values of y and y' over the kept time history).
    """
    import numpy as np
    P = np.column_stack([np.asarray(poincare_y, float), np.asarray(poincare_y_dot, float)])
    return detect_period(P[-window:], scale=scale, max_period=MAX_PERIOD)


def lyapunov_tolerance(kept_time: float | None) -> float:
    """Tolerance on |lambda| [1/t_bar] below which the exponent counts as zero."""
    if kept_time is None or not kept_time > 0:
        return LYAPUNOV_TOL_FLOOR
    return max(LYAPUNOV_TOL_FLOOR, LYAPUNOV_TOL_TIME / kept_time)


def classify(period: int | None, lyapunov: float | None = None,
             zero_one_K: float | None = None, kept_time: float | None = None,
             samples: int | None = None, settled: bool | None = None) -> str:
    """``period-n``, ``quasi-periodic``, ``chaotic`` or ``non-periodic`` (module docstring).

    ``samples``: number of Poincare samples behind ``zero_one_K`` (the 0-1 test decides only
    with at least ``ZERO_ONE_MIN_SAMPLES``). ``settled``: the result of :func:`is_settled` for
    an apparent period ``period`` (False: ``non-periodic``)."""
    if settled is False:
        return "non-periodic"
    if period is not None:
        return f"period-{period}"
    if lyapunov is not None and math.isfinite(lyapunov):
        tol = lyapunov_tolerance(kept_time)
        if lyapunov > tol:
            return "chaotic"
        if lyapunov >= -tol and tol <= QUASI_PERIODIC_MAX_TOL:
            return "quasi-periodic"
        # contracting, or a run too short to tell a zero exponent from a slow transient
        return "non-periodic"
    if (zero_one_K is not None and math.isfinite(zero_one_K)
            and (samples is None or samples >= ZERO_ONE_MIN_SAMPLES)):
        return "chaotic" if zero_one_K > ZERO_ONE_THRESHOLD else "quasi-periodic"
    return "non-periodic"


def zero_one_K(poincare_y) -> float:
    """The 0-1 test statistic of the Poincare samples of y; NaN with fewer than
    ``ZERO_ONE_MIN_SAMPLES`` samples (see :func:`zero_one_note`)."""
    import numpy as np
    if np.asarray(poincare_y).size < ZERO_ONE_MIN_SAMPLES:
        return math.nan
    return zero_one_test(poincare_y)


def zero_one_note(samples: int) -> str | None:
    """Why :func:`zero_one_K` is not reported for ``samples`` Poincare samples (None if it is)."""
    if samples >= ZERO_ONE_MIN_SAMPLES:
        return None
    return (f"not reported: {samples} Poincare samples, the 0-1 test needs at least "
            f"{ZERO_ONE_MIN_SAMPLES} (over a short record even a periodic response can give "
            "K near 1)")


#: a contact fraction within this of 0 or 1 is taken as 0 or 1: the fractions are step counts
#: over the steps or located event times over the kept time, so "never" and "always" come back
#: as 2e-16 or 0.9999999999999998 (one step in 10^10 is below every run's resolution)
FRACTION_TOL = 1e-10

#: the impact regimes in the order of their severity
IMPACT_REGIMES = ("no-contact", "no-impact", "single-sided", "double-sided")


def impact_regime(contact_loss_fraction: float, back_contact_fraction: float) -> str:
    """``no-contact`` (the teeth never touch: an unloaded mesh in free flight), ``no-impact``
    (they never separate), ``single-sided`` (they separate but never touch the back flank), or
    ``double-sided`` (they also strike the back flank); ``failed`` for a non-finite fraction.

    The fractions are of the kept time: in the gap |y| <= b, and on the back flank y < -b; each
    within :data:`FRACTION_TOL` of 0 or 1 counts as 0 or 1 (round-off of "never" and "always").
    """
    if not (math.isfinite(contact_loss_fraction) and math.isfinite(back_contact_fraction)):
        return "failed"
    gap = contact_loss_fraction
    back = back_contact_fraction if back_contact_fraction > FRACTION_TOL else 0.0
    drive = 1.0 - gap - back
    if gap <= FRACTION_TOL:
        return "no-impact"
    if drive <= FRACTION_TOL and back <= 0.0:
        return "no-contact"  # never in contact at all: free flight, no impact
    if back > 0.0 and drive > FRACTION_TOL:
        return "double-sided"
    return "single-sided"
