"""The true blocks world of the stacking cell: what the arm can do with three pads and three blocks.

Written from the task, not from the learnt model (no PDDL, no symbols), so that the demo can check
the learnt model against it: every plan must be exactly as long as the shortest here.

An arrangement says what each block stands on: a pad or another block. The two moves are the two
skills the teacher shows:
- stack B onto C: B stands on a pad, nothing stands on B or on C, and C is another block;
- unstack B onto P: B stands on a block, nothing stands on B or on pad P.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

PADS = ("pad_a", "pad_b", "pad_c")
BLOCKS = ("blk1", "blk2", "blk3")
TOWER = ("blk1", "blk2", "blk3")  # the goal, bottom to top, on whichever pad

Arrangement = tuple[tuple[str, str], ...]  # (block, what it stands on), by block


def arrangement(on: Mapping[str, str]) -> Arrangement:
    """An arrangement from block → what it stands on, checked: every block once, on a pad or a block,
    no pad or block under two blocks, no block on itself or in a cycle."""
    if sorted(on) != sorted(BLOCKS):
        raise ValueError(f"an arrangement places each of {', '.join(BLOCKS)} once, not {', '.join(sorted(on))}")
    under = list(on.values())
    if any(s not in PADS + BLOCKS for s in under) or len(set(under)) != len(under):
        raise ValueError(f"every block stands alone on a pad or a block: {dict(on)}")
    for block in on:
        seen, at = {block}, on[block]
        while at in on:
            if at in seen:
                raise ValueError(f"blocks stand on each other in a cycle: {dict(on)}")
            seen.add(at)
            at = on[at]
    return tuple(sorted(on.items()))


def moves(state: Arrangement) -> Iterator[tuple[tuple[str, str, str], Arrangement]]:
    """Each move possible in `state`, as ((skill, block, onto), the arrangement after it)."""
    on = dict(state)
    occupied = set(on.values())
    for block in BLOCKS:
        if block in occupied:
            continue  # something stands on it
        if on[block] in PADS:
            for other in BLOCKS:
                if other != block and other not in occupied:
                    yield ("stack", block, other), tuple(sorted({**on, block: other}.items()))
        else:
            for pad in PADS:
                if pad not in occupied:
                    yield ("unstack", block, pad), tuple(sorted({**on, block: pad}.items()))


def is_tower(state: Arrangement) -> bool:
    on = dict(state)
    return on[TOWER[0]] in PADS and all(on[upper] == lower for lower, upper in zip(TOWER, TOWER[1:]))


def shortest_plan(state: Arrangement) -> list[tuple[str, str, str]] | None:
    """A shortest sequence of moves from `state` to the tower, by breadth-first search (None: none)."""
    parent: dict[Arrangement, tuple[Arrangement, tuple[str, str, str]] | None] = {state: None}
    frontier = [state]
    while frontier:
        for s in frontier:
            if is_tower(s):
                path = []
                while parent[s] is not None:
                    s, move = parent[s]
                    path.append(move)
                return path[::-1]
        nxt = []
        for s in frontier:
            for move, after in moves(s):
                if after not in parent:
                    parent[after] = (s, move)
                    nxt.append(after)
        frontier = nxt
    return None


def bottom_up(state: Arrangement) -> list[tuple[str, str]]:
    """The blocks in an order that puts each one after what it stands on: (block, what it stands on)."""
    on, placed, out = dict(state), set(PADS), []
    while len(out) < len(on):
        for block in BLOCKS:
            if block not in placed and on[block] in placed:
                out.append((block, on[block]))
                placed.add(block)
    return out
