"""Benchmark: wall time of offline Bayesian change-point detection at n = 1e3, 1e4, 1e5 with 3 change points.

Prints the median of several runs per size and setting, and the largest per-sample deviation of
the pruned probabilities from the exact (truncation=0) ones where the exact run is affordable.
Run: python tests/bench/bench_changepoint.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from jointdep_core.changepoint import BayesianDetector, piecewise_constant

SETTINGS = (('default (truncation 1e-3)', {}), ('truncation 1e-4', {'truncation': 1e-4}),
            ('expected_length n/4', 'matched'))


def _median_seconds(detector: BayesianDetector, signal: np.ndarray, runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        detector.fit(signal)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    print(f'{"n":>7}  {"setting":<26} {"median wall":>12}  {"MAP +-2":>11}  {"max |P - exact|":>15}')
    for n, runs in ((1_000, 21), (10_000, 7), (100_000, 3)):
        truth = piecewise_constant(np.random.default_rng(n), samples=n, changes=3, min_length=n // 10)
        exact = BayesianDetector(truncation=0.0).fit(truth.signal) if n <= 10_000 else None
        for name, settings in SETTINGS:
            kwargs = {'expected_length': n / 4} if settings == 'matched' else settings
            detector = BayesianDetector(**kwargs)  # type: ignore[arg-type]
            seconds = _median_seconds(detector, truth.signal, runs)
            found = detector.predict()
            hit = found.shape == truth.change_points.shape and bool(np.all(np.abs(found - truth.change_points) <= 2))
            if exact is not None and settings != 'matched':
                error = f'{np.max(np.abs(detector.change_probability - exact.change_probability)):.1e}'
            else:
                error = '-'
            print(f'{n:>7}  {name:<26} {seconds * 1e3:>9.1f} ms  {str(hit):>11}  {error:>15}')


if __name__ == '__main__':
    main()
