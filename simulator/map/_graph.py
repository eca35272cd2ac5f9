"""The nav graph: A* paths and all-pairs walking distances between area centres."""

from __future__ import annotations

import heapq

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

# SPEC.md §2: areas players get stuck on or in, and connections through wall clips and boxes,
# which the published bot left out. The cut connections are impassable; A* paths avoid the
# stuck areas unless they start or end there, while walking distances may cross them.
STUCK_AREAS = (
    6938,
    9026,
    8251,
    8631,
    4417,
    8531,
    8753,
    8550,
    8574,
    8594,
    8600,
    8601,
    8602,
    8607,
    8966,
    8967,
    8970,
    8969,
    8968,
    3973,
    3999,
    4000,
)
CUT_CONNECTIONS = (
    (1650, 1644),
    (1650, 1683),
    (8547, 7911),
    (3743, 3745),
    (9034, 9031),
    (5241, 6714),
    (5241, 6700),
)


def walk_graph(ids: np.ndarray, connections: np.ndarray, centres: np.ndarray) -> sparse.csr_array:
    """Directed graph over area indices weighted by centre distance, without the cut connections."""
    index = {int(a): i for i, a in enumerate(ids)}
    cut = {(index[a], index[b]) for a, b in CUT_CONNECTIONS}
    keep = np.array([(a, b) not in cut for a, b in connections], dtype=bool)
    a, b = connections[keep].T
    w = np.linalg.norm(centres[a] - centres[b], axis=1)
    n = len(ids)
    return sparse.csr_array((np.maximum(w, 1e-3), (a, b)), shape=(n, n))


def geodesic_matrix(graph: sparse.csr_array) -> np.ndarray:
    """Walking distance from every area centre to every other (inf where unreachable)."""
    return csgraph.dijkstra(graph, directed=True).astype(np.float32)


def astar(
    graph: sparse.csr_array, centres: np.ndarray, start: int, goal: int, avoid: np.ndarray
) -> list[int]:
    """Shortest path of area indices from start to goal (inclusive) that enters no area marked
    in avoid (bool per area) other than the goal; [] when there is none."""
    indptr, indices, weights = graph.indptr, graph.indices, graph.data
    best = {start: 0.0}
    came: dict[int, int] = {}
    frontier = [(float(np.linalg.norm(centres[goal] - centres[start])), start)]
    done = set()
    while frontier:
        _, node = heapq.heappop(frontier)
        if node == goal:
            return _unwind(came, goal)
        if node in done:
            continue
        done.add(node)
        for k in range(indptr[node], indptr[node + 1]):
            nxt, cost = int(indices[k]), best[node] + weights[k]
            if avoid[nxt] and nxt != goal:
                continue
            if cost < best.get(nxt, np.inf):
                best[nxt], came[nxt] = cost, node
                h = float(np.linalg.norm(centres[goal] - centres[nxt]))
                heapq.heappush(frontier, (cost + h, nxt))
    return []


def _unwind(came: dict[int, int], node: int) -> list[int]:
    path = [node]
    while node in came:
        node = came[node]
        path.append(node)
    return path[::-1]
