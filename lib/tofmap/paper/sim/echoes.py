"""The echoes of a batch of firings: trace sound, not lines of sight (docs/model.md).

For each firing (a transmitter and a receiver, equal for a monostatic firing) a fan of rays
leaves the transmitter across its beam (main lobe and first side lobe, `beam.pattern`); each
ray is traced through up to `max_order` specular reflections, and at every hit the echo that
returns *straight* to the receiver is a candidate, if that return path is clear. Its
amplitude, relative to an ideal plane at normal incidence and zero range (the receiver's
time-varying gain cancels spherical spreading), is

    a = D(alpha_tx) * prod_k R_k * sqrt(1 - s_k) * lobe(delta) * D(alpha_rx) * prod_k F_k
        * 10^(-alpha_air L / 20)

- D: the beam pattern, on transmit at the ray's angle alpha_tx off the transmitter's axis
  and on receive at alpha_rx off the receiver's axis;
- R_k: the reflection coefficient of each surface hit so far, s_k the share of its
  reflected energy that its roughness scatters out of the mirror direction
  (`materials.Material.scattering`, times `SonarParams.backscatter`);
- lobe(delta) = exp(-delta^2 / 2 sigma^2): the specular lobe of the last surface at the
  mis-alignment delta between its mirror direction and the direction to the receiver;
- F_k: the divergence factor of each curved surface relative to a plane (`divergence`);
- air absorption over the whole path length L.

At every surface a ray hits, the rough-surface echo of that point is a further candidate
(`diffuse_amplitude`: Lambert's law integrated over the strip of surface that one pulse
length insonifies), straight back to the receiver and, beyond the first surface of a
monostatic firing, back along the mirrors the ray came by (`diffuse_retrace`). From the first
surface it is a direct reading, "diffuse"; from a later one it is multipath. Diffracting edges (free ends, convex corners, the
shade's slat edges) add weak point echoes (`edge_candidates`). Which candidate the detector
fires on is decided in `sonar`. Nothing here is random.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...facts import PROVENANCES
from . import beam

#: Provenance codes of candidates and readings: indices into `facts.PROVENANCES`.
SPECULAR, DIFFUSE, CORNER, EDGE, MULTIPATH, CROSSTALK, ERRONEOUS, NONE = (
    PROVENANCES.index(p) for p in ("specular", "diffuse", "corner", "edge", "multipath",
                                   "crosstalk", "erroneous", "none"))
_INT_KEYS = ("firing", "order", "kind")
#: Speckle can lift a rough-surface echo above its mean by this factor (a Rayleigh amplitude
#: exceeds 3 times its rms in 1 firing in 8,000), so candidates that weak are still kept.
SPECKLE_HEADROOM = 3.0


def unit(angle) -> np.ndarray:
    """Unit vectors (cos a, sin a), row-wise."""
    return np.column_stack([np.cos(angle), np.sin(angle)])


def angle_between(u, v) -> np.ndarray:
    """Angle between unit vectors, row-wise, in [0, pi]."""
    return np.arccos(np.clip(np.einsum("ij,ij->i", u, v), -1.0, 1.0))


def divergence(kappa, cos_i, d_in, d_out, limit):
    """Amplitude of a wave reflected by a surface of curvature kappa relative to a plane.

    The in-plane radius of the reflected wavefront rho obeys 1/rho = 1/d_in + 2 kappa/cos_i
    (mirror equation at oblique incidence; kappa > 0 convex); the vertical direction is
    unchanged (surfaces are vertical), so F = sqrt((d_in + d_out) / |d_in + d_out +
    2 kappa d_in d_out / cos_i|). A cylinder at normal incidence gives sqrt(R / (R + d)).
    """
    cos_i = np.maximum(cos_i, 1e-6)
    den = np.abs(d_in + d_out + 2.0 * kappa * d_in * d_out / cos_i)
    return np.minimum(np.sqrt((d_in + d_out) / np.maximum(den, 1e-12)), limit)


def absorption(params) -> float:
    """Air absorption as an exponent per metre of path: 10^(-dB/m L / 20) = exp(-this * L)."""
    return params.absorption_db_per_m / 20.0 * np.log(10.0)


@dataclass
class _Rays:
    """The fan of rays of a batch, one row per ray, updated bounce by bounce."""

    origin: np.ndarray       # (m, 2) where each ray starts its current leg
    direction: np.ndarray    # (m, 2) unit direction of that leg
    firing: np.ndarray       # (m,) the firing each ray belongs to
    receiver: np.ndarray     # (m, 2) that firing's receiver position
    rx_axis: np.ndarray      # (m, 2) unit vector of the receiver's line of sight
    gain: np.ndarray         # (m,) D(alpha_tx) times the reflection coefficients so far
    travelled: np.ndarray    # (m,) path length from the transmitter to the current origin
    launch: np.ndarray       # (m,) D(alpha_tx), the pattern at the ray's launch angle

    @classmethod
    def fan(cls, tx_xy, tx_los, rx_xy, rx_los, params) -> _Rays:
        """Rays evenly across the transmitter's beam: `n_rays` across the main lobe
        (|alpha| < theta0) and, with `side_lobes`, `n_side_rays` across each first side lobe."""
        c = params.c
        th0 = beam.theta0(c)
        k, n = params.n_rays, len(tx_xy)
        alpha = -th0 + (np.arange(k) + 0.5) * (2 * th0 / k)       # ray angles off the axis
        if params.side_lobes:
            edge, m = beam.second_null(c), params.n_side_rays
            side = th0 + (np.arange(m) + 0.5) * ((edge - th0) / m)
            alpha = np.concatenate([-side[::-1], alpha, side])
        k = len(alpha)
        firing = np.repeat(np.arange(n), k)
        d = np.tile(beam.pattern(alpha, c, params.side_lobes), n)
        return cls(origin=tx_xy[firing], direction=unit(np.repeat(tx_los, k) + np.tile(alpha, n)),
                   firing=firing, receiver=rx_xy[firing], rx_axis=unit(rx_los)[firing],
                   gain=d, travelled=np.zeros(n * k), launch=d.copy())


@dataclass
class _Bounce:
    """One order of reflection for the rays still alive (`alive` indexes the fan)."""

    alive: np.ndarray
    hit: dict               # `Scene.intersect` of the alive rays
    cos_i: np.ndarray       # cosine of the incidence angle
    mirror: np.ndarray      # the mirror (specular) direction after the hit
    travelled: np.ndarray   # path length from the transmitter to the hit

    def spread(self, n_rays):
        """(kappa, cos_i, travelled) over the whole fan (flat and unit elsewhere), for the
        divergence of later orders."""
        kap, cs, tr = np.zeros(n_rays), np.ones(n_rays), np.zeros(n_rays)
        kap[self.alive], cs[self.alive], tr[self.alive] = self.hit["kappa"], self.cos_i, self.travelled
        return kap, cs, tr


def _trace(scene, rays: _Rays, alive, scatter) -> _Bounce | None:
    """The next surface each alive ray hits (None when no ray hits anything); `scatter` is
    each material's share s of energy scattered out of the mirror direction."""
    hit = scene.intersect(rays.origin[alive], rays.direction[alive])
    ok = np.isfinite(hit["t"])
    if not ok.any():
        return None
    alive, hit = alive[ok], {key: v[ok] for key, v in hit.items()}
    d, normal = rays.direction[alive], hit["normal"]
    along = np.einsum("ij,ij->i", d, normal)
    rays.travelled[alive] += hit["t"]
    rays.gain[alive] *= scene.reflectance[hit["material"]]                 # R_k
    if scatter is not None:
        rays.gain[alive] *= np.sqrt(1.0 - scatter[hit["material"]])       # sqrt(1 - s_k)
    return _Bounce(alive, hit, np.abs(along), d - 2 * along[:, None] * normal,
                   rays.travelled[alive].copy())


