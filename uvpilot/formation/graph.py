"""The communication graph of a formation: who hears whom, and whether losing one member splits it.

An undirected graph on the members' names. Consensus (:mod:`.consensus`) converges when the
graph is connected, at a rate set by its algebraic connectivity lambda_2 (the second-smallest
eigenvalue of the Laplacian L = Deg - Adj; Olfati-Saber and Murray 2004, Theorem 8). A
formation that must hold its shape when any one member is lost needs a graph that stays
connected without any one vertex: a biconnected graph (Diestel, *Graph Theory*, 5th ed.,
section 3.1), checked here by removing each vertex in turn.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

__all__ = ["CommGraph"]


class CommGraph:
    """An undirected graph; ``edges`` are pairs of member names, every name in ``members``."""

    def __init__(self, members: Sequence[str], edges: Iterable[tuple[str, str]]) -> None:
        names = list(members)
        if len(set(names)) != len(names):
            raise ValueError(f"member names must be unique, got {names}")
        self.members: tuple[str, ...] = tuple(names)
        adj: dict[str, set[str]] = {n: set() for n in names}
        for a, b in edges:
            for x in (a, b):
                if x not in adj:
                    raise ValueError(f"edge ({a}, {b}) names {x!r}, which is not a member ({', '.join(names)})")
            if a == b:
                raise ValueError(f"edge ({a}, {b}) joins a member to itself")
            adj[a].add(b)
            adj[b].add(a)
        self._adj = {n: frozenset(s) for n, s in adj.items()}

    def neighbours(self, name: str) -> frozenset[str]:
        """Who ``name`` hears (and who hears it)."""
        return self._adj[name]

    @property
    def adjacency(self) -> Mapping[str, frozenset[str]]:
        return self._adj

    def without(self, name: str) -> "CommGraph":
        """The graph once ``name`` is lost."""
        if name not in self._adj:
            raise ValueError(f"{name!r} is not a member")
        rest = [n for n in self.members if n != name]
        return CommGraph(rest, ((a, b) for a in rest for b in self._adj[a] if b != name and a < b))

    def is_connected(self) -> bool:
        if not self.members:
            return True
        seen = {self.members[0]}
        todo = [self.members[0]]
        while todo:
            for m in self._adj[todo.pop()]:
                if m not in seen:
                    seen.add(m)
                    todo.append(m)
        return len(seen) == len(self.members)

    def cut_vertices(self) -> tuple[str, ...]:
        """Members whose loss disconnects the others (none: the graph is biconnected)."""
        if len(self.members) <= 2:
            return ()
        return tuple(n for n in self.members if not self.without(n).is_connected())

    def laplacian(self) -> np.ndarray:
        """L = Deg - Adj in the order of ``members``."""
        idx = {n: i for i, n in enumerate(self.members)}
        L = np.zeros((len(self.members), len(self.members)))
        for a, nb in self._adj.items():
            for b in nb:
                L[idx[a], idx[b]] = -1.0
            L[idx[a], idx[a]] = float(len(nb))
        return L

    def algebraic_connectivity(self) -> float:
        """lambda_2 of the Laplacian (0 when disconnected)."""
        if len(self.members) < 2:
            return 0.0
        return float(np.sort(np.linalg.eigvalsh(self.laplacian()))[1])

    def worst_single_loss_connectivity(self) -> float:
        """The least lambda_2 of the graph and of every graph with one member lost."""
        values = [self.algebraic_connectivity()]
        if len(self.members) > 2:
            values += [self.without(n).algebraic_connectivity() for n in self.members]
        return min(values)
