"""Overlap of intervals: which true primitive a found one is, which motor
segment a visual one goes with.

Intervals are half-open ``(lo, hi)`` pairs of times or frames; a run of
frames ``first..last`` (inclusive) is ``(first, last + 1)``.
"""

from __future__ import annotations


def overlap(a, b) -> float:
    """The length ``a`` and ``b`` share (negative when they are apart)."""
    return min(a[1], b[1]) - max(a[0], b[0])


def frames(first: int, last: int) -> tuple[int, int]:
    """The half-open interval of frames ``first..last`` (inclusive)."""
    return first, last + 1


def most_overlapping(interval, items, span):
    """The item whose ``span(item)`` overlaps ``interval`` most, or None if
    none overlaps it at all (the first of equals)."""
    best, chosen = 0, None
    for item in items:
        shared = overlap(interval, span(item))
        if shared > best:
            best, chosen = shared, item
    return chosen