def _echo_back(scene, rays: _Rays, bounce: _Bounce, earlier, params):
    """The echo from each hit straight back to the receiver: (amplitude, path length,
    distance back); the terms follow the module docstring's formula."""
    alive, hit = bounce.alive, bounce.hit
    back = rays.receiver[alive] - hit["point"]
    dist_back = np.linalg.norm(back, axis=1)
    w = back / np.maximum(dist_back, 1e-12)[:, None]           # direction to the receiver
    total = bounce.travelled + dist_back                         # L
    delta = angle_between(bounce.mirror, w)
    a = rays.gain[alive].copy()                                  # D(alpha_tx) prod R_k
    a *= np.exp(-0.5 * (delta / scene.lobe[hit["material"]]) ** 2)   # lobe(delta)
    d_rx = beam.pattern(angle_between(-w, rays.rx_axis[alive]), params.c, params.side_lobes)
    a *= d_rx                                                    # D(alpha_rx)
    a *= divergence(hit["kappa"], bounce.cos_i, bounce.travelled, dist_back,
                    params.focus_limit)                           # F of this surface
    for kap, cs, trav in earlier:                                # F of earlier surfaces
        a *= divergence(kap[alive], cs[alive], trav[alive], total - trav[alive], params.focus_limit)
    a *= np.exp(-absorption(params) * total)                     # air absorption over L
    return a, total, dist_back, d_rx, w


