"""Order slaves for Gauss–Seidel stepping from the connection graph.

Hard edges ``a → b`` come from connections into *direct-feedthrough* inputs of ``b``: ``b``
must step after ``a`` so that it sees this step's value. A cycle of hard edges is an
algebraic loop: solved at each communication point when all its slaves can compute outputs
from inputs without stepping (FMUs), else reported with the connections in it. Soft edges (connections into
other inputs) are kept when they do not close a cycle, so sources step before consumers
where possible (that lets a Model Exchange consumer interpolate instead of extrapolate).
Ties are broken by declaration order, so the order is deterministic.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

from cosim.errors import ScenarioError

__all__ = ["gauss_seidel_order", "AlgebraicLoopError"]


class AlgebraicLoopError(ScenarioError):
    """Slaves with direct feedthrough connected in a cycle."""


def _reaches(adj: dict[str, set[str]], start: str, goal: str) -> bool:
    stack, seen = [start], {start}
    while stack:
        n = stack.pop()
        if n == goal:
            return True
        for m in adj[n]:
            if m not in seen:
                seen.add(m)
                stack.append(m)
    return False


def _strongly_connected(names: Sequence[str], adj: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm (iterative); returns components with a cycle."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on, stack, out, counter = set(), [], [], 0
    for root in names:
        if root in index:
            continue
        work = [(root, iter(sorted(adj[root], key=names.index)))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            node, it = work[-1]
            advanced = False
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on.add(nxt)
                    work.append((nxt, iter(sorted(adj[nxt], key=names.index))))
                    advanced = True
                    break
                if nxt in on:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    m = stack.pop()
                    on.discard(m)
                    comp.append(m)
                    if m == node:
                        break
                if len(comp) > 1 or node in adj[node]:
                    out.append(sorted(comp, key=names.index))
    return out


def gauss_seidel_order(
    names: Sequence[str],
    hard: Sequence[tuple[str, str, str]],
    soft: Sequence[tuple[str, str]] = (),
    solvable=None,
) -> tuple[list[str], list[tuple[list[str], list[str]]]]:
    """Order slave names.

    Parameters
    ----------
    names : sequence of str
        Slaves in declaration order.
    hard : sequence of (source, target, label)
        Required precedences; ``label`` (e.g. ``"a.y -> b.u"``) names the connection.
    soft : sequence of (source, target)
        Preferred precedences, dropped when they would close a cycle.
    solvable : callable, optional
        ``solvable(members) -> bool``: whether a cycle of hard edges through these slaves can be
        solved as an algebraic loop (default: none can).

    Returns
    -------
    order : list of str
        The members of each loop are consecutive, in declaration order.
    loops : list of (members, labels)
        The algebraic loops to solve at each communication point, with their connections.

    Raises
    ------
    AlgebraicLoopError
        When the hard edges contain a cycle that cannot be solved; the message lists its connections.
    """
    names = list(names)
    adj: dict[str, set[str]] = {n: set() for n in names}
    for a, b, _ in hard:
        adj[a].add(b)
    loops, unsolvable = [], []
    for comp in _strongly_connected(names, adj):
        members = set(comp)
        labels = [lab for a, b, lab in hard if a in members and b in members]
        (loops if solvable is not None and solvable(comp) else unsolvable).append((comp, labels))
    if unsolvable:
        parts = [f"slaves {', '.join(comp)} through {'; '.join(labels)}" for comp, labels in unsolvable]
        raise AlgebraicLoopError(
            "algebraic loop (direct feedthrough in a cycle): " + " | ".join(parts)
            + ". Break it with a slave without direct feedthrough (a delay or a filter), or declare "
            "`direct_feedthrough = false` for a slave whose outputs do not depend on this step's inputs; "
            "the master solves loops only between slaves that compute outputs from inputs without a step (FMUs)"
        )
    # order the graph with each loop condensed into one node (its first member)
    node = {n: n for n in names}
    for comp, _ in loops:
        for m in comp:
            node[m] = comp[0]
    cadj: dict[str, set[str]] = {n: set() for n in names if node[n] == n}
    for a, b, _ in hard:
        if node[a] != node[b]:
            cadj[node[a]].add(node[b])
    for a, b in soft:
        a, b = node[a], node[b]
        if a != b and b not in cadj[a] and not _reaches(cadj, b, a):
            cadj[a].add(b)
    indeg = {n: 0 for n in cadj}
    for a in cadj:
        for b in cadj[a]:
            indeg[b] += 1
    pos = {n: i for i, n in enumerate(names)}
    ready = [(pos[n], n) for n in cadj if indeg[n] == 0]
    heapq.heapify(ready)
    members = {comp[0]: comp for comp, _ in loops}
    order = []
    while ready:
        _, n = heapq.heappop(ready)
        order += members.get(n, [n])
        for m in cadj[n]:
            indeg[m] -= 1
            if indeg[m] == 0:
                heapq.heappush(ready, (pos[m], m))
    assert len(order) == len(names), "ordering left slaves out"
    return order, loops
