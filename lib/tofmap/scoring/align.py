"""Rigid alignment of two maps without correspondences: point-to-point ICP.

Section 5 of Barshan (2008) notes that localisation errors shift and rotate an acquired map
with respect to the reference and may dominate the map error. Aligning P to Q first and
comparing again separates the two: what alignment removes is (at most) localisation error,
what remains is mapping error.

ICP (Besl and McKay 1992): match every point of P to its nearest neighbour in Q (one KD-tree
query), solve the best rigid motion for those matches in closed form (Arun et al. 1987 /
Kabsch: SVD of the cross-covariance), repeat until the mean matched distance stops falling.
The trimmed variant (Chetverikov et al. 2002) fits only the best (1 - trim) share of the
matches at each step, so outliers (multipath points of a sonar map) do not pull the fit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import neighbours
from . import scaling
from ..validation import as_point_pair, positive


@dataclass(frozen=True, eq=False)
class Alignment:
    """A rigid motion x -> R x + t that aligns P to Q, and how well it does.

    Attributes
    ----------
    rotation : ndarray (d, d)
        Proper rotation (det = +1).
    translation : ndarray (d,)
    iterations : int
        ICP iterations run.
    converged : bool
        Whether the mean matched distance stopped changing (by less than `tolerance`).
    fitness : float
        Share of the points of P within `inlier_distance` of Q after alignment.
    rmse : float
        Root-mean-square distance of those inliers to their nearest points of Q.
    inlier_distance : float
        The distance used for `fitness` and `rmse`.

    See Also
    --------
    icp : finds it.
    SafeAlignment : the motion, and whether `align_maps` applied it.

    Examples
    --------
    A quarter turn about the origin, then a shift by (1, 2):

    >>> a = Alignment(np.array([[0.0, -1.0], [1.0, 0.0]]), np.array([1.0, 2.0]), 1, True, 1.0,
    ...               0.0, 1.0)
    >>> a.apply([(1.0, 0.0), (0.0, 3.0)]).tolist(), a.angle_deg, round(a.shift, 4)
    ([[1.0, 3.0], [-2.0, 2.0]], 90.0, 2.2361)
    """

    rotation: np.ndarray
    translation: np.ndarray
    iterations: int
    converged: bool
    fitness: float
    rmse: float
    inlier_distance: float

    def apply(self, points) -> np.ndarray:
        """The points moved by the alignment: R x + t for each row x."""
        pts = np.asarray(points, dtype=float)
        return pts @ self.rotation.T + self.translation

    @property
    def angle_deg(self) -> float:
        """Rotation angle in degrees (2-D: signed, counter-clockwise; 3-D: magnitude)."""
        R = self.rotation
        if R.shape == (2, 2):
            return float(np.degrees(np.arctan2(R[1, 0], R[0, 0])))
        return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))

    @property
    def shift(self) -> float:
        """Length of the translation."""
        return float(np.linalg.norm(self.translation))


def rigid_fit(A, B, weights=None) -> tuple[np.ndarray, np.ndarray]:
    """The rotation R and translation t minimising sum w_i |R a_i + t - b_i|^2 (Kabsch/Arun).

    A and B are matched rows, shape (n, d). Reflections are excluded (det R = +1).

    See Also
    --------
    icp : the same fit, for maps whose matches are unknown.

    Examples
    --------
    B is A turned a quarter turn and shifted by (1, 2): the fit finds both.

    >>> A = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> B = np.array([[1.0, 2.0], [1.0, 3.0], [-1.0, 2.0]])
    >>> R, t = rigid_fit(A, B)
    >>> (R.round(6) + 0.0).tolist(), (t.round(6) + 0.0).tolist()
    ([[0.0, -1.0], [1.0, 0.0]], [1.0, 2.0])
    """
    A, B, k = scaling.scaled(A, B)  # 2^-k A, 2^-k B: products of 1e154 overflow (exact)
    w = np.ones(len(A)) if weights is None else np.asarray(weights, float)
    w = w / w.sum()
    ca, cb = w @ A, w @ B
    H = (A - ca).T @ ((B - cb) * w[:, None])
    U, _, Vt = np.linalg.svd(H)
    D = np.eye(A.shape[1])
    D[-1, -1] = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ D @ U.T
    return R, np.ldexp(cb - R @ ca, k)


#: The default inlier distance of `icp`, in sample spacings of the coarser map.
INLIER_SPACINGS = 3
SPACING_SAMPLE = 100_000  # points `sample_spacing` queries at most: a median needs no more


def sample_spacing(points) -> float:
    """How finely a map is sampled: the median distance from a point to its nearest distinct
    neighbour (repeated points, such as a laser's beams met again from the next pose, count
    once). 0 for a map of one distinct point.

    Examples
    --------
    >>> sample_spacing([(0.0, 0.0), (0.0, 0.0), (1.0, 0.0), (3.0, 0.0)])
    1.0
    """
    X = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(X) < 2:
        return 0.0
    step = max(1, -(-len(X) // SPACING_SAMPLE))
    d = neighbours.query(neighbours.tree(X), X[::step], k=2)[0][:, 1]
    return float(np.median(d))


def icp(P, Q, *, trim: float = 0.0, max_iterations: int = 100, tolerance: float = 1e-10,
        inlier_distance: float | None = None, resolution: float | None = None,
        init: tuple | None = None, names: tuple[str, str] = ("P", "Q")) -> Alignment:
    """Align map P to map Q by (trimmed) point-to-point ICP.

    Parameters
    ----------
    P, Q : array_like (N1, d), (N2, d), d = 2 or 3
        The map to move and the reference. N1 >= d + 1 points are needed to fix a rotation.
    trim : float in [0, 1)
        Share of the worst matches ignored at each iteration (0: plain ICP). Use the expected
        outlier share of P, or a little more.
    max_iterations : int
    tolerance : float
        Stop when the mean matched distance changes by less than this, relative to its value.
    inlier_distance : float, optional
        Distance under which a point of P counts as matched, for `fitness` and `rmse`.
        Default: `INLIER_SPACINGS` (3) times the sample spacing of the coarser of the two maps
        (`sample_spacing`), or `resolution` if coarser still. A map places its surfaces no more
        finely than it samples them, so a dense reference (a laser, 0.6 mm apart) must not set
        a scale that no sonar map (1-3 cm apart) can meet: by Q's spacing alone, well aligned
        sonar maps scored a fitness of 0.4-0.6 against a laser (notebook 10).
    resolution : float, optional
        The pixel size the maps will be compared at, if any: a floor for that spacing.
    init : (R, t), optional
        Starting motion (default: identity).
    names : (str, str)
        What to call P and Q in error messages (file names on the command line).

    Returns
    -------
    Alignment

    See Also
    --------
    align_maps : the command line's alignment: trimmed by default, with a guard and warnings.
    rigid_fit : the closed-form step of every iteration.

    Examples
    --------
    An L of ten points, and a copy shifted by (0.3, -0.2): ICP finds the shift back.

    >>> Q = np.array([(x, 0.0) for x in range(6)] + [(0.0, y) for y in range(1, 5)])
    >>> a = icp(Q + [0.3, -0.2], Q)
    >>> (a.translation.round(6) + 0.0).tolist(), round(a.angle_deg, 6) + 0.0, a.converged
    ([-0.3, 0.2], 0.0, True)
    >>> a.fitness, a.inlier_distance  # every point within 3 spacings (both maps: 1 apart)
    (1.0, 3.0)

    A wall every mm and a copy every 2 cm: 3 spacings of the coarser map, 6 cm, not of the wall.

    >>> wall = np.column_stack([np.arange(0, 2, 0.001), np.zeros(2000)])
    >>> a = icp(wall[::20] + [0.0, 0.005], wall)
    >>> round(a.inlier_distance, 6), a.fitness
    (0.06, 1.0)
    """
    P, Q = as_point_pair(P, Q, names=names)
    d = P.shape[1]
    if len(P) < d + 1:
        raise ValueError(f"{names[0]}: {len(P)} point(s) cannot fix a {d}-D rigid motion; need >= {d + 1}")
    if not 0.0 <= float(trim) < 1.0:
        raise ValueError(f"trim must lie in [0, 1), got {trim}")
    if int(max_iterations) < 1:
        raise ValueError(f"max_iterations must be >= 1, got {max_iterations}")
    tree, along = neighbours.tree(Q), neighbours.order(P)  # P's Z-order serves every X = R P + t
    if inlier_distance is None:
        spacing = max(sample_spacing(P), sample_spacing(Q),
                      0.0 if resolution is None else positive(resolution, "resolution"))
        # two maps that are each a single repeated point have no scale: one unit, as before
        inlier_distance = INLIER_SPACINGS * spacing if spacing > 0 else 1.0
    inlier_distance = positive(inlier_distance, "inlier_distance")

    if init is None:
        R, t = np.eye(d), np.zeros(d)
    else:
        R, t = np.asarray(init[0], float), np.asarray(init[1], float)
        if R.shape != (d, d) or t.shape != (d,):
            raise ValueError(f"init: expected a ({d}, {d}) rotation and a ({d},) translation for "
                             f"{d}-D maps, got shapes {R.shape} and {t.shape}")
    keep_n = max(d + 1, int(np.ceil((1.0 - trim) * len(P))))
    floor = 1e-6 * float(np.ptp(Q, axis=0).max()) or 1e-300  # errors below it are noise
    previous = np.inf
    converged = False
    iterations = 0
    for iterations in range(1, int(max_iterations) + 1):  # noqa: B007 (the count is used after)
        X = P @ R.T + t
        dist, idx = neighbours.query(tree, X, order=along)
        if keep_n < len(P):
            keep = np.argpartition(dist, keep_n - 1)[:keep_n]
        else:
            keep = slice(None)
        # solve from the original P each time: no drift from composing small steps
        R, t = rigid_fit(P[keep], Q[idx[keep]])
        err = float(np.mean(dist[keep]))
        # relative to the error, or to the map's size once the error is rounding noise
        if abs(previous - err) <= tolerance * max(err, floor):
            converged = True
            break
        previous = err

    dist = neighbours.query(tree, P @ R.T + t, order=along)[0]
    inliers = dist <= inlier_distance
    rmse = scaling.rms(dist[inliers][:, None]) if inliers.any() else float("nan")
    return Alignment(R, t, iterations, converged, float(inliers.mean()), rmse, inlier_distance)


#: Default trim of `align_maps` (and ``tofmap compare --align``): the share of the worst
#: matches ignored at each step. Trimmed ICP recovers the motion only when the trim exceeds
#: the map's outlier share (Chetverikov et al. 2002). Notebook 08 measured it: the sonar maps
#: of Tables 1-3 hold 1-25 % outlier pixels (more than 5 px from the laser); with experiment
#: 2's multipath readings added, trim 0.2 was pulled off (by up to 64 deg and 2.3 m) on 6 of
#: the 8 maps whose outlier share exceeded it, trim 0.4 on none of 15, up to a share of 43 %.
#: So 0.4 leaves room above the outlier share of typical sonar maps while keeping 60 % of the
#: matches to fit.
TRIM = 0.4
#: Iterations `align_maps` allows ICP (trimmed ICP converges more slowly than plain ICP).
MAX_ITERATIONS = 1000
#: Below this fitness (share of the map within `inlier_distance` of the reference after
#: alignment), the maps hardly overlap and the motion is not to be trusted: a warning.
LOW_FITNESS = 0.5


@dataclass(frozen=True, eq=False)
class SafeAlignment:
    """The outcome of `align_maps`: the ICP motion, whether it was applied, and why not.

    Attributes
    ----------
    alignment : Alignment
        The motion trimmed ICP found (applied only when `accepted`).
    accepted : bool
        False when the motion did not lower the trimmed symmetric error (then the map is
        left where it was: an already aligned map is never made worse by the alignment).
    trim : float
    error_before, error_after : float
        Trimmed symmetric mean distance (mean of the best (1 - trim) share of d_P and of d_Q,
        averaged) before and after the motion, in the maps' units.
    displacement : float
        Root-mean-square distance the motion moves the points of P.
    warnings : tuple of str
        Low fitness, no convergence, a motion large against the map's own error.

    See Also
    --------
    align_maps : makes it.
    metrics.compare : with ``align=True``, the criteria after it (``.aligned``) and it
        (``.alignment``).

    Examples
    --------
    >>> Q = np.array([(x, 0.0) for x in range(6)] + [(0.0, y) for y in range(1, 5)])
    >>> safe = align_maps(Q + [0.3, -0.2], Q)
    >>> safe.accepted, round(safe.error_before, 4), round(safe.error_after, 6) + 0.0
    (True, 0.3606, 0.0)
    >>> round(safe.displacement, 4), round(safe.angle_deg, 6) + 0.0, safe.fitness
    (0.3606, 0.0, 1.0)
    """

    alignment: Alignment
    accepted: bool
    trim: float
    error_before: float
    error_after: float
    displacement: float
    warnings: tuple = ()

    def apply(self, points) -> np.ndarray:
        """The points moved by the accepted motion (unchanged when it was rejected).

        Examples
        --------
        >>> Q = np.array([(x, 0.0) for x in range(6)] + [(0.0, y) for y in range(1, 5)])
        >>> safe = align_maps(Q + [0.3, -0.2], Q)
        >>> bool(np.allclose(safe.apply(Q + [0.3, -0.2]), Q))
        True
        """
        pts = np.asarray(points, dtype=float)
        return self.alignment.apply(pts) if self.accepted else pts.copy()

    @property
    def rotation(self) -> np.ndarray:
        """The rotation applied: ICP's when accepted, else the identity."""
        a = self.alignment
        return a.rotation if self.accepted else np.eye(len(a.translation))

    @property
    def translation(self) -> np.ndarray:
        """The translation applied: ICP's when accepted, else zero."""
        a = self.alignment
        return a.translation if self.accepted else np.zeros_like(a.translation)

    @property
    def angle_deg(self) -> float:
        """The rotation angle applied, degrees (0 when the motion was rejected)."""
        return self.alignment.angle_deg if self.accepted else 0.0

    @property
    def fitness(self) -> float:
        """ICP's fitness (`Alignment.fitness`), whether or not its motion was applied."""
        return self.alignment.fitness

    def summary(self) -> dict:
        """Rotation (deg), translation, fitness, trim and the rest, for every output format.

        Examples
        --------
        A map already in place: the motion is rejected and the summary says so.

        >>> Q = np.array([(x, 0.0) for x in range(6)] + [(0.0, y) for y in range(1, 5)])
        >>> s = align_maps(Q, Q).summary()
        >>> s["accepted"], s["rotation_deg"], s["translation"], s["trim"]
        (False, 0.0, [0.0, 0.0], 0.4)
        """
        a = self.alignment
        return {"rotation_deg": self.angle_deg,
                "translation": [float(v) for v in self.translation],
                "fitness": float(a.fitness), "trim": float(self.trim),
                "accepted": bool(self.accepted), "converged": bool(a.converged),
                "iterations": int(a.iterations), "rmse": float(a.rmse),
                "inlier_distance": float(a.inlier_distance),
                "icp_rotation_deg": a.angle_deg,
                "icp_translation": [float(v) for v in a.translation],
                "displacement_rms": float(self.displacement),
                "trimmed_error_before": float(self.error_before),
                "trimmed_error_after": float(self.error_after)}


