"""Terrains: the one distance function the NLP sees (Eqs. 16-17).

A terrain gives, for a contact point at world (p_x, p_z):

* ``distance(px, pz)`` -> ``Phi`` (Eq. 16: the height of the point above the
  surface, measured vertically), vectorised over arrays;
* ``distance_grad(px, pz)`` -> ``(dPhi/dpx, dPhi/dpz)``;
* ``angle``: the surface inclination (rad) that sets the contact frame
  (tangent ``t = (cos a, sin a)``, normal ``n = (-sin a, cos a)``), in which
  the friction cone and the force split of Eq. 13 are written;
* the periodic offset of one step: the base rises by
  ``step_slope * dx + step_height`` over a step of length ``dx``, and, if
  ``step_run`` is not None, the step length must equal it;
* ``planar``: whether ``Phi`` is affine in (p_x, p_z). On a planar terrain a
  straight sole clears the surface when its heel and toe do; otherwise the NLP
  also keeps points of the sole between them above the surface;
* ``default_pitch_range()``: the torso pitch bounds the paper uses on it.

Contact frame. The NLP writes the friction cone and the force split of Eq. 13
in one frame per terrain: the frame of the surface the feet stand on (the
slope of a ramp, the level treads of a staircase). The paper writes Eq. 13 for
flat ground, where this frame is the world's; on a ramp, splitting the force
along world axes would apply the cone to the wrong components (a foot standing
still on a 0.2 rad slope needs a world-horizontal force of 0.2 of its normal
load from friction while its surface-tangential force is zero... the cone must
bound the latter). ``GaitResult.contact_forces`` are always world (x, z).

Terrain objects are immutable, picklable, compare by value and have a
``repr`` that recreates them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class Terrain:
    angle: float = 0.0
    step_slope: float = 0.0
    step_height: float = 0.0
    step_run: float | None = None

    def distance(self, px, pz):
        raise NotImplementedError

    def distance_grad(self, px, pz):
        raise NotImplementedError

    def height(self, px):
        """Surface height at px (for plots and verification)."""
        return -self.distance(np.asarray(px, float), np.zeros_like(np.asarray(px, float)))

    planar: bool = True

    def height_range(self, x0: float, x1: float):
        """(lowest, highest) surface height over x in [x0, x1] (m)."""
        h = self.height(np.linspace(x0, x1, 401))
        return float(h.min()), float(h.max())

    def segments(self, x0: float, x1: float) -> list:
        """The real surface over [x0, x1] as straight pieces ``(xa, za, xb, zb)`` in order (a
        planar terrain: one; a staircase: its treads, Eq. 17's literal profile), for a course
        laid out of terrains (:class:`Course`) and the simulator's geometry."""
        if not self.planar:
            raise NotImplementedError(f"{self!r}: no straight pieces")
        za, zb = self.height(np.array([x0, x1]))
        return [(float(x0), float(za), float(x1), float(zb))]

    @property
    def riser_height(self) -> float:
        """The largest riser (m, >= 0): a smooth profile may sit ``exp(-7)`` of it below the
        real corner (``verify`` allows for it)."""
        return 0.0

    def frame(self):
        """(t, n): the contact frame's tangent and normal, world (x, z)."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([c, s]), np.array([-s, c])

    def normal(self, px, pz=None):
        """Unit surface normal at the points (world x, z), shape (..., 2).

        The surface a foot stands on; at a stair edge (where no foot stands)
        this is still the tread's normal."""
        px = np.asarray(px, float)
        return np.broadcast_to(self.frame()[1], px.shape + (2,)).copy()

    def tangent(self, px, pz=None):
        """Unit surface tangent (pointing forward) at the points, shape (..., 2)."""
        px = np.asarray(px, float)
        return np.broadcast_to(self.frame()[0], px.shape + (2,)).copy()

    def default_pitch_range(self, flat=(-0.15, 0.15)):
        """Torso pitch bounds (rad) the paper uses on this terrain."""
        return tuple(flat)


@dataclass(frozen=True)
class Flat(Terrain):
    """Level ground at z = 0."""

    def distance(self, px, pz):
        return np.asarray(pz, float) * 1.0

    def height_range(self, x0, x1):
        return 0.0, 0.0

    def distance_grad(self, px, pz):
        px = np.asarray(px, float)
        return np.zeros_like(px), np.ones_like(px)

    def __repr__(self):
        return "Flat()"


@dataclass(frozen=True)
class Ramp(Terrain):
    """A plane through the origin inclined by ``alpha`` (rad, > 0 uphill).

    ``Phi = p_z - p_x tan(alpha)`` (Eq. 16 with h = 0).
    """

    alpha: float = 0.0

    def __post_init__(self):
        if (isinstance(self.alpha, bool) or not isinstance(self.alpha, (int, float))
                or not math.isfinite(self.alpha) or abs(self.alpha) >= 0.6):
            raise ValueError(f"alpha: expected a slope in (-0.6, 0.6) rad, got {self.alpha!r}")

    def default_pitch_range(self, flat=(-0.15, 0.15)):
        """The paper: "for slope walking the range is [-alpha, alpha]".

        Read as a widening of the flat range: ``+-max(|alpha|, 0.15)``. Taken
        literally, ``[-|alpha|, |alpha|]`` would make the 0.1 rad ramps' range
        narrower than flat ground's and ``Ramp(0)`` a torso fixed upright,
        while the sentence's purpose is to let the torso lean on slopes. The
        literal reading is ``pitch_range=(-abs(a), abs(a))``.
        """
        lo, hi = flat
        a = abs(float(self.alpha))
        return (min(lo, -a), max(hi, a))

    @property
    def angle(self):
        return float(self.alpha)

    @property
    def step_slope(self):
        return math.tan(self.alpha)

    def distance(self, px, pz):
        return np.asarray(pz, float) - np.asarray(px, float) * math.tan(self.alpha)

    def height_range(self, x0, x1):
        a, b = x0 * math.tan(self.alpha), x1 * math.tan(self.alpha)
        return min(a, b), max(a, b)

    def distance_grad(self, px, pz):
        px = np.asarray(px, float)
        return np.full_like(px, -math.tan(self.alpha)), np.ones_like(px)

    def __repr__(self):
        return f"Ramp({self.alpha!r})"


PROFILES = ("smooth", "literal", "ramp")
#: the smooth profile's blend sits this many sharpness widths off the edge
SMOOTH_OFFSET = 7.0


def _logistic(z):
    return 0.5 * (1.0 + np.tanh(0.5 * z))


@dataclass(frozen=True)
class Stairs(Terrain):
    """A staircase of treads ``w`` deep rising ``h`` each (Eq. 17).

    ``Phi = p_z - h_stair(p_x)`` (Eq. 16 with alpha = 0), with tread j
    spanning ``[w_back + j w, w_front + j w)`` at height ``j h``.

    Where x = 0 is: the stance toe (left toe) at the first node of D1 stands on
    tread 0, so ``w_back < -foot length`` and ``w_front > 0``; the swing foot
    lifts off tread -1 and lands on tread +1, and one step advances exactly
    ``(w, h)`` (``step_run = w``, ``step_height = h``). Over the three treads a
    step touches this is the paper's Eq. 17 (-h behind ``w_back``, 0 between,
    +h ahead of ``w_front``); further treads continue the staircase.

    Parameters
    ----------
    h : float
        Riser height (m), > 0 ascent, < 0 descent. ``h = 0`` is flat ground:
        no tread geometry, no fixed step run (``Stairs(0)`` gives exactly the
        ``Flat()`` NLP).
    w : float, default 0.5
        Tread depth (m), the paper's w.
    w_front : float or None, default None
        x of the front edge of tread 0 (m), the paper's w_front; default
        ``0.3 w`` (0.15 m for w = 0.5: AMBER 3's 0.203 m foot then stands with
        0.15 m to spare before and behind on both treads). ``w_back = w_front - w``.
    profile : {"smooth", "literal"}, default "smooth"
        ``"literal"``: Eq. 17's step function, whose derivative is zero except
        at the edges (the solver does not see the step coming).
        ``"ramp"``: the staircase's mean slope ``h / w`` through the tread
        centres, a planar stand-in that :func:`amber_opt.solve_gait` solves
        first from a random guess (see :meth:`softened`).
        ``"smooth"``: each edge a logistic blend ``h sigma((x - e') / sharpness)``
        placed on the lower tread's side of the edge, ``e' = e - sign(h) 7
        sharpness``, so that the smooth surface contains the real one: it is
        never more than ``exp(-7) |h|`` (0.09 mm for 0.1 m risers) below the
        literal profile, so a foot that clears it clears the riser's corner.
    sharpness : float, default 0.005
        Width of the smooth profile's blend (m): 90 % of the rise happens over
        ``4.4 sharpness``, ending ``4.8 sharpness`` before the riser on ascent
        (after it on descent); feet standing on a tread must keep
        ``12 sharpness`` (6 cm) from its edges. At most w / 10.
    offset : float or None, default None
        How far the blend sits on the lower tread's side of the edge (m);
        None: ``7 sharpness`` (see ``profile``). 0 centres the blend on the
        edge (a softer staircase for a preliminary solve stage; it cuts the
        corners).
    """

    h: float = 0.0
    w: float = 0.5
    w_front: float | None = None
    profile: str = "smooth"
    sharpness: float = 0.005
    offset: float | None = None

    def __post_init__(self):
        def num(name, v):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{name}: expected a finite number, got {v!r}")
        num("h", self.h)
        num("w", self.w)
        if abs(self.h) > 0.3:
            raise ValueError(f"h: expected a riser height within +-0.3 m, got {self.h!r}")
        if not self.w > 0.05:
            raise ValueError(f"w: expected a tread depth > 0.05 m, got {self.w!r}")
        if self.w_front is not None:
            num("w_front", self.w_front)
            if not 0 < self.w_front < self.w:
                raise ValueError(f"w_front: expected 0 < w_front < w={self.w}, got {self.w_front!r}")
        if self.profile not in PROFILES:
            raise ValueError(f"profile: expected one of {PROFILES}, got {self.profile!r}")
        num("sharpness", self.sharpness)
        if not 0 < self.sharpness <= 0.1 * self.w:
            raise ValueError(f"sharpness: expected 0 < sharpness <= {0.1 * self.w:g} m (w / 10), "
                             f"got {self.sharpness!r}")
        if self.offset is not None:
            num("offset", self.offset)
            if not 0 <= self.offset < 0.5 * self.w:
                raise ValueError(f"offset: expected 0 <= offset < {0.5 * self.w:g} m, got {self.offset!r}")

    # geometry
    @property
    def front(self) -> float:
        return 0.3 * self.w if self.w_front is None else float(self.w_front)

    @property
    def back(self) -> float:
        """The paper's w_back."""
        return self.front - self.w

    @property
    def planar(self):
        return self.h == 0 or self.profile == "ramp"

    def softened(self):
        """The planar stand-in solved first (None when this is planar already).

        A random guess puts the feet anywhere along x; on the real staircase
        a foot that starts across an edge stays there (the distance is flat on
        both sides, so the restoration phase has no direction to move it:
        measured, 3 of 3 seeds Infeasible_Problem_Detected on Stairs(0.08) at
        nodes (9, 9, 9, 3), the stance foot straddling the riser behind it).
        On the mean slope the feet can slide to where the anchor and the step
        run put them, which is mid-tread; the staircase is then solved from
        there.
        """
        if self.planar:
            return None
        import dataclasses
        return dataclasses.replace(self, profile="ramp", offset=None)

    @property
    def step_height(self):
        return float(self.h)

    @property
    def step_run(self):
        return None if self.h == 0 else float(self.w)

    def edges(self, lo=-3.0, hi=4.0):
        """x of the risers between lo and hi (m)."""
        j = np.arange(math.floor((lo - self.back) / self.w), math.ceil((hi - self.back) / self.w) + 1)
        e = self.back + j * self.w
        return e[(e >= lo) & (e <= hi)]

    def segments(self, x0, x1):
        """The treads over [x0, x1] (the literal profile), ``(xa, z, xb, z)`` each."""
        if self.h == 0:
            return [(float(x0), 0.0, float(x1), 0.0)]
        cuts = np.r_[x0, self.edges(x0, x1)[(self.edges(x0, x1) > x0) & (self.edges(x0, x1) < x1)], x1]
        out = []
        for a, b in zip(cuts[:-1], cuts[1:]):
            z = self.h * float(self.tread(0.5 * (a + b)))
            out.append((float(a), z, float(b), z))
        return out

    @property
    def riser_height(self):
        return abs(float(self.h))

    def literal(self) -> "Stairs":
        """The same staircase with Eq. 17's step profile (the real geometry)."""
        import dataclasses
        return dataclasses.replace(self, profile="literal")

    def tread(self, px):
        """Index j of the tread under px (the literal profile)."""
        return np.floor((np.asarray(px, float) - self.back) / self.w)

    def _steps(self, px):
        """h_stair(px) and its derivative."""
        px = np.asarray(px, float)
        if self.h == 0:
            return np.zeros_like(px), np.zeros_like(px)
        if self.profile == "literal":
            return self.h * self.tread(px), np.zeros_like(px)
        if self.profile == "ramp":
            slope = self.h / self.w
            return slope * (px - 0.5 * (self.back + self.front)), np.full_like(px, slope)
        # smooth: the literal level of the nearest edge's lower tread plus a
        # logistic for that edge and its three neighbours on each side (the
        # omitted edges are >= 2.5 w away: their tails are below 2e-11 h for
        # sharpness <= w / 10, below 1e-100 h at the default)
        s = self.sharpness
        off = SMOOTH_OFFSET * s if self.offset is None else float(self.offset)
        shift = -math.copysign(off, self.h)
        k = np.round((px - self.back - shift) / self.w)  # nearest edge index
        j = k[..., None] + np.arange(-3, 4)              # edges k-3 .. k+3
        z = (px[..., None] - (self.back + shift + j * self.w)) / s
        sig = _logistic(z)
        base = k - 4                                     # tread below edge k-3
        height = self.h * (base + sig.sum(-1))
        dheight = self.h * (sig * (1 - sig)).sum(-1) / s
        return height, dheight

    def distance(self, px, pz):
        return np.asarray(pz, float) - self._steps(px)[0]

    def distance_grad(self, px, pz):
        d = self._steps(px)[1]
        return -d, np.ones_like(d)

    def __repr__(self):
        args = [repr(self.h)]
        if self.w != 0.5:
            args.append(f"w={self.w!r}")
        if self.w_front is not None:
            args.append(f"w_front={self.w_front!r}")
        if self.profile != "smooth":
            args.append(f"profile={self.profile!r}")
        if self.sharpness != 0.005:
            args.append(f"sharpness={self.sharpness!r}")
        if self.offset is not None:
            args.append(f"offset={self.offset!r}")
        return f"Stairs({', '.join(args)})"


@dataclass(frozen=True)
class Course(Terrain):
    """Terrains one after another: a surface of straight pieces ``(xa, za, xb, zb)``, in order
    and touching in x (``xb`` of one is ``xa`` of the next; z may jump there, a riser), the end
    pieces continued beyond the course's ends.

    With ``sharpness`` 0 (the default) the surface is the pieces themselves: the geometry
    :func:`amber_opt.sim.course.plan_course` lays out and the simulator builds. With
    ``sharpness`` s > 0 it is smooth, for the NLP (a transition step solved on the course's
    surface, :mod:`amber_opt.transition`): written as the first piece's line plus, at each
    junction x_k, the slope change times ``s softplus((x - x_k) / s)`` and the jump times a
    logistic of width s placed ``7 s`` on the lower side of the riser (as a smooth staircase,
    :class:`Stairs`, so that the smooth surface contains the real riser). ``literal()`` is the
    pieces. The contact frame the NLP uses is the first piece's (``angle``); ``normal`` and
    ``tangent`` are per point.
    """

    pieces: tuple = ()
    sharpness: float = 0.0

    def __post_init__(self):
        try:
            p = np.asarray(self.pieces, float)
        except (TypeError, ValueError):
            raise ValueError(f"pieces: expected (xa, za, xb, zb) tuples, got {self.pieces!r}") from None
        if p.ndim != 2 or p.shape[1] != 4 or len(p) == 0 or not np.all(np.isfinite(p)):
            raise ValueError(f"pieces: expected at least one finite (xa, za, xb, zb), got {self.pieces!r}")
        if np.any(p[:, 2] <= p[:, 0]) or np.any(np.abs(p[1:, 0] - p[:-1, 2]) > 1e-9):
            raise ValueError("pieces: each must end (xb > xa) where the next begins")
        sh = self.sharpness
        if isinstance(sh, bool) or not isinstance(sh, (int, float)) or not 0 <= sh <= 0.05:
            raise ValueError(f"sharpness: expected a width in [0, 0.05] m, got {sh!r}")
        object.__setattr__(self, "pieces", tuple(tuple(float(v) for v in row) for row in p))
        object.__setattr__(self, "sharpness", float(sh))

    planar = False

    @property
    def riser_height(self):
        p, m = self._lines()
        jumps = p[1:, 1] - (p[:-1, 1] + m[:-1] * (p[1:, 0] - p[:-1, 0]))
        return float(np.abs(jumps).max(initial=0.0))

    def literal(self) -> "Course":
        """The pieces themselves (sharpness 0)."""
        import dataclasses
        return dataclasses.replace(self, sharpness=0.0)

    def _lines(self):
        p = np.asarray(self.pieces)
        slope = (p[:, 3] - p[:, 1]) / (p[:, 2] - p[:, 0])
        return p, slope

    def _profile(self, px):
        """(height, slope) at px."""
        px = np.asarray(px, float)
        p, m = self._lines()
        if self.sharpness == 0:
            i = np.clip(np.searchsorted(p[:, 0], px, side="right") - 1, 0, len(p) - 1)
            return p[i, 1] + m[i] * (px - p[i, 0]), m[i] + 0.0 * px
        s = self.sharpness
        h = p[0, 1] + m[0] * (px - p[0, 0])
        dh = np.full_like(px, m[0])
        for k in range(1, len(p)):
            xk = p[k, 0]
            jump = p[k, 1] - (p[k - 1, 1] + m[k - 1] * (xk - p[k - 1, 0]))
            dm = m[k] - m[k - 1]
            z = (px - xk) / s
            h = h + dm * s * np.logaddexp(0.0, z)
            dh = dh + dm * _logistic(z)
            if jump != 0:
                zc = (px - (xk - math.copysign(SMOOTH_OFFSET * s, jump))) / s
                sig = _logistic(zc)
                h = h + jump * sig
                dh = dh + jump * sig * (1 - sig) / s
        return h, dh

    def height(self, px):
        return self._profile(px)[0]

    def height_range(self, x0, x1):
        xs = [x for x in np.asarray(self.pieces)[:, [0, 2]].ravel() if x0 < x < x1]
        h = np.r_[self.height(np.linspace(x0, x1, 401)), self.height(np.asarray(xs) - 1e-9),
                  self.height(np.asarray(xs))]
        return float(h.min()), float(h.max())

    def distance(self, px, pz):
        return np.asarray(pz, float) - self._profile(px)[0]

    def distance_grad(self, px, pz):
        slope = np.broadcast_to(self._profile(px)[1], np.shape(px)).astype(float)
        return -slope, np.ones_like(slope)

    def segments(self, x0, x1):
        out = []
        last = len(self.pieces) - 1
        for k, (xa, za, xb, zb) in enumerate(self.pieces):
            a = x0 if k == 0 else max(xa, x0)   # the end pieces continue beyond the course
            b = x1 if k == last else min(xb, x1)
            if b > a:
                slope = (zb - za) / (xb - xa)
                out.append((float(a), za + slope * (a - xa), float(b), za + slope * (b - xa)))
        return out

    def tangent(self, px, pz=None):
        s = np.asarray(self._profile(px)[1], float)
        n = np.hypot(1.0, s)
        return np.stack([1.0 / n, s / n], -1)

    def normal(self, px, pz=None):
        t = self.tangent(px)
        return np.stack([-t[..., 1], t[..., 0]], -1)

    @property
    def angle(self):
        xa, za, xb, zb = self.pieces[0]
        return math.atan2(zb - za, xb - xa)

    def __repr__(self):
        extra = f", sharpness={self.sharpness!r}" if self.sharpness else ""
        return f"Course({self.pieces!r}{extra})"


def parse_terrain(text: str, name: str = "terrain") -> Terrain:
    """A terrain from the command-line spelling.

    ``flat`` | ``ramp:ALPHA`` (rad) | ``stairs:H[,W[,PROFILE]]`` (m, m,
    smooth|literal); errors name ``name`` and the text.
    """
    if not isinstance(text, str):
        raise ValueError(f"{name}: expected text such as flat, ramp:0.1 or stairs:0.08,0.5, got {text!r}")
    t = text.strip().lower()
    if t == "flat":
        return Flat()
    kind, sep, rest = t.partition(":")
    if kind == "ramp" and sep:
        try:
            alpha = float(rest)
        except ValueError:
            raise ValueError(f"{name}: ramp needs a slope in rad, e.g. ramp:0.1, got {text!r}") from None
        try:
            return Ramp(alpha)
        except ValueError as e:
            raise ValueError(f"{name}: {e} (from {text!r})") from None
    if kind == "stairs" and sep:
        parts = [p.strip() for p in rest.split(",")]
        if not 1 <= len(parts) <= 3:
            raise ValueError(f"{name}: stairs:H[,W[,PROFILE]], e.g. stairs:0.08,0.5, got {text!r}")
        try:
            nums = [float(p) for p in parts[:2]]
        except ValueError:
            raise ValueError(f"{name}: stairs needs a height and optional tread depth in m, "
                             f"e.g. stairs:-0.1,0.5, got {text!r}") from None
        kw = dict(h=nums[0])
        if len(nums) > 1:
            kw["w"] = nums[1]
        if len(parts) == 3:
            kw["profile"] = parts[2]
        try:
            return Stairs(**kw)
        except ValueError as e:
            raise ValueError(f"{name}: {e} (from {text!r})") from None
    raise ValueError(f"{name}: expected flat, ramp:ALPHA or stairs:H[,W], got {text!r}")


def as_terrain(t) -> Terrain:
    if isinstance(t, Terrain):
        return t
    raise TypeError(f"terrain: expected a Terrain (Flat(), Ramp(alpha), Stairs(h)), got {t!r}")


def terrain_from_repr(text: str) -> Terrain:
    """Recreate a terrain from its repr (results and sweep stores record it), e.g.
    ``"Ramp(0.1)"``, ``"Stairs(0.08, w=0.5, profile='literal')"``: a call of one of this
    module's terrain classes with literal arguments, parsed (nothing is evaluated)."""
    import ast
    classes = {c.__name__: c for c in (Flat, Ramp, Stairs, Course)}
    try:
        node = ast.parse(str(text).strip(), mode="eval").body
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in classes):
            raise ValueError
        args = [ast.literal_eval(a) for a in node.args]
        kwargs = {k.arg: ast.literal_eval(k.value) for k in node.keywords if k.arg is not None}
        if len(kwargs) != len(node.keywords):
            raise ValueError
    except (SyntaxError, ValueError, TypeError):
        raise ValueError(f"terrain: {text!r} is not a terrain's repr (expected e.g. Flat(), Ramp(0.1), "
                         "Stairs(0.08, w=0.5))") from None
    return as_terrain(classes[node.func.id](*args, **kwargs))