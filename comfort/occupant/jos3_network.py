"""JOS-3's thermal network: its 85 nodes, which of them exchange heat, and a solver that uses that.

**Nodes.** The central blood pool (node 0), then per segment, head to foot: artery, vein, the
superficial vein (limbs only), core, muscle and fat (head and pelvis only), skin: 1 + 17 x 4 +
12 + 2 x 2 = 85 nodes (Takahashi et al. 2021, section 2.1).

**Couplings.** Conduction joins the layers of a segment (artery-vein, vessel-core, core-skin or
core-muscle-fat-skin, superficial vein-skin). Blood carries heat from the arteries into every
tissue of a segment and from the tissues into its vein (and, through the arteriovenous
anastomoses of hands and feet, into the superficial veins); between segments it flows along the
vascular tree: from the central pool through the arteries of neck, trunk and shoulders to the
periphery, back through the veins (and the superficial veins of the limbs). So every coupling is
inside a segment or between a segment and its *parent* in that tree: central pool -> neck, chest,
back, pelvis, shoulders; neck -> head; shoulder -> arm -> hand; pelvis -> thigh -> leg -> foot.

**Blood flows** (:data:`FLOW_VARIABLES`): every blood-flow coupling is a sum of 40 flows, the
core, skin, muscle and fat flows of the segments and the AVA flow of one hand and one foot (an
artery carries the flows of every segment downstream of it). :class:`Network` holds, for each
coupled pair of nodes, the conductance and the combination of flows; one matrix product turns a
step's flows into every coupling.

**Implicit step.** JOS-3 steps the network by backward Euler,
``(C/dt) (T' - T) = -K T' + G (T_o - T'_skin) + Q`` with the conductances and blood flows of
``K``; the matrix ``C/dt + K + G`` is strictly diagonally dominant by rows (each diagonal is the
row's capacity term plus the sum of its couplings). Because the couplings form a tree of
segments, :meth:`Network.solve` eliminates it segment by segment from the feet and hands up to
the central pool (blocks of at most 6 x 6 per segment, no fill-in, no pivoting needed) and
substitutes back down: a few thousand operations per occupant instead of the 2 x 10^5 of a dense
85 x 85 solve, vectorised over a batch of occupants.
"""

import functools

import numpy as np

from .segments import INDEX, N_SEGMENTS, PARTS_OF_SEGMENTS, SEGMENTS
from . import jos3_parameters as P

LAYERS = ("artery", "vein", "superficial_vein", "core", "muscle", "fat", "skin")
LIMB_PARTS = ("shoulder", "arm", "hand", "thigh", "leg", "foot")
LAYERED_PARTS = ("head", "pelvis")  # with muscle and fat layers


def _layers_of(segment):
    part = PARTS_OF_SEGMENTS[INDEX[segment]]
    return [layer for layer in LAYERS
            if (layer != "superficial_vein" or part in LIMB_PARTS)
            and (layer not in ("muscle", "fat") or part in LAYERED_PARTS)]


def _node_table():
    node, k = {}, 1
    for segment in SEGMENTS:
        for layer in _layers_of(segment):
            node[segment, layer] = k
            k += 1
    return node, k


#: (segment, layer) -> node index; node 0 is the central blood pool.
NODE, N_NODES = _node_table()
CENTRAL_BLOOD = 0
SKIN = np.array([NODE[s, "skin"] for s in SEGMENTS])
CORE = np.array([NODE[s, "core"] for s in SEGMENTS])
ARTERY = np.array([NODE[s, "artery"] for s in SEGMENTS])
VEIN = np.array([NODE[s, "vein"] for s in SEGMENTS])
MUSCLE = np.array([NODE[s, "muscle"] for s in ("head", "pelvis")])
FAT = np.array([NODE[s, "fat"] for s in ("head", "pelvis")])
LAYERED = np.array([INDEX["head"], INDEX["pelvis"]])  # the segments with muscle and fat
UNLAYERED = np.array([i for i in range(N_SEGMENTS) if i not in LAYERED])