def _trimmed_mean(d, trim):
    keep = max(1, int(np.ceil((1.0 - trim) * len(d))))
    return float(np.mean(np.partition(d, keep - 1)[:keep]))


def _trimmed_symmetric(P, Q, trim):
    (dp, _), (dq, _) = neighbours.nearest_both(P, Q)
    return (_trimmed_mean(dp, trim) + _trimmed_mean(dq, trim)) / 2, dp


def align_maps(P, Q, trim: float = TRIM, names: tuple[str, str] = ("P", "Q"), **icp_options
               ) -> SafeAlignment:
    """Align map P to map Q the safe way: trimmed ICP (`icp`), then a guard and warnings.

    Section 5 of Barshan (2008): alignment separates localisation error from mapping error,
    but only if it does not fit the mapping errors themselves. So the motion ICP finds is
    applied only when it lowers the trimmed symmetric error (both directions, the best
    (1 - trim) share of each); and the result warns when the fitness is below `LOW_FITNESS`,
    when ICP did not converge, or when the motion moves P by more than twice its own median
    error before alignment (and more than the inlier distance): then ICP is likely pulled by
    outliers, and a larger trim or a look at the maps is due.

    Parameters
    ----------
    P, Q : array_like (N1, d), (N2, d)
        The map to move and the reference.
    trim : float in [0, 1)
        Share of the worst matches ignored (default `TRIM`).
    names : (str, str)
        What to call the maps in messages.
    icp_options
        Further arguments of `icp` (max_iterations, default `MAX_ITERATIONS`; tolerance,
        inlier_distance, resolution, init).

    Returns
    -------
    SafeAlignment

    See Also
    --------
    icp : the motion alone, untrimmed by default and never refused.
    metrics.compare : ``align=True`` runs this, with the same defaults as the command line.

    Examples
    --------
    A shifted L is moved back; an L already in place is left there, with a note.

    >>> Q = np.array([(x, 0.0) for x in range(6)] + [(0.0, y) for y in range(1, 5)])
    >>> safe = align_maps(Q + [0.3, -0.2], Q)
    >>> safe.accepted, (safe.translation.round(6) + 0.0).tolist(), safe.trim, safe.warnings
    (True, [-0.3, 0.2], 0.4, ())
    >>> kept = align_maps(Q, Q, names=("map.csv", "laser.csv"))
    >>> kept.accepted, kept.warnings[0][:43]
    (False, 'map.csv aligned to laser.csv: kept in place')
    """
    P, Q = as_point_pair(P, Q, names=names)
    # trimmed ICP creeps: 40 % trimmed, a 2 deg / 5 cm offset takes about 200 steps
    icp_options.setdefault("max_iterations", MAX_ITERATIONS)
    a = icp(P, Q, trim=trim, names=names, **icp_options)
    before, d_before = _trimmed_symmetric(P, Q, trim)
    moved = a.apply(P)
    after, _ = _trimmed_symmetric(moved, Q, trim)
    accepted = after < before
    displacement = scaling.rms(moved - P)
    notes = []
    if a.fitness < LOW_FITNESS:
        notes.append(f"{names[0]} aligned to {names[1]}: low fitness {a.fitness:.2f} (share of points"
                     f" within {a.inlier_distance:.3g} of {names[1]}): the maps may hardly overlap")
    if not a.converged:
        notes.append(f"{names[0]} aligned to {names[1]}: ICP did not converge in {a.iterations} "
                     "iterations")
    own = float(np.median(d_before))
    if accepted and displacement > max(2 * own, a.inlier_distance):
        notes.append(f"{names[0]} aligned to {names[1]}: ICP moved the map by {displacement:.3g} "
                     f"(RMS), more than twice its own median error {own:.3g}: it may be fitting "
                     f"outliers; try a larger trim (now {trim:g}) or check the maps")
    if not accepted:
        notes.append(f"{names[0]} aligned to {names[1]}: kept in place, the ICP motion "
                     f"({a.angle_deg:.3g} deg, {a.shift:.3g}) did not lower the trimmed error")
    return SafeAlignment(a, bool(accepted), float(trim), before, after, displacement, tuple(notes))


__all__ = ["Alignment", "rigid_fit", "sample_spacing", "INLIER_SPACINGS", "icp", "TRIM", "LOW_FITNESS", "SafeAlignment", "align_maps"]
