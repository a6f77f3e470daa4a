"""Seeded fault injection for a datagram link: loss, duplication, reordering (no I/O)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class FaultCounters:
    lost: int = 0
    duplicated: int = 0
    reordered: int = 0


@dataclass
class LinkFaults:
    """Decide what happens to each datagram: ``process(d)`` returns the datagrams to deliver now.

    loss / dup / reorder are probabilities per datagram; a reordered datagram is held back
    and delivered right after the next one.
    """

    loss: float = 0.0
    dup: float = 0.0
    reorder: float = 0.0
    seed: int = 0
    counters: FaultCounters = field(default_factory=FaultCounters)

    def __post_init__(self) -> None:
        for name in ("loss", "dup", "reorder"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v < 1.0):
                raise ValueError(f"link fault probability --link-{name} must be in [0, 1), got {v}")
        self._rng = np.random.default_rng(self.seed)
        self._held: bytes | None = None

    @property
    def active(self) -> bool:
        return self.loss > 0.0 or self.dup > 0.0 or self.reorder > 0.0

    def process(self, datagram: bytes) -> list[bytes]:
        if not self.active:
            return [datagram]
        rng = self._rng
        out: list[bytes] = []
        if rng.random() < self.loss:
            self.counters.lost += 1
        elif self._held is None and rng.random() < self.reorder:
            self.counters.reordered += 1
            self._held = datagram
            return out
        else:
            out.append(datagram)
            if rng.random() < self.dup:
                self.counters.duplicated += 1
                out.append(datagram)
        if self._held is not None and out:
            out.append(self._held)
            self._held = None
        return out
