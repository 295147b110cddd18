"""Adaptive frequency models of the FBA arithmetic coder (fba.md s7 [VE] update, [VD] init_arith).

The spec's model is a descending cumulative-count table: ``cumul[j] = sum(freq[j:])``, so ``cumul[0]`` is
the total and symbol ``s`` owns ``[cumul[s + 1], cumul[s])``.  It starts uniform (``freq = 1``) and, after
each P-plane symbol, first halves every count when the total has reached ``MAX_FREQUENCY`` and then adds 1
to ``freq[s]``.

:class:`PlainModel` is a transcription of that (O(n) per update) and is the reference.
:class:`FenwickModel` keeps the same counts with a Fenwick tree over them, so the lookups and the update
cost O(log n); it produces identical cumulative counts (tested).
I-plane models are never updated by the decoder [VD], so they are represented by their size alone (an
``int``): uniform over ``n`` symbols, ``cumul[s] = n - s``.
"""

from __future__ import annotations

from .constants import MAX_FREQUENCY

__all__ = ["FenwickModel", "Model", "PlainModel", "uniform_bounds"]


def uniform_bounds(n: int, symbol: int) -> tuple[int, int]:
    """``(cumul[s + 1], cumul[s])`` of the uniform model over ``n`` symbols."""
    return n - symbol - 1, n - symbol


class PlainModel:
    """(fba.md s7 [VE] update / [VD] decode_a_symbol) The spec's cumul/freq tables, literally."""

    __slots__ = ("cumul", "freq", "n")

    def __init__(self, n: int) -> None:
        if n < 1:
            raise ValueError(f"a model needs at least one symbol, got {n}")
        self.n = n
        self.freq = [1] * n
        self.cumul = [n - j for j in range(n + 1)]

    @property
    def total(self) -> int:
        return self.cumul[0]

    def find_bounds(self, cum: int) -> tuple[int, int, int]:
        s = self.find(cum)
        return s, self.cumul[s + 1], self.cumul[s]

    def code(self, symbol: int) -> tuple[int, int]:
        bounds = self.bounds(symbol)
        self.update(symbol)
        return bounds

    def decode(self, cum: int) -> tuple[int, int, int]:
        found = self.find_bounds(cum)
        self.update(found[0])
        return found

    def bounds(self, symbol: int) -> tuple[int, int]:
        return self.cumul[symbol + 1], self.cumul[symbol]

    def find(self, cum: int) -> int:
        """The symbol s with ``cumul[s + 1] <= cum < cumul[s]`` (the decoder's linear search)."""
        k = 1
        while self.cumul[k] > cum:
            k += 1
        return k - 1

    def update(self, symbol: int) -> None:
        cumul, freq = self.cumul, self.freq
        if cumul[0] == MAX_FREQUENCY:
            total = 0
            for i in range(self.n - 1, -1, -1):
                freq[i] = (freq[i] + 1) // 2
                total += freq[i]
                cumul[i] = total
            cumul[self.n] = 0
        freq[symbol] += 1
        for i in range(symbol + 1):
            cumul[i] += 1

    def cumul_list(self) -> list[int]:
        return list(self.cumul)


_TEMPLATES: dict[int, tuple[int, ...]] = {}


def _uniform_tree(n: int) -> list[int]:
    """The Fenwick tree of n ones, padded to a power of two with a sentinel no prefix can reach."""
    template = _TEMPLATES.get(n)
    if template is None:
        size = 1 << n.bit_length()
        template = tuple([0] + [i & -i if i <= n else _SENTINEL for i in range(1, size)])
        if len(_TEMPLATES) < 4096:
            _TEMPLATES[n] = template
    return list(template)


_STEPS: dict[int, tuple[int, ...]] = {}
_SENTINEL = 1 << 40  # larger than any total, so the descent never steps past the last symbol