def _kinds(scene, order, first_prims, bounce, idx) -> np.ndarray:
    """Provenance of the candidates `idx` of this order: a first bounce is specular; a
    double bounce between two walls that meet (a corner's retro-reflection) is a corner
    echo; everything else is multipath."""
    if order == 1:
        return np.full(len(idx), SPECULAR)
    if order == 2:
        corner = scene.adjacent(first_prims[bounce.alive[idx]], bounce.hit["prim"][idx])
        return np.where(corner, CORNER, MULTIPATH)
    return np.full(len(idx), MULTIPATH)


class _Candidates:
    """Accumulates candidate echoes; `arrays` returns them as one dict of arrays."""

    def __init__(self, paths: bool):
        self.parts = {key: [] for key in ("firing", "length", "amplitude", "order", "kind")}
        self.vertices = [] if paths else None

    def add(self, firing, length, amplitude, order, kind, vertices=None):
        for key, v in (("firing", firing), ("length", length), ("amplitude", amplitude),
                       ("order", np.full(len(firing), order)), ("kind", kind)):
            self.parts[key].append(v)
        if self.vertices is not None:
            self.vertices += vertices

    def arrays(self) -> dict:
        out = {key: np.concatenate(v) if v else np.zeros(0, int if key in _INT_KEYS else float)
               for key, v in self.parts.items()}
        if self.vertices is not None:
            out["vertices"] = self.vertices
        return out


def echo_candidates(scene, tx_xy, tx_los, rx_xy, rx_los, params, paths: bool = False) -> dict:
    """Every echo of a batch of firings that reaches its receiver, with amplitude and path.

    Parameters
    ----------
    scene : Scene
    tx_xy, rx_xy : (n, 2) arrays
        Transmitter and receiver positions (equal for a monostatic firing).
    tx_los, rx_los : (n,) arrays
        Their line-of-sight angles, radians.
    params : SonarParams
    paths : bool
        Also return the vertices of each candidate's path (for figures).

    Returns
    -------
    dict of arrays, one row per candidate: ``firing`` (index into the batch), ``length``
    (acoustic path, m), ``amplitude``, ``order`` (0 = edge diffraction), ``kind`` (provenance
    code: specular, diffuse, corner, edge or multipath; diffuse candidates are kept down to
    threshold / `SPECKLE_HEADROOM` when `params.speckle` is on, since speckle may lift them) and, with `paths`, ``vertices`` (list of (k, 2)).
    """
    tx_xy, rx_xy = (np.asarray(v, float).reshape(-1, 2) for v in (tx_xy, rx_xy))
    tx_los, rx_los = (np.asarray(v, float).reshape(-1) for v in (tx_los, rx_los))
    rays = _Rays.fan(tx_xy, tx_los, rx_xy, rx_los, params)
    scatter = scattering(scene, params)
    # monostatic firings (transmitter = receiver) also hear rough surfaces back along mirrors
    monostatic = (np.all(tx_xy == rx_xy, axis=1) & (tx_los == rx_los))[rays.firing]
    floor = params.threshold / (SPECKLE_HEADROOM if params.speckle else 1.0)
    out = _Candidates(paths)
    alive = np.arange(len(rays.firing))
    earlier, first_prims, corners = [], None, [rays.origin.copy()]
    for order in range(1, params.max_order + 1):
        bounce = _trace(scene, rays, alive, scatter)
        if bounce is None:
            break
        a, total, dist_back, d_rx, w = _echo_back(scene, rays, bounce, earlier, params)
        # a candidate must be detectable and its return path clear
        idx = np.flatnonzero((a >= params.threshold) & (dist_back > 1e-9))
        _add_clear(out, scene, rays, bounce, idx, a, total, order,
                   lambda i, o=order, f=first_prims, b=bounce: _kinds(scene, o, f, b, i), corners)
        if scatter is not None and (params.diffuse_max_order is None
                                    or order <= params.diffuse_max_order):
            # the rough-surface echo of this hit: straight back to the receiver, and (beyond
            # the first surface, monostatic firings) back along the mirrors it came by
            kind = DIFFUSE if order == 1 else MULTIPATH
            ad = diffuse_amplitude(rays, bounce, scatter, d_rx, w, earlier, total, params)
            idx = np.flatnonzero((ad >= floor) & (dist_back > 1e-9))
            _add_clear(out, scene, rays, bounce, idx, ad, total, order,
                       lambda i, k=kind: np.full(len(i), k), corners)
            if order > 1 and monostatic[bounce.alive].any():
                ar, length = diffuse_retrace(scene, rays, bounce, scatter, earlier, params)
                idx = np.flatnonzero((ar >= floor) & monostatic[bounce.alive])
                _add_clear(out, scene, rays, bounce, idx, ar, length, order,
                           lambda i: np.full(len(i), MULTIPATH), corners, retrace=True)
        # remember this bounce for later orders, then reflect
        earlier.append(bounce.spread(len(rays.firing)))
        if order == 1:
            first_prims = np.full(len(rays.firing), -1)
            first_prims[bounce.alive] = bounce.hit["prim"]
        point = np.full((len(rays.firing), 2), np.nan)
        point[bounce.alive] = bounce.hit["point"]
        corners.append(point)
        rays.origin[bounce.alive] = bounce.hit["point"]
        rays.direction[bounce.alive] = bounce.mirror
        alive = bounce.alive
    edge_candidates(scene, tx_xy, tx_los, rx_xy, rx_los, params, out)
    return out.arrays()