#: Parent of each segment in the vascular tree (None: the central blood pool).
PARENT = {"head": "neck", "neck": None, "chest": None, "back": None, "pelvis": None}
for _side in ("left", "right"):
    PARENT.update({f"{_side}_shoulder": None, f"{_side}_arm": f"{_side}_shoulder",
                   f"{_side}_hand": f"{_side}_arm", f"{_side}_thigh": "pelvis",
                   f"{_side}_leg": f"{_side}_thigh", f"{_side}_foot": f"{_side}_leg"})

#: The blood flows every coupling is made of: core and skin flow of each segment, the muscle and
#: fat flows of head and pelvis, the AVA flow of one hand and of one foot (L/h).
FLOW_VARIABLES = ([("core", s) for s in SEGMENTS] + [("skin", s) for s in SEGMENTS]
                  + [("muscle", "head"), ("muscle", "pelvis"), ("fat", "head"), ("fat", "pelvis"),
                     ("ava", "hand"), ("ava", "foot")])
_FLOW = {v: i for i, v in enumerate(FLOW_VARIABLES)}
N_FLOWS = len(FLOW_VARIABLES)
#: Where each kind of flow is in a (..., N_FLOWS) array of :data:`FLOW_VARIABLES`.
CORE_FLOWS, SKIN_FLOWS = slice(0, N_SEGMENTS), slice(N_SEGMENTS, 2 * N_SEGMENTS)
MUSCLE_FLOWS, FAT_FLOWS = slice(2 * N_SEGMENTS, 2 * N_SEGMENTS + 2), slice(2 * N_SEGMENTS + 2, 2 * N_SEGMENTS + 4)
AVA_FLOWS = slice(2 * N_SEGMENTS + 4, N_FLOWS)


def _flow(*names):
    """The 0/1 combination of flow variables."""
    w = np.zeros(N_FLOWS)
    for name in names:
        w[_FLOW[name]] += 1.0
    return w


def _segment_flow(segment):
    """All the tissue blood of one segment (``xbf`` of the reference code)."""
    names = [("core", segment), ("skin", segment)]
    if segment in ("head", "pelvis"):
        names += [("muscle", segment), ("fat", segment)]
    return _flow(*names)


def _downstream(segment):
    """The segment and every segment whose arteries branch off it, in the vascular tree."""
    out = [segment]
    for child, parent in PARENT.items():
        if parent == segment:
            out += _downstream(child)
    return out


def _blood_couplings():
    """``{(to_node, from_node): flow combination}`` of every blood-flow coupling (L/h)."""
    out = {}

    def add(to, frm, w):
        out[to, frm] = out.get((to, frm), 0.0) + w

    for s in SEGMENTS:
        part = PARTS_OF_SEGMENTS[INDEX[s]]
        a, v = NODE[s, "artery"], NODE[s, "vein"]
        tissues = [("core", "core"), ("skin", "skin")]
        if part in LAYERED_PARTS:
            tissues += [("muscle", "muscle"), ("fat", "fat")]
        for layer, flow in tissues:
            add(NODE[s, layer], a, _flow((flow, s)))  # artery -> tissue
            add(v, NODE[s, layer], _flow((flow, s)))  # tissue -> vein
        if part in ("hand", "foot"):
            add(NODE[s, "superficial_vein"], a, _flow(("ava", part)))
        # between segments: the artery is fed from the parent's artery (or the pool), the vein
        # drains into the parent's vein (or the pool); the legs' veins drain into the pelvis' vein
        down = sum(_segment_flow(d) for d in _downstream(s))
        ava_hand = part in ("shoulder", "arm", "hand")
        ava_foot = part in ("thigh", "leg", "foot")
        artery_flow = down + (_flow(("ava", "hand")) if ava_hand else 0.0) + (_flow(("ava", "foot")) if ava_foot else 0.0)
        if s == "pelvis":
            artery_flow = down + 2.0 * _flow(("ava", "foot"))
        parent = PARENT[s]
        up_artery = CENTRAL_BLOOD if parent is None else NODE[parent, "artery"]
        down_vein = CENTRAL_BLOOD if parent is None else NODE[parent, "vein"]
        add(a, up_artery, artery_flow)
        add(down_vein, v, artery_flow if s == "pelvis" else down)
        if part in LIMB_PARTS:
            sfv = NODE[s, "superficial_vein"]
            ava = _flow(("ava", "hand" if ava_hand else "foot"))
            to = CENTRAL_BLOOD if parent is None else (
                NODE[parent, "vein"] if parent == "pelvis" else NODE[parent, "superficial_vein"])
            add(to, sfv, ava)
    return out