class FenwickModel:
    """The same counts as :class:`PlainModel`, with O(log n) bounds, search and update.

    ``tree`` is a Fenwick tree over ``freq`` (1-based, padded to a power of two with a sentinel), so
    ``sum(freq[:k])`` is a prefix query and the symbol holding a cumulative count is one descent over
    ``steps``.  Halving maps ``freq -> (freq + 1) // 2`` and rebuilds the tree (O(n), every few thousand
    updates).  The segment coders in :mod:`.arith` inline these operations on the same attributes.

    Repeats are cheap: FAP levels are mostly the same from frame to frame, so ``hit`` remembers the last
    symbol coded (-1: none) with ``hit_below = sum(freq[:hit])``.  Coding ``hit`` again needs neither a
    prefix query nor a descent (its own increments leave ``sum(freq[:hit])`` unchanged), and its tree
    increments wait in ``pend`` until the tree is needed.  So ``freq`` and ``total`` are always exact, and
    ``tree`` is exact once :meth:`flush` has run; any other symbol flushes first and becomes ``hit``.
    """

    __slots__ = ("freq", "hit", "hit_below", "n", "pend", "steps", "total", "tree")

    def __init__(self, n: int) -> None:
        if n < 1:
            raise ValueError(f"a model needs at least one symbol, got {n}")
        self.n = n
        self.total = n  # == cumul[0]
        self.freq = [1] * n
        self.tree = _uniform_tree(n)
        steps = _STEPS.get(n)
        if steps is None:
            top = 1 << (n.bit_length() - 1)
            steps = tuple(top >> k for k in range(top.bit_length()))  # top, top/2, ..., 1
            if len(_STEPS) < 4096:
                _STEPS[n] = steps  # shared: a decoder makes new models at every I plane
        self.steps = steps
        self.hit = -1
        self.hit_below = 0
        self.pend = 0

    def flush(self) -> None:
        """Apply the pending increments of ``hit`` to the tree."""
        pend = self.pend
        if pend:
            tree, n = self.tree, self.n
            i = self.hit + 1
            while i <= n:
                tree[i] += pend
                i += i & -i
            self.pend = 0

    def _prefix(self, count: int) -> int:
        """sum(freq[:count])."""
        self.flush()
        tree = self.tree
        total = 0
        i = count
        while i:
            total += tree[i]
            i &= i - 1
        return total

    def bounds(self, symbol: int) -> tuple[int, int]:
        high = self.total - self._prefix(symbol)
        return high - self.freq[symbol], high

    def find_bounds(self, cum: int) -> tuple[int, int, int]:
        """The symbol s with ``cumul[s + 1] <= cum < cumul[s]``, and those two bounds."""
        # cumul[s+1] <= cum < cumul[s]  <=>  prefix(s) < t <= prefix(s + 1) with t = total - cum.
        t = self.total - cum
        self.flush()
        tree = self.tree
        pos = below = 0
        for step in self.steps:
            width = below + tree[pos + step]
            if width < t:
                pos += step
                below = width
        high = self.total - below
        return pos, high - self.freq[pos], high

    def find(self, cum: int) -> int:
        return self.find_bounds(cum)[0]

    def code(self, symbol: int) -> tuple[int, int]:
        """The encoder's step: ``bounds(symbol)``, then ``update(symbol)``."""
        bounds = self.bounds(symbol)
        self.update(symbol)
        return bounds

    def decode(self, cum: int) -> tuple[int, int, int]:
        """The decoder's step: ``find_bounds(cum)``, then ``update`` of that symbol."""
        found = self.find_bounds(cum)
        self.update(found[0])
        return found

    def update(self, symbol: int) -> None:
        self.flush()
        self.hit = -1  # keep it simple: the next coded symbol takes the slow path once
        if self.total == MAX_FREQUENCY:
            self._halve()
        self.freq[symbol] += 1
        self.total += 1
        tree, n = self.tree, self.n
        i = symbol + 1
        while i <= n:
            tree[i] += 1
            i += i & -i

    def _halve(self) -> None:
        freq = [(f + 1) >> 1 for f in self.freq]
        self.freq = freq
        self.total = sum(freq)
        n = self.n
        tree = self.tree
        tree[1 : n + 1] = freq
        for i in range(1, n + 1):
            j = i + (i & -i)
            if j <= n:
                tree[j] += tree[i]

    def cumul_list(self) -> list[int]:
        """The spec's ``cumul`` table (for tests and inspection)."""
        out = [0] * (self.n + 1)
        running = 0
        for i in range(self.n - 1, -1, -1):
            running += self.freq[i]
            out[i] = running
        return out


Model = FenwickModel | int
"""What a segment codes a symbol with: an adaptive model, or the size of a uniform (I-plane) model."""