def _add_clear(out, scene, rays, bounce, idx, amplitude, total, order, kinds, corners,
               retrace: bool = False) -> None:
    """Add the candidates `idx` of this bounce whose way back to the receiver is clear (a
    `retrace` goes back the way the ray came, clear by construction)."""
    if len(idx) and not retrace:
        idx = idx[~scene.blocked(bounce.hit["point"][idx], rays.receiver[bounce.alive][idx])]
    if not len(idx):
        return
    ray_ids = bounce.alive[idx]
    vertices = None
    if out.vertices is not None:
        back = [c[ray_ids] for c in corners[1:][::-1]] if retrace else []
        legs = ([c[ray_ids] for c in corners] + [bounce.hit["point"][idx]] + back
                + [rays.receiver[ray_ids]])
        vertices = [np.array([leg[q] for leg in legs]) for q in range(len(idx))]
    out.add(rays.firing[ray_ids], total[idx], amplitude[idx], order, kinds(idx), vertices)


def scattering(scene, params) -> np.ndarray | None:
    """Each material's share s of reflected energy that its roughness scatters out of the
    mirror direction (`Material.scattering`, times `params.backscatter`, at most 1); None
    when the rough-surface term is off (`backscatter` = 0: the specular-only model)."""
    if params.backscatter == 0:
        return None
    k = beam.wavenumber(params.c)
    s = np.array([m.scattering(k) for m in scene.materials]) * params.backscatter
    return np.minimum(s, 1.0)


def _lambert(s, cos_i, cos_o, d_in, d_out, params):
    """The rough-surface factor of an echo scattered at incidence i towards o, after d_in
    and before d_out metres, relative to a mirror echo of the whole path (docs/model.md 2.2):
    sqrt((s / pi) cos i cos o W d_rho L^2 / (sin i (d_in d_out)^(3/2))), L = d_in + d_out."""
    width = beam.two_way_width(params.c)
    sin_i = np.maximum(np.sqrt(np.maximum(1.0 - cos_i ** 2, 0.0)), width / (2.0 * np.pi))
    cell = params.c * params.pulse_cycles / beam.F0 / 2.0
    d_in, d_out = np.maximum(d_in, 1e-3), np.maximum(d_out, 1e-3)
    return np.sqrt(s / np.pi * cos_i * cos_o * width * cell * (d_in + d_out) ** 2
                   / (sin_i * (d_in * d_out) ** 1.5))


def diffuse_amplitude(rays: _Rays, bounce: _Bounce, scatter, d_rx, w, earlier, total, params):
    """Rough-surface echo of each hit straight back to the receiver, relative to a head-on
    mirror echo (the module docstring's normalisation), before speckle (docs/model.md 2.2).

    Lambert's law spreads the scattered share s of the reflected energy over the half-space,
    bistatic scattering coefficient mu cos(i) cos(o) with mu = s R^2 / pi. The echo heard at
    range rho is the sum over the strip of surface that one pulse insonifies: the range cell
    of depth d_rho = c T_pulse / 2, as high as the two-way beam (`beam.two_way_width` W at
    range rho) and d_rho / sin(i) long, at incidence i. Relative to the mirror echo of the
    same surface head on (intensity ~ R^2 / (2 rho)^2), a first hit's echo is

        a_d = D(alpha_tx) D(alpha_rx) R sqrt(cos i cos o) sqrt(4 s W d_rho / (pi rho sin i))
              * 10^(-alpha_air L / 20),

    sin i bounded below by W / (2 pi) (near normal incidence the strip is the whole annulus
    around the foot of the perpendicular, where the mirror echo arrives first anyway); a
    later hit's carries the earlier surfaces' losses and divergence, with rho replaced by its
    distances from the transmitter's image and to the receiver (`_lambert`).
    """
    alive, hit = bounce.alive, bounce.hit
    s = scatter[hit["material"]]
    gain = rays.gain[alive] / np.sqrt(np.maximum(1.0 - s, 1e-12))     # D(alpha_tx) prod R
    cos_o = np.abs(np.einsum("ij,ij->i", w, hit["normal"]))
    a = gain * d_rx * _lambert(s, bounce.cos_i, cos_o, bounce.travelled, total - bounce.travelled,
                               params)
    for kap, cs, trav in earlier:                                # F of earlier surfaces
        a *= divergence(kap[alive], cs[alive], trav[alive], total - trav[alive], params.focus_limit)
    return a * np.exp(-absorption(params) * total)


