"""The error criteria between two point maps, Section 2 of Barshan (2008), eqs. (2)-(6).

P (N1 points) and Q (N2 points) are finite sets in R^2 or R^3 with no known correspondence.
Every criterion follows from the two nearest-neighbour distance arrays

    d_p[i] = min_j d(p_i, q_j)      (each point of P to Q)
    d_q[j] = min_i d(p_i, q_j)      (each point of Q to P)

so `compare` computes those once, with one KD-tree query in each direction, and derives
every criterion from them; no all-pairs distance matrix is ever formed.

==================  =====================================  =========
criterion           definition                             paper
==================  =====================================  =========
minimin D           min(d_p)  (= min(d_q))                 eq. (2)
E_mean              (mean(d_p) + mean(d_q)) / 2            eq. (3)
h(P, Q), h(Q, P)    max(d_p), max(d_q)                     eq. (4)
H                   max(h(P, Q), h(Q, P))                  eq. (5)
E_median            (median(d_p) + median(d_q)) / 2        eq. (6)
==================  =====================================  =========

Related criteria from other fields are offered with their relation to E_mean: `chamfer`,
`modified_hausdorff`, `partial_hausdorff`, `f_score`.

Users reach all of this through `tofmap.metrics`, which adds the optional alignment
(``metrics.compare(P, Q, align=True)``); inside the package every module that needs the
criteria imports them from here, below the scoring steps.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .facts import CRITERIA
from .neighbours import nearest, nearest_both
from .validation import as_point_pair, positive


def _check_fraction(f) -> float:
    """The rank fraction f of the partial Hausdorff distance, in (0, 1]."""
    f = positive(f, "f")
    if f > 1:
        raise ValueError(f"f must lie in (0, 1], got {f}")
    return f


def nearest_distances(P, Q, workers: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """Distance and index of each point of P's nearest neighbour in Q (`neighbours.nearest`).

    P and Q must already be validated float arrays of the same dimension. Returns (d, nn):
    d[i] = min_j d(p_i, q_j), the inner minimum of eqs. (2)-(6), and nn[i] its index in Q.

    See Also
    --------
    compare : both directions at once, and every criterion from them.

    Examples
    --------
    >>> import numpy as np
    >>> d, nn = nearest_distances(np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([[0.0, 1.0]]))
    >>> d.round(4).tolist(), nn.tolist()
    ([1.0, 2.2361], [0, 0])
    """
    return nearest(P, Q, workers)


class DerivedCriteria:
    """What follows from a result's two directed means and its counts, shared by `MapErrors`
    (in memory) and `tofmap.tiled.TiledErrors` (tile by tile): the Chamfer distance, the
    modified Hausdorff distance and the table row of every criterion. A subclass holds
    ``mean_pq``, ``mean_qp``, ``n_p``, ``n_q`` and the criteria of `facts.CRITERIA`.

    Examples
    --------
    Mean distances 3 (P to Q) and 2 (Q to P):

    >>> e = MapErrors.from_distances([1.0, 2.0, 6.0], [1.0, 3.0])
    >>> isinstance(e, DerivedCriteria), e.chamfer, e.modified_hausdorff
    (True, 5.0, 3.0)
    """

    @property
    def chamfer(self) -> float:
        """Chamfer distance mean(d_p) + mean(d_q) = 2 E_mean (see `chamfer`)."""
        return self.mean_pq + self.mean_qp

    @property
    def modified_hausdorff(self) -> float:
        """Dubuisson-Jain modified Hausdorff distance max(mean(d_p), mean(d_q))."""
        return max(self.mean_pq, self.mean_qp)

    def as_dict(self) -> dict:
        """Every criterion of `facts.CRITERIA` under its key, then the point counts: one
        table row (pandas, CSV, JSON).

        Examples
        --------
        >>> row = MapErrors.from_distances([1.0, 2.0, 6.0], [1.0, 3.0]).as_dict()
        >>> row["e_mean"], row["chamfer"], row["n_p"], row["n_q"]
        (2.5, 5.0, 3, 2)
        """
        return {**{c.key: c.of(self) for c in CRITERIA}, "n_p": self.n_p, "n_q": self.n_q}


@dataclass(frozen=True, eq=False)
class MapErrors(DerivedCriteria):
    """Every criterion of Section 2 for one pair of maps (P, Q), from one `compare`.

    Attributes
    ----------
    minimin, e_mean, e_median, h_pq, h_qp, hausdorff : float
        Eqs. (2), (3), (6), (4) both ways, and (5), in the units of P and Q.
    n_p, n_q : int
        Number of points in P and Q.
    d_p, d_q : ndarray, shapes (n_p,), (n_q,)
        Nearest-neighbour distance of each point of P to Q, and of Q to P.
    nn_p, nn_q : ndarray of int
        Index (into Q, resp. P) of that nearest neighbour.

    Examples
    --------
    >>> e = compare([(0, 0), (1, 0), (2, 0)], [(0, 1), (5, 0)])  # d_Q = 1, 3
    >>> round(e.e_mean, 4), round(e.e_median, 4), round(e.h_pq, 4), e.h_qp, e.hausdorff
    (1.775, 1.7071, 2.2361, 3.0, 3.0)
    >>> e.nn_q.tolist(), e.argmax_p, round(e.mean_pq, 4), e.mean_qp, e.modified_hausdorff
    ([0, 2], 2, 1.5501, 2.0, 2.0)
    """

    minimin: float
    e_mean: float
    e_median: float
    h_pq: float
    h_qp: float
    hausdorff: float
    n_p: int
    n_q: int
    d_p: np.ndarray = field(repr=False)
    d_q: np.ndarray = field(repr=False)
    nn_p: np.ndarray = field(repr=False)
    nn_q: np.ndarray = field(repr=False)
    #: With `metrics.compare(..., align=True)`: the criteria after aligning P to Q, and the motion.
    aligned: MapErrors | None = field(default=None, repr=False)
    alignment: object = field(default=None, repr=False)

    @classmethod
    def from_distances(cls, d_p, d_q, nn_p=None, nn_q=None) -> MapErrors:
        """Derive every criterion from the two nearest-neighbour distance arrays.

        Examples
        --------
        >>> e = MapErrors.from_distances([1.0, 2.0, 6.0], [1.0, 3.0])
        >>> e.e_mean, e.e_median, e.h_pq, e.h_qp, e.hausdorff
        (2.5, 2.0, 6.0, 3.0, 6.0)
        """
        d_p = np.asarray(d_p, dtype=np.float64)
        d_q = np.asarray(d_q, dtype=np.float64)
        if d_p.ndim != 1 or d_q.ndim != 1 or not d_p.size or not d_q.size:
            raise ValueError("d_p and d_q must be non-empty 1-D arrays of distances")
        nn_p = np.full(d_p.shape, -1) if nn_p is None else np.asarray(nn_p)
        nn_q = np.full(d_q.shape, -1) if nn_q is None else np.asarray(nn_q)
        for a in (d_p, d_q, nn_p, nn_q):
            a.setflags(write=False)
        h_pq, h_qp = float(d_p.max()), float(d_q.max())
        return cls(
            # min(d_p) == min(d_q) mathematically; take both so rounding cannot split them
            minimin=float(min(d_p.min(), d_q.min())),
            e_mean=0.5 * (float(d_p.mean()) + float(d_q.mean())),
            e_median=0.5 * (float(np.median(d_p)) + float(np.median(d_q))),
            h_pq=h_pq, h_qp=h_qp, hausdorff=max(h_pq, h_qp),
            n_p=int(d_p.size), n_q=int(d_q.size),
            d_p=d_p, d_q=d_q, nn_p=nn_p, nn_q=nn_q,
        )

    @property
    def mean_pq(self) -> float:
        """First term of eq. (3) before halving: mean distance from P to Q."""
        return float(self.d_p.mean())

    @property
    def mean_qp(self) -> float:
        """Second term of eq. (3) before halving: mean distance from Q to P."""
        return float(self.d_q.mean())

    @property
    def argmax_p(self) -> int:
        """Index of the point of P that sets h(P, Q) (the first, if several tie)."""
        return int(np.argmax(self.d_p))

    @property
    def argmax_q(self) -> int:
        """Index of the point of Q that sets h(Q, P)."""
        return int(np.argmax(self.d_q))

    def partial_hausdorff(self, f: float = 0.5) -> float:
        """Huttenlocher's partial h(P, Q): the K-th ranked d_p, K = max(1, ceil(f N1)).

        Examples
        --------
        >>> e = MapErrors.from_distances([1.0, 2.0, 6.0, 9.0], [0.5])
        >>> e.partial_hausdorff(0.5), e.partial_hausdorff(0.75), e.partial_hausdorff(1.0)
        (2.0, 6.0, 9.0)
        """
        f = _check_fraction(f)
        k = max(1, int(np.ceil(f * self.n_p - 1e-12)))
        return float(np.partition(self.d_p, k - 1)[k - 1])

    def f_score(self, tau: float) -> FScore:
        """F-score at threshold tau, counting d <= tau (see `f_score`).

        Examples
        --------
        >>> MapErrors.from_distances([1.0, 2.0, 6.0, 9.0], [1.0, 3.0]).f_score(2.0)
        FScore(f=0.5, precision=0.5, recall=0.5)
        """
        tau = positive(tau, "tau")
        return FScore.of(float(np.mean(self.d_p <= tau)), float(np.mean(self.d_q <= tau)))

    def scaled(self, factor: float) -> MapErrors:
        """The same errors in other units (e.g. pixels -> metres: factor = pixel size).

        Examples
        --------
        >>> m = MapErrors.from_distances([1.0, 2.0, 6.0], [1.0, 3.0]).scaled(0.01)  # px -> m
        >>> round(m.e_mean, 6), round(m.hausdorff, 6)
        (0.025, 0.06)
        """
        factor = positive(factor, "factor")
        return MapErrors.from_distances(self.d_p * factor, self.d_q * factor, self.nn_p, self.nn_q)


def compare(P, Q, workers: int = -1) -> MapErrors:
    """All criteria of Section 2 between maps P and Q, eqs. (2)-(6), from one KD-tree query
    each way: what `tofmap.metrics.compare` computes (its parameters, returns and errors;
    without its ``align``), for the modules below `metrics`.

    Examples
    --------
    Figure 1(b) of the paper: P is a part of Q, so only the second term of E_mean counts.

    >>> Q = [(float(x), 0.0) for x in range(5)]
    >>> e = compare(Q[:2], Q)
    >>> e.mean_pq, e.mean_qp, e.e_mean, e.h_qp
    (0.0, 1.2, 0.6, 3.0)
    """
    P, Q = as_point_pair(P, Q)
    (d_p, nn_p), (d_q, nn_q) = nearest_both(P, Q, workers)
    return MapErrors.from_distances(d_p, d_q, nn_p, nn_q)


def e_mean(P, Q) -> float:
    """Mean nearest-neighbour error between two point maps, eq. (3) of Barshan (2008).

    E_mean = 1/2 (mean_i min_j d(p_i, q_j) + mean_j min_i d(p_i, q_j)).
    Symmetric; zero only when the sets coincide; gaps and sparsity raise it.

    See Also
    --------
    compare : every criterion from one pair of neighbour queries (faster for several).

    Examples
    --------
    >>> Q = [(x, 0.0) for x in range(10)]
    >>> e_mean(Q[:4], Q), e_mean(Q, Q[:4])  # Figure 1(b): P in Q, the second term counts
    (1.05, 1.05)
    """
    return compare(P, Q).e_mean


def e_median(P, Q) -> float:
    """Median error, eq. (6): the mean of the two directed medians of nearest-neighbour
    distances (an even count takes the mean of the two middle values).

    See Also
    --------
    e_mean : the mean instead of the median; an outlier raises it, not this.

    Examples
    --------
    >>> line = [(x, 0) for x in range(10)]
    >>> e_median(line + [(5, 100)], line), round(e_mean(line + [(5, 100)], line), 2)
    (0.0, 4.55)
    """
    return compare(P, Q).e_median


def directed_hausdorff(P, Q) -> float:
    """Directed Hausdorff distance h(P, Q) = max_i min_j d(p_i, q_j), eq. (4). Asymmetric.

    See Also
    --------
    hausdorff : the larger of both directions, eq. (5).
    partial_hausdorff : a rank of d_P instead of its maximum.

    Examples
    --------
    >>> P, Q = [(0, 0), (1, 0), (2, 0)], [(0, 1), (5, 0)]
    >>> round(directed_hausdorff(P, Q), 4), directed_hausdorff(Q, P)
    (2.2361, 3.0)
    """
    P, Q = as_point_pair(P, Q)
    return float(nearest_distances(P, Q)[0].max())


def hausdorff(P, Q) -> float:
    """Hausdorff distance H(P, Q) = max(h(P, Q), h(Q, P)), eq. (5).

    See Also
    --------
    directed_hausdorff : one direction, eq. (4).

    Examples
    --------
    >>> line = [(x, 0) for x in range(10)]
    >>> hausdorff(line, line), hausdorff(line + [(5, 100)], line)  # one outlier sets it
    (0.0, 100.0)
    """
    return compare(P, Q).hausdorff


def minimin(P, Q) -> float:
    """The minimin function D(P, Q) = min_i min_j d(p_i, q_j), eq. (2).

    Zero as soon as one point of each set coincide: it says almost nothing about the maps,
    which is why the paper sets it aside (Section 2).

    See Also
    --------
    e_mean : takes every point into account.

    Examples
    --------
    >>> reference, crossing = [(x, 0) for x in range(5)], [(2, y) for y in range(-2, 3)]
    >>> minimin(crossing, reference), e_mean(crossing, reference)  # crosses once: D = 0
    (0.0, 1.2)
    """
    P, Q = as_point_pair(P, Q)
    return float(nearest_distances(P, Q)[0].min())


def chamfer(P, Q) -> float:
    """Chamfer distance mean(d_p) + mean(d_q) = 2 E_mean.

    This is the unsquared convention of point-cloud-utils (`chamfer_distance`) and Open3D
    (`compute_metrics`, Chamfer). PyTorch3D's default sums squared distances and is not
    comparable.

    Examples
    --------
    >>> P, Q = [(0, 0), (1, 0), (2, 0)], [(0, 1), (5, 0)]
    >>> round(chamfer(P, Q), 4), chamfer(P, Q) == 2 * e_mean(P, Q)
    (3.5501, True)
    """
    return compare(P, Q).chamfer


def modified_hausdorff(P, Q) -> float:
    """Modified Hausdorff distance of Dubuisson and Jain (1994): max(mean(d_p), mean(d_q)).

    It uses the same two directed means as E_mean but keeps the larger instead of averaging
    them, so E_mean <= modified Hausdorff <= 2 E_mean.

    Examples
    --------
    >>> modified_hausdorff([(0, 0), (1, 0), (2, 0)], [(0, 1), (5, 0)])  # means 1.5501 and 2
    2.0
    """
    return compare(P, Q).modified_hausdorff


def partial_hausdorff(P, Q, f: float = 0.5) -> float:
    """Partial directed Hausdorff distance of Huttenlocher et al. (1993), ref. [27].

    The K-th ranked value of d_p (ascending), K = max(1, ceil(f N1)), f in (0, 1]. f = 1 gives
    h(P, Q); f = 0.5 gives the lower median of d_p, the robust half of E_median.

    Examples
    --------
    >>> P, Q = [(0, 0), (1, 0), (2, 0)], [(0, 1), (5, 0)]  # d_P = 1, sqrt 2, sqrt 5
    >>> round(partial_hausdorff(P, Q, 0.5), 4), round(partial_hausdorff(P, Q, 1.0), 4)
    (1.4142, 2.2361)
    """
    _check_fraction(f)  # before the neighbour search: a bad f costs nothing
    return compare(P, Q).partial_hausdorff(f)


class FScore(NamedTuple):
    """F-score at a distance threshold, with its precision and recall.

    Examples
    --------
    A named tuple: d_P = 0, 0.2, 2 and d_Q = 0, 2, so at tau = 0.5 two thirds of P and half
    of Q are matched, and f = 2 (2/3) (1/2) / (2/3 + 1/2) = 4/7:

    >>> f, precision, recall = f_score([(0, 0), (0.2, 0), (3, 0)], [(0, 0), (5, 0)], tau=0.5)
    >>> round(f, 4), round(precision, 4), recall
    (0.5714, 0.6667, 0.5)
    """

    f: float
    precision: float
    recall: float

    @classmethod
    def of(cls, precision: float, recall: float) -> FScore:
        """The F-score of a precision and a recall (0 when both are 0).

        >>> FScore.of(1.0, 0.8)
        FScore(f=0.888888888888889, precision=1.0, recall=0.8)
        """
        total = precision + recall
        return cls(2 * precision * recall / total if total else 0.0, precision, recall)


def f_score(P, Q, tau: float) -> FScore:
    """F-score of map P against reference Q at distance threshold tau.

    precision = fraction of P with d_p <= tau, recall = fraction of Q with d_q <= tau,
    f = 2 precision recall / (precision + recall) (0 when both are 0).

    The count is inclusive (d <= tau), so a point exactly at tau counts as matched; Open3D and
    the Tanks and Temples benchmark use the strict d < tau, which differs only for distances
    that equal tau exactly (frequent on pixel maps, where distances are sqrt of integers).

    See Also
    --------
    MapErrors.f_score : the same from a `compare` result, for several tau.

    Examples
    --------
    >>> P, Q = [(0, 0), (1, 0), (2, 0)], [(0, 1), (5, 0)]  # d_P = 1, sqrt 2, sqrt 5; d_Q = 1, 3
    >>> f = f_score(P, Q, tau=1.5)
    >>> round(f.f, 4), round(f.precision, 4), f.recall, f_score(P, Q, tau=1.0).recall
    (0.5714, 0.6667, 0.5, 0.5)
    """
    tau = positive(tau, "tau")
    return compare(P, Q).f_score(tau)