def _conductance_pairs():
    """``[(node, node, which conductance)]``: the conducting pairs of the network."""
    pairs = []
    for s in SEGMENTS:
        part = PARTS_OF_SEGMENTS[INDEX[s]]
        n = lambda layer: NODE[s, layer]  # noqa: E731
        pairs += [(n("artery"), n("vein"), "artery_vein"), (n("artery"), n("core"), "vessel_core"),
                  (n("vein"), n("core"), "vessel_core")]
        if part in LIMB_PARTS:
            pairs.append((n("superficial_vein"), n("skin"), "superficial_vein_skin"))
        if part in LAYERED_PARTS:
            pairs += [(n("core"), n("muscle"), "core_muscle"), (n("muscle"), n("fat"), "muscle_fat"),
                      (n("fat"), n("skin"), "fat_skin")]
        else:
            pairs.append((n("core"), n("skin"), "core_skin"))
    return pairs


@functools.lru_cache(maxsize=1)
def network():
    """The :class:`Network` (built once)."""
    return Network()


class Network:
    """The coupled node pairs of JOS-3, their conductances and flows, and the tree solver.

    Attributes
    ----------
    pairs : ndarray of int, shape (E, 2)
        Every ordered (row, column) node pair with a coupling (conduction, blood flow or both).
    flow_matrix : ndarray, shape (N_FLOWS, E)
        Flow combination of each pair's blood coupling, W/K per L/h (1.067 Wh/(L K) included).
    conduction : list of (kind, segment index, pair index)
        Where each segment's conductances go (both orders of a conducting pair).

    The products with the sparse :attr:`flow_matrix` and the row sums are gathers and
    ``np.add.reduceat`` over contiguous runs (a BLAS product of a batch would start threads,
    which cost more than they save on a shared machine).
    """

    #: Nodes per block of the tree solver (the most any segment has: head, pelvis).
    BLOCK = 6
    #: Batches smaller than this are solved densely (:meth:`solve`).
    DENSE_BELOW = 8

    def __init__(self):
        blood = _blood_couplings()
        cond = _conductance_pairs()
        keys = sorted(set(blood) | {(i, j) for i, j, _ in cond} | {(j, i) for i, j, _ in cond})
        pos = {k: e for e, k in enumerate(keys)}
        self.pairs = np.array(keys, dtype=np.intp)
        self.flow_matrix = np.zeros((N_FLOWS, len(keys)))
        for k, w in blood.items():
            self.flow_matrix[:, pos[k]] = P.BLOOD_HEAT_WH_L_K * w
        self.conduction = []  # (kind, segment index, pair index)
        seg_of_node = {node: INDEX[s] for (s, _), node in NODE.items()}
        for i, j, kind in cond:
            for a, b in ((i, j), (j, i)):
                self.conduction.append((kind, seg_of_node[i], pos[a, b]))
        # the nonzero flow weights, grouped by pair (pairs are sorted, so rows are contiguous runs)
        pair_of, flow_of = np.nonzero(self.flow_matrix.T)
        self._flow_index, self._flow_weight = flow_of, self.flow_matrix[flow_of, pair_of]
        self._flow_pairs, self._flow_starts = np.unique(pair_of, return_index=True)
        self._row_starts = np.searchsorted(self.pairs[:, 0], np.arange(N_NODES))
        if len(np.unique(self.pairs[:, 0])) != N_NODES:
            raise AssertionError("a node without couplings")
        self._tree()

    def couplings(self, conductance_w_k, flows_l_h):
        """Every pair's coupling, W/K: its conductance plus its blood flows times 1.067 Wh/(L K).

        Parameters
        ----------
        conductance_w_k : ndarray, shape (n, E)
        flows_l_h : ndarray, shape (n, N_FLOWS)
            The step's flows (:data:`FLOW_VARIABLES`).

        Returns
        -------
        ndarray, shape (n, E)
        """
        out = conductance_w_k.copy()
        out[:, self._flow_pairs] += np.add.reduceat(flows_l_h[:, self._flow_index] * self._flow_weight,
                                                    self._flow_starts, axis=1)
        return out

    def row_sums(self, coupling_w_k):
        """The sum of each node's couplings (its row), W/K, (n, N_NODES)."""
        return np.add.reduceat(coupling_w_k, self._row_starts, axis=1)

    # -- the tree of segment blocks ------------------------------------------------------------------
    def _tree(self):
        """Blocks (0: the central blood pool, 1 + i: segment i), their slots, the elimination levels
        and where each pair's coupling goes in the dense and the block layouts."""
        B = self.BLOCK
        self.block_of = np.zeros(N_NODES, dtype=np.intp)
        self.slot_of = np.zeros(N_NODES, dtype=np.intp)
        used = [1] + [0] * N_SEGMENTS
        for (s, _), node in sorted(NODE.items(), key=lambda kv: kv[1]):
            b = 1 + INDEX[s]
            self.block_of[node], self.slot_of[node] = b, used[b]
            used[b] += 1
        self.n_blocks = n_blocks = 1 + N_SEGMENTS
        parent = np.array([-1] + [0 if PARENT[s] is None else 1 + INDEX[PARENT[s]] for s in SEGMENTS])
        depth = np.zeros(n_blocks, dtype=np.intp)
        for b in range(1, n_blocks):
            p, d = parent[b], 1
            while p != 0:
                p, d = parent[p], d + 1
            depth[b] = d
        # levels, deepest first; within a level every block has its own parent, or all one (the pool)
        self.levels = []
        for d in range(depth.max(), 0, -1):
            blocks = np.flatnonzero(depth == d)
            if len(set(parent[blocks])) == 1 or len(set(parent[blocks])) == len(blocks):
                groups = [blocks]
            else:  # siblings (the thighs) go one per level
                groups, left = [], list(blocks)
                while left:
                    seen, group = set(), []
                    for b in list(left):
                        if parent[b] not in seen:
                            seen.add(parent[b])
                            group.append(b)
                            left.remove(b)
                    groups.append(np.array(group))
            for g in groups:
                self.levels.append((g, parent[g], len(g) > 1 and len(set(parent[g])) == 1))
        # the dense layout
        r, c = self.pairs[:, 0], self.pairs[:, 1]
        self._dense_pairs = r * N_NODES + c
        self._dense_diagonal = np.arange(N_NODES) * (N_NODES + 1)
        # the block layout: per block a (B, 2B + 1) array [D | b | U] and a (B, B) array L
        br, bc, sr, sc = self.block_of[r], self.block_of[c], self.slot_of[r], self.slot_of[c]
        width = 2 * B + 1
        self._in_block = np.flatnonzero(br == bc)
        self._to_parent = np.flatnonzero((br != bc) & (bc == parent[br]))  # A[block, parent]
        self._from_child = np.flatnonzero((br != bc) & (bc != parent[br]))  # A[parent, block]
        if np.any(br[self._from_child] != parent[bc[self._from_child]]):
            raise AssertionError("a coupling outside the vascular tree")
        k = self._in_block
        self._w_pairs_diagonal = (br[k] * B + sr[k]) * width + sc[k]
        k = self._to_parent
        self._w_pairs_upper = (br[k] * B + sr[k]) * width + B + 1 + sc[k]
        k = self._from_child
        self._lower_pairs = (bc[k] * B + sr[k]) * B + sc[k]
        self._w_diagonal = (self.block_of * B + self.slot_of) * width + self.slot_of
        self._w_rhs = (self.block_of * B + self.slot_of) * width + B
        real = np.zeros((n_blocks, B), dtype=bool)
        real[self.block_of, self.slot_of] = True
        dummy_blocks, dummy_slots = np.nonzero(~real)
        self._w_dummy = (dummy_blocks * B + dummy_slots) * width + dummy_slots
        self.node_position = self.block_of * B + self.slot_of  # in a (n_blocks * B) vector

    def solve(self, coupling_w_k, diagonal, rhs):
        """Solve ``(diag(diagonal) - couplings) x = rhs`` for every occupant of a batch.

        Parameters
        ----------
        coupling_w_k : ndarray, shape (n, E)
            The coupling of every pair of :attr:`pairs`, W/K.
        diagonal : ndarray, shape (n, N_NODES)
            The diagonal (capacity over the step plus every coupling of the node's row).
        rhs : ndarray, shape (n, N_NODES)
            The right-hand side.

        Returns
        -------
        ndarray, shape (n, N_NODES)

        Notes
        -----
        Below :data:`DENSE_BELOW` occupants one dense LU of LAPACK per occupant is quicker (numpy's
        per-call cost dominates the tree's many small steps); from there the tree elimination is
        (about 0.04 ms an occupant against 0.09 ms dense, measured here). Both are exact.
        """
        n = coupling_w_k.shape[0]
        if n < self.DENSE_BELOW:
            a = np.zeros((n, N_NODES * N_NODES))
            a[:, self._dense_pairs] = -coupling_w_k
            a[:, self._dense_diagonal] = diagonal
            return np.linalg.solve(a.reshape(n, N_NODES, N_NODES), rhs[..., None])[..., 0]
        B = self.BLOCK
        # per block [D | b | U]: its diagonal block, right-hand side, block to the parent
        w = np.zeros((n, self.n_blocks * B * (2 * B + 1)))
        w[:, self._w_pairs_diagonal] = -coupling_w_k[:, self._in_block]
        w[:, self._w_pairs_upper] = -coupling_w_k[:, self._to_parent]
        w[:, self._w_diagonal] = diagonal
        w[:, self._w_dummy] = 1.0
        w[:, self._w_rhs] = rhs
        w = w.reshape(n, self.n_blocks, B, 2 * B + 1)
        lower = np.zeros((n, self.n_blocks * B * B))  # A[parent, block]
        lower[:, self._lower_pairs] = -coupling_w_k[:, self._from_child]
        lower = lower.reshape(n, self.n_blocks, B, B)
        solved = []
        for blocks, parents, single in self.levels:  # eliminate, deepest segments first
            x = np.linalg.solve(w[:, blocks, :, :B], w[:, blocks, :, B:])  # [y | G] = D^-1 [b | U]
            c = lower[:, blocks] @ x
            if single:  # every block here has the same parent
                c = c.sum(axis=1)
                w[:, parents[0], :, :B + 1] -= np.concatenate([c[..., 1:], c[..., :1]], axis=-1)
            else:
                w[:, parents, :, :B + 1] -= np.concatenate([c[..., 1:], c[..., :1]], axis=-1)
            solved.append(x)
        t = np.empty((n, self.n_blocks, B))
        t[:, 0] = np.linalg.solve(w[:, 0, :, :B], w[:, 0, :, B:B + 1])[..., 0]
        for (blocks, parents, _), x in zip(reversed(self.levels), reversed(solved)):  # from the pool outwards
            t[:, blocks] = x[..., 0] - (x[..., 1:] @ t[:, parents, :, None])[..., 0]
        return t.reshape(n, -1)[:, self.node_position]
