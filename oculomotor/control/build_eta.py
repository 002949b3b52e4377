"""How long the explicit laws still being built will take: the estimate on the build's bar.

A count of laws cannot say it: the laws of one build differ 100-fold in cost (28 regions for a
saccade law of horizon 1, 2294 for horizon 3), and an estimate from the laws done was 12x off
a quarter of the way (278 s said, 22 s taken). Nor can a region count alone: the solver finds
most of a law's regions early and spends its last third clearing the facet pieces left
(measured on the default tuning: 33-50 % of the regions at 25 % of a law's time, 86-96 % at
75 %), and curves fitted to a law's regions over time were off 2-5x even half-way.

What the estimate is made of (:class:`BuildEstimate`):

* **Each law's expected cost**, a prior: its regions (:data:`PRIOR_REGIONS`, counted on the
  default tuning; a horizon beyond the table grows 7x per step) times a cost per region of its
  kind (:data:`SECONDS_PER_REGION`, the build and its point-location tree, measured on one
  quiet core). Only the ratios between laws matter: the speed comes from the build itself.
* **What the build says as it goes** (the workers' reports): the regions each law has found
  and whether it is past its regions into its tree. A running law's share done is read from
  its share of its expected regions through the measured shape above (``x = 1 - sqrt(1 -
  r)``: regions come fast first); a law that outgrows its prior is made larger; a law whose
  regions are done gives its true count, and the laws not begun are scaled by how far the
  finished ones were from their priors.
* **The speed, learned**: the work done per second a process has been busy.
* **The processes**: the work left is laid out on them as the pool will run it (the running
  laws where they are, then the others in the pool's order on the first free process), and
  the estimate is when the last ends: a build's tail on one process is not spread over two.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

# Regions of each law of the default tuning (``oculomotor compile``): saccade laws by horizon,
# the pursuit law by its horizon.
PRIOR_REGIONS = {
    "saccade": {1: 28, 2: 348, 3: 2294, 4: 15_000},
    "pursuit": {1: 100, 2: 1900, 3: 34_908},
    "fallback": {1: 28, 2: 348, 3: 2294, 4: 15_000},
}
GROWTH_PER_HORIZON = 7.0  # beyond the table
# Seconds per region on one quiet core, build then tree (default tuning: the pursuit law 8.1 s
# + 3.5 s for 1900 regions; a saccade law of horizon 3 17-22 s + 6-9 s for 2294; on 2 busy
# cores 35 + 5 s and 85-99 + 20 s: the pursuit's regions cost 0.4-0.5 of a saccade's).
SECONDS_PER_REGION = {"pursuit": 5.5e-3, "saccade": 11.5e-3, "fallback": 11.5e-3}
TREE_SHARE = 0.2  # the tree's part of a law (measured 0.12-0.34)
OUTGROWN = 0.95  # a law past this share of its expected regions is taken as larger


def prior_regions(kind: str, horizon: int) -> float:
    """The regions a law of ``kind`` and ``horizon`` is expected to have."""
    table = PRIOR_REGIONS[kind]
    if horizon in table:
        return float(table[horizon])
    top = max(table)
    return float(table[top]) * GROWTH_PER_HORIZON ** (horizon - top)


@dataclass
class _Law:
    label: str
    kind: str
    prior: float  # regions expected before the build says anything
    expected: float  # regions expected now
    found: int = 0
    started_s: float | None = None
    tree_from_s: float | None = None  # when its regions were done
    ended_s: float | None = None

    def cost(self) -> float:
        """Its whole cost, in seconds of a quiet core."""
        return self.expected * SECONDS_PER_REGION[self.kind]

    def share_done(self, now: float, speed: float) -> float:
        """The share of its cost done at ``now`` (``speed``: work per busy second)."""
        if self.ended_s is not None:
            return 1.0
        if self.started_s is None:
            return 0.0
        build = 1.0 - TREE_SHARE
        if self.tree_from_s is None:
            r = min(self.found / self.expected, 1.0)
            return build * (1.0 - math.sqrt(1.0 - r))
        tree_s = TREE_SHARE * self.cost() / max(speed, 1e-12)
        return build + TREE_SHARE * min((now - self.tree_from_s) / tree_s, 0.99)


@dataclass
class BuildEstimate:
    """The seconds left of a build of ``laws`` (``(label, kind, horizon)``, in the order the
    pool starts them) on ``processes`` processes; fed by :meth:`report` and :meth:`ended`.
    ``clock``: seconds (``time.monotonic``)."""

    laws: Sequence[tuple[str, str, int]]
    processes: int
    clock: Callable[[], float]
    _laws: dict[str, _Law] = field(init=False)

    def __post_init__(self) -> None:
        self._laws = {}
        for label, kind, horizon in self.laws:
            prior = prior_regions(kind, horizon)
            self._laws[label] = _Law(label, kind, prior, prior)

    def report(self, label: str, stage: str, regions: int) -> None:
        """A worker's report: ``stage`` ``"regions"`` (still finding them; the first report
        starts the law) or ``"tree"`` (its ``regions`` are all found, its tree is being
        built). A label not in the build is no part of the estimate (its bar must not end
        a build)."""
        law = self._laws.get(label)
        if law is None:
            return
        now = self.clock()
        if law.started_s is None:
            law.started_s = now
        law.found = max(law.found, regions)
        if stage == "tree":
            if law.tree_from_s is None:
                law.tree_from_s = now
            law.expected = max(float(law.found), 1.0)
        elif law.found > OUTGROWN * law.expected:
            law.expected = law.found / OUTGROWN

    def ended(self, label: str) -> None:
        law = self._laws.get(label)
        if law is None:
            return
        now = self.clock()
        law.started_s = now if law.started_s is None else law.started_s
        law.ended_s = now
        if law.tree_from_s is None:  # ended before its stage was heard: its count is known
            law.expected = max(float(law.found), 1.0)
            law.tree_from_s = now

    @property
    def regions_found(self) -> int:
        return sum(law.found for law in self._laws.values())

    @property
    def regions_expected(self) -> int:
        return round(sum(law.expected for law in self._scaled()))

    def _scaled(self) -> list[_Law]:
        """The laws, those not begun scaled by how far the laws whose regions are known came
        from their priors (a geometric mean)."""
        known = [law for law in self._laws.values() if law.tree_from_s is not None]
        if not known:
            return list(self._laws.values())
        factor = math.exp(sum(math.log(law.expected / law.prior) for law in known) / len(known))
        out = []
        for law in self._laws.values():
            if law.started_s is None:
                law = _Law(law.label, law.kind, law.prior, law.prior * factor)
            out.append(law)
        return out

    def seconds_left(self) -> float | None:
        """When the last law should end, from now; None until the build has said enough (a
        second of work, some regions found)."""
        now = self.clock()
        laws = self._scaled()
        busy = sum(
            (law.ended_s if law.ended_s is not None else now) - law.started_s
            for law in laws
            if law.started_s is not None
        )
        if busy < 1.0 or self.regions_found == 0:
            return None
        # the speed: work done per busy second (its tree shares use the speed: two passes)
        speed = 1.0
        for _ in range(2):
            done = sum(law.cost() * law.share_done(now, speed) for law in laws)
            speed = max(done / busy, 1e-12)
        free = sorted(
            law.cost() * (1.0 - law.share_done(now, speed)) / speed
            for law in laws
            if law.started_s is not None and law.ended_s is None
        )
        free += [0.0] * max(self.processes - len(free), 0)
        free.sort()
        for law in laws:
            if law.started_s is None:
                free[0] += law.cost() / speed
                free.sort()
        return max(free) if free else 0.0