def diffuse_retrace(scene, rays: _Rays, bounce: _Bounce, scatter, earlier, params):
    """Rough-surface echo of each later hit (order >= 2) back along the mirrors the ray came
    by, for a monostatic firing: the backscatter of the surface's image seen through them.

    Returns (amplitude, path length 2 d), d the ray's path to the hit: D(alpha)^2 P^2 R_k x
    the rough-surface factor at d (`_lambert` with d_in = d_out = d, o = i), P the product of
    the earlier reflections (R_j sqrt(1 - s_j)), each earlier curved surface's divergence
    twice (in and out), and air absorption over 2 d.
    """
    alive, hit = bounce.alive, bounce.hit
    s = scatter[hit["material"]]
    r_k = scene.reflectance[hit["material"]]
    d_tx = rays.launch[alive]
    # rays.gain = D(alpha) P R_k sqrt(1 - s_k)
    p = rays.gain[alive] / (np.maximum(d_tx, 1e-300) * r_k * np.sqrt(np.maximum(1.0 - s, 1e-12)))
    d = bounce.travelled
    length = 2.0 * d
    a = d_tx ** 2 * p ** 2 * r_k * _lambert(s, bounce.cos_i, bounce.cos_i, d, d, params)
    for kap, cs, trav in earlier:
        a *= divergence(kap[alive], cs[alive], trav[alive], length - trav[alive],
                        params.focus_limit) ** 2
    return a * np.exp(-absorption(params) * length), length


def edge_candidates(scene, tx_xy, tx_los, rx_xy, rx_los, params, out: _Candidates) -> None:
    """Diffraction from edge points: range |s - e|, weak (`edge_gain`), only near the axis;
    the diffracted wave spreads from a line, so relative to a plane it falls as 1/sqrt(r)."""
    if not len(scene.edges) or params.edge_gain == 0:
        return
    c = params.c
    n, n_edges = len(tx_xy), len(scene.edges)
    f = np.repeat(np.arange(n), n_edges)
    e = np.tile(scene.edges, (n, 1))
    v_tx, v_rx = e - tx_xy[f], e - rx_xy[f]
    l_tx, l_rx = np.linalg.norm(v_tx, axis=1), np.linalg.norm(v_rx, axis=1)
    a_tx = angle_between(v_tx / l_tx[:, None], unit(tx_los)[f])
    a_rx = angle_between(v_rx / l_rx[:, None], unit(rx_los)[f])
    total = l_tx + l_rx
    a = (beam.pattern(a_tx, c, params.side_lobes) * beam.pattern(a_rx, c, params.side_lobes)
         * params.edge_gain
         / np.sqrt(np.maximum(total / 2.0, 1e-3)) * np.exp(-absorption(params) * total))
    idx = np.flatnonzero(a >= params.threshold)
    if len(idx):
        clear = ~scene.blocked(e[idx], tx_xy[f[idx]]) & ~scene.blocked(e[idx], rx_xy[f[idx]])
        idx = idx[clear]
    if not len(idx):
        return
    vertices = None
    if out.vertices is not None:
        vertices = [np.array([tx_xy[f[q]], e[q], rx_xy[f[q]]]) for q in idx]
    out.add(f[idx], total[idx], a[idx], 0, np.full(len(idx), EDGE), vertices)


__all__ = ["SPECULAR", "DIFFUSE", "CORNER", "EDGE", "MULTIPATH", "CROSSTALK", "ERRONEOUS", "NONE",
           "SPECKLE_HEADROOM", "unit", "angle_between", "divergence", "absorption", "scattering",
           "diffuse_amplitude", "diffuse_retrace", "echo_candidates", "edge_candidates"]
