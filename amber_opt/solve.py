"""solve_gait: a periodic step solved from a seeded guess, its stages, its restarts at the
iteration cap and its refinement, and the GaitResult built from the solution. The IPOPT adapter
(options, callbacks, statuses) is :mod:`amber_opt.ipopt`."""
from __future__ import annotations

import numpy as np

from .hermite_simpson import cost_of_transport
from .ipopt import DEFAULT_IPOPT, STATUS_TEXT, run_ipopt  # noqa: F401  (public names of this module)
from .machine import machine_id
from .model import RobotModel
from .nlp import GaitNLP
from .nlp.settings import costed_actuators, fill_added_defaults
from .result import GaitResult
from .terrain import Flat, as_terrain, terrain_from_repr
from .validation import check_number

__all__ = ["solve_gait", "GaitResult", "build_result", "physical_cot", "DEFAULT_IPOPT", "STATUS_TEXT",
           "terrain_from_repr"]

def _check_guess(initial_guess, nlp):
    """x0 from ``initial_guess``: a GaitResult (at any node counts: resampled,
    :func:`amber_opt.nlp.guess.guess_from_gait`) or a vector of length ``nlp.n``."""
    if initial_guess is None:
        return None
    if isinstance(initial_guess, GaitResult):
        from .nlp.guess import guess_from_gait
        return guess_from_gait(nlp, initial_guess)
    if isinstance(initial_guess, (str, bytes)) or hasattr(initial_guess, "__fspath__"):
        raise TypeError(f"initial_guess: expected a GaitResult (GaitResult.load(path) reads a file) or a vector, "
                        f"got the path {str(initial_guess)!r}")
    try:
        x = np.asarray(initial_guess, float)
    except (TypeError, ValueError):
        raise TypeError(f"initial_guess: expected a GaitResult or a vector of length {nlp.n}, "
                        f"got {type(initial_guess).__name__}") from None
    if x.ndim != 1 or x.shape[0] != nlp.n:
        raise ValueError(f"initial_guess: expected a GaitResult or a vector of length {nlp.n}, got shape {x.shape}")
    return x


def solve_gait(terrain=None, seed: int = 0, nodes=(21, 21, 21, 5), initial_guess=None,
               ipopt_options: dict | None = None, robot: RobotModel | None = None,
               guess: str = "rand", scaling: bool = True, progress=None, stages=None,
               soften: bool = True, preset: str | None = None, sequence=None, **settings) -> GaitResult:
    """Solve one periodic walking step on ``terrain`` from a seeded random guess.

    Parameters
    ----------
    terrain : Terrain, default Flat()
    seed : int
        Seed of the random initial guess (ignored when ``initial_guess`` is given).
    nodes : tuple of odd int
        Collocation nodes per domain.
    initial_guess : GaitResult or array, optional
        Warm start. A GaitResult may come from other node counts or another
        terrain: it is resampled through its collocation polynomials
        (:func:`amber_opt.nlp.guess.guess_from_gait`); ``seed`` is then unused.
    ipopt_options : dict, optional
        Passed to IPOPT over :data:`DEFAULT_IPOPT`.
    robot : RobotModel, optional
    guess : {"rand", "uniform"}
        Kind of random guess (:meth:`GaitNLP.random_guess`).
    scaling : bool or str
        Use :meth:`GaitNLP.scaling` (IPOPT user scaling): True or "basic";
        False for IPOPT's own gradient-based scaling.
    progress : callable(iter, obj, inf_pr, inf_du), optional
    stages : list of dict, optional
        Preliminary solves, each a dict of setting overrides (e.g.
        ``[{"band_position": 1e-3, "band_velocity": 1e-2}]``), optionally with
        a ``"terrain"`` to solve instead (e.g. a softer staircase); each stage
        warm-starts the next, the last solve uses ``settings``. Iterations and
        time are summed; the status is the final solve's. A preliminary stage
        that fails still hands its iterate on.
    soften : bool, default True
        On a terrain with a planar stand-in (``terrain.softened()``: stairs'
        mean slope) and no ``initial_guess``, solve the stand-in first and
        warm-start the terrain from it (a first stage; see ``stages``). The
        stand-in is a staircase too (``step_height`` h), so it gets the stairs'
        between-node samples (``Settings.samples_between_nodes``).
    preset : {"paper", "walk"} or None
        A named set of settings for the terrain (:mod:`amber_opt.presets`:
        ``"paper"``, Table II's domain durations and a d_min fitted to its flat
        COT; ``"walk"``, margins for walking the gait); explicit ``settings``
        win over it.
    sequence : ContactSequence or str, optional
        The contact sequence (:mod:`amber_opt.hybrid`), or a name of
        :data:`amber_opt.hybrid.SEQUENCES` (``"heel_toe"``, the default, or
        ``"two_step"``: both legs, no relabelling); in the robot's contact names.
        ``nodes`` of one step are repeated over a sequence of several.
    **settings
        NLP settings (:class:`amber_opt.nlp.Settings`).

    Returns
    -------
    GaitResult
        Never raises for a solver failure: ``success`` is False and ``status``
        holds IPOPT's status.
    """
    if preset is not None:
        from .presets import apply_preset
        g = solve_gait(terrain, seed=seed, nodes=nodes, initial_guess=initial_guess, ipopt_options=ipopt_options,
                       robot=robot, guess=guess, scaling=scaling, progress=progress, stages=stages, soften=soften,
                       sequence=sequence, **apply_preset(preset, Flat() if terrain is None else as_terrain(terrain), settings))
        g.stats["preset"] = preset
        return g
    sequence, nodes = _sequence(sequence, robot, nodes)
    soft = getattr(terrain, "softened", lambda: None)() if soften and initial_guess is None else None
    if soft is not None:
        stages = [{"terrain": soft}] + list(stages or [])
    if stages:
        if not isinstance(stages, (list, tuple)) or not all(isinstance(st, dict) for st in stages):
            raise TypeError(f"stages: expected a list of dicts of settings, got {stages!r}")
        x, its, tim, hist = initial_guess, 0, 0.0, []
        for k, st in enumerate(stages):
            kw = dict(settings); kw.update(st)
            stage_terrain = kw.pop("terrain", terrain)  # a stage may solve a softer terrain
            g, _ = _solve_single(stage_terrain, seed, nodes, x, ipopt_options, robot, guess, scaling, progress, kw,
                                 sequence)
            its += g.iterations; tim += g.solve_time
            recorded = {k_: (repr(v) if k_ == "terrain" else v) for k_, v in st.items()}
            hist.append(dict(settings=recorded, status=g.status, iterations=g.iterations, solve_time=g.solve_time))
            x = g.x
            if g.status == "Interrupted":
                return g
        g, nlp = _solve_single(terrain, seed, nodes, x, ipopt_options, robot, guess, scaling, progress, settings,
                               sequence)
        g, nlp = _restart(g, nlp, terrain, nodes, ipopt_options, robot, scaling, progress, settings, sequence)
        hist.append(dict(settings={}, status=g.status, iterations=g.iterations, solve_time=g.solve_time))
        g = _refine(g, nlp, terrain, nodes, ipopt_options, robot, scaling, progress, settings, sequence)
        g.iterations += its; g.solve_time += tim
        g.seed = int(seed) if initial_guess is None else None
        g.stats["stages"] = hist
        return g
    g, nlp = _solve_single(terrain, seed, nodes, initial_guess, ipopt_options, robot, guess, scaling, progress,
                           settings, sequence)
    g, nlp = _restart(g, nlp, terrain, nodes, ipopt_options, robot, scaling, progress, settings, sequence)
    return _refine(g, nlp, terrain, nodes, ipopt_options, robot, scaling, progress, settings, sequence)


#: the status of a solve that a restart continues (``Settings.restarts_at_cap``)
AT_THE_CAP = "Maximum_Iterations_Exceeded"


def restart_entry(g: GaitResult) -> dict:
    """One solve as ``stats["restarts"]`` logs it."""
    return dict(status=g.status, iterations=g.iterations, solve_time=g.solve_time, cot=float(g.cot),
                max_violation=float(g.max_violation))


def _restart(g: GaitResult, nlp: GaitNLP, terrain, nodes, ipopt_options, robot, scaling, progress, settings,
             sequence=None) -> tuple[GaitResult, GaitNLP]:
    """``Settings.restarts_at_cap``: while IPOPT stopped at its iteration cap, solve again from its
    last point alone, at most ``restarts_at_cap`` times: IPOPT starts a new quasi-Newton model,
    barrier parameter and multipliers from the point. At the cap a run
    typically sits feasible, its barrier parameter collapsed and its dual infeasibility stalled
    just above ``tol``, and a restart leaves that state where more iterations of the same solve
    crawl (benchmarks/README.md, "The study of record"). The wall-time cap is a budget, not
    restarted. Returns the last solve and its NLP, iterations and time summed, every solve in
    ``stats["restarts"]`` (one entry for a solve that did not stop at the cap)."""
    rounds = nlp.settings.restarts_at_cap
    if rounds == 0:
        return g, nlp
    log, its, tim, seed = [], 0, 0.0, g.seed
    while True:
        log.append(restart_entry(g))
        if g.status != AT_THE_CAP or len(log) > rounds:
            break
        its += g.iterations; tim += g.solve_time
        g, nlp = _solve_single(terrain, 0, nodes, g.x, ipopt_options, robot, "rand", scaling, progress,
                               settings, sequence)
    g.iterations += its; g.solve_time += tim
    g.seed = seed
    g.stats["restarts"] = log
    return g, nlp


def _refine(g: GaitResult, nlp: GaitNLP, terrain, nodes, ipopt_options, robot, scaling, progress,
            settings, sequence=None) -> GaitResult:
    """Between-node refinement (``Settings.refine`` rounds, :mod:`amber_opt.nlp.refine`):
    while the converged gait's between-node rows fail at a dense sampling,
    refine the NLP and solve it again from the gait. Returns the last solve,
    with iterations and time summed and every round in ``stats["refine"]``."""
    from .nlp.refine import between_node_check
    rounds = nlp.settings.refine
    if rounds == 0 or g.status == "Interrupted":
        return g
    kw, log, its, tim = dict(settings), [], 0, 0.0
    for _ in range(rounds + 1):
        if not g.success:
            break
        chk = between_node_check(nlp, g.x)
        need = chk.needs(nlp.settings.refine_tol)
        again = bool(need) and len(log) < rounds
        log.append(dict(check=chk.as_dict(), status=g.status, iterations=g.iterations, solve_time=g.solve_time,
                        refined=need, solved_again=again))
        if not again:
            break
        kw.update(need)
        its += g.iterations; tim += g.solve_time
        seed = g.seed
        g, nlp = _solve_single(terrain, 0, nodes, g.x, ipopt_options, robot, "rand", scaling, progress, kw, sequence)
        g.seed = seed
        if not g.success:
            log.append(dict(check=None, status=g.status, iterations=g.iterations, solve_time=g.solve_time,
                            refined={}, solved_again=False))
    g.iterations += its; g.solve_time += tim
    g.stats["refine"] = log
    return g


def _sequence(sequence, robot, nodes):
    """``(ContactSequence or None, nodes)``: a named sequence in the robot's contact names, and the
    node counts of one step repeated over a sequence of several steps."""
    if sequence is None:
        return None, nodes
    from .hybrid import SEQUENCES, ContactSequence
    if isinstance(sequence, str):
        if sequence not in SEQUENCES:
            raise ValueError(f"sequence: expected one of {sorted(SEQUENCES)} or a ContactSequence, got {sequence!r}")
        from .model import load_amber3
        r = robot if robot is not None else load_amber3()
        sequence = SEQUENCES[sequence](tuple(r.contact_frames))
    if not isinstance(sequence, ContactSequence):
        raise TypeError(f"sequence: expected a ContactSequence or a name, got {type(sequence).__name__}")
    try:
        nodes = tuple(nodes)
    except TypeError:
        return sequence, nodes
    if 0 < len(nodes) < len(sequence) and len(sequence) % len(nodes) == 0:
        nodes = nodes * (len(sequence) // len(nodes))
    return sequence, nodes


def _solve_single(terrain, seed, nodes, initial_guess, ipopt_options, robot, guess, scaling, progress,
                  settings, sequence=None) -> tuple[GaitResult, GaitNLP]:
    """One IPOPT solve of the NLP of ``settings`` on ``terrain``, unrefined (a
    preliminary stage hands its iterate on as it is): the result and its NLP."""
    terrain = Flat() if terrain is None else terrain
    as_terrain(terrain)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise TypeError(f"seed: expected an int, got {seed!r}")
    check_number("seed", seed, lo=0, integer=True)
    nlp = GaitNLP(terrain, nodes=nodes, robot=robot, sequence=sequence, **settings)
    x0 = _check_guess(initial_guess, nlp)
    if x0 is None:
        x0 = nlp.random_guess(int(seed), kind=guess)
    else:
        x0 = np.clip(x0, nlp.lb, nlp.ub)
    mult, mu = _warm_multipliers(initial_guess, nlp)
    run = run_ipopt(nlp, x0, ipopt_options, scaling=scaling, progress=progress, multipliers=mult, mu_init=mu)
    g = build_result(nlp, run.x, success=run.success, status=run.status, status_code=run.code,
                     iterations=run.iterations, solve_time=run.time, seed=int(seed) if initial_guess is None else None,
                     ipopt_options=run.options, stats=run.stats)
    g.mult_g, g.mult_x_L, g.mult_x_U = run.mult_g, run.mult_x_L, run.mult_x_U
    return g, nlp


def _warm_multipliers(initial_guess, nlp):
    """``(multipliers, mu_init)`` of a warm start from a converged gait of the very same NLP
    (terrain, nodes, robot size and every setting): its point taken as it is, its multipliers and
    final barrier parameter kept. From its primal point alone IPOPT pushes the point off its
    bounds, restarts the multipliers and may leave the gait for a dearer one; for a changed NLP
    (another terrain) the multipliers were measured to cost iterations. Else ``(None, None)``
    (benchmarks/README.md, "Warm starts")."""
    import json
    g = initial_guess
    if not isinstance(g, GaitResult) or not g.success or g.mult_g is None or g.mult_x_L is None:
        return None, None
    if tuple(g.nodes) != tuple(nlp.nodes) or np.shape(g.x) != (nlp.n,) or np.shape(g.mult_g) != (nlp.m,) \
            or np.shape(g.mult_x_L) != (nlp.n,) or np.shape(g.mult_x_U) != (nlp.n,) or g.terrain != nlp.terrain:
        return None, None
    post = ("refine", "refine_tol", "restarts_at_cap")  # what happens after a solve, not the NLP
    mine = {k: v for k, v in json.loads(json.dumps(g.settings)).items() if k not in post}
    theirs = {k: v for k, v in json.loads(json.dumps(nlp.settings.as_dict())).items() if k not in post}
    if fill_added_defaults(mine, theirs) != theirs:   # a setting added since the gait, at its default
        return None, None
    return (g.mult_g, g.mult_x_L, g.mult_x_U), g.stats.get("final_mu")


def physical_cot(nlp: GaitNLP, x) -> float:
    """COT from the trajectories: Simpson's rule (Eq. 10) on sum_i |u_i v_i|,
    over m g d with d the COM travel. IPOPT's objective uses the power slacks
    s_i >= |u_i v_i|, equal to it at an exact optimum and slightly above it at a
    finite tolerance; ``GaitResult.cot`` is this physical value."""
    L, r = nlp.layout, nlp.robot
    x = np.asarray(x, float)
    X = L.node_view(x)
    g0, g1 = L.domain_nodes[0][0], L.domain_nodes[-1][-1]
    d = r.com(X[g1, L.sl_q])[0] - r.com(X[g0, L.sl_q])[0]
    if not d > 0:
        return float("nan")
    c = costed_actuators(r, nlp.settings.passive)  # a passive joint's power is not the cost's
    act = np.asarray(r.actuated)[c]
    return cost_of_transport(X[:, L.sl_u][:, c], X[:, L.sl_v][:, act], x[L.dt_idx], nlp.nodes, r.weight, d,
                             a_act=X[:, L.sl_a][:, act], sub=nlp.settings.power_subintervals)


def cot_variants(nlp: GaitNLP, x) -> dict:
    """COT in the definitions other papers use, beside Eq. 11's (all over m g d,
    d the COM travel, by the cost's quadrature of the power):

    * ``positive_work``: only positive actuator work, sum_i max(u_i v_i, 0);
    * ``with_impact_losses``: Eq. 11's |u_i v_i| plus the kinetic energy the
      impacts dissipate (``impact_loss``, J: 1/2 v-^T M v- - 1/2 v+^T M v+ at
      every transition with a strike);
    * ``impact_loss`` (J) and ``energy`` (J, Eq. 9) themselves.

    :func:`build_result` adds ``motion``, Eq. 11 on the motion between the
    nodes (:mod:`amber_opt.motion`)."""
    from .hermite_simpson import power_integrals
    from .nlp.cost import ImpactLoss
    L, r = nlp.layout, nlp.robot
    X = L.node_view(np.asarray(x, float))
    g0, g1 = L.domain_nodes[0][0], L.domain_nodes[-1][-1]
    d = r.com(X[g1, L.sl_q])[0] - r.com(X[g0, L.sl_q])[0]
    c = costed_actuators(r, nlp.settings.passive)
    act = np.asarray(r.actuated)[c]
    w = power_integrals(X[:, L.sl_u][:, c], X[:, L.sl_v][:, act], np.asarray(x, float)[L.dt_idx], nlp.nodes,
                        a_act=X[:, L.sl_a][:, act], sub=nlp.settings.power_subintervals)
    energy, positive = w["abs"], w["positive"]
    loss = nlp.cost.impacts.value(x) if nlp.cost.impacts is not None else ImpactLoss(L, r, nlp.seq).value(x)
    mgd = r.weight * d if d > 0 else float("nan")
    return dict(eq11=float(energy / mgd), positive_work=float(positive / mgd),
                with_impact_losses=float((energy + loss) / mgd), impact_loss=float(loss), energy=energy)


def build_result(nlp: GaitNLP, x, success, status, status_code, iterations, solve_time, seed,
                 ipopt_options=None, stats=None) -> GaitResult:
    """Turn a solution vector of ``nlp`` into a GaitResult."""
    x = np.asarray(x, float)
    r = nlp.robot
    g = nlp.constraints_all(x)
    cl, cu = nlp.bounds_all()
    viol = np.maximum(0, np.maximum(cl - g, g - cu))
    bviol = np.maximum(0, np.maximum(nlp.lb - x, x - nlp.ub))
    max_violation = float(max(viol.max(initial=0), bviol.max(initial=0)))
    U = nlp.unpack(x)
    t_list, dom, ts = [], [], 0.0
    durations = []
    for n, D in enumerate(U):
        M = D["q"].shape[0]
        h = D["dt"] / 2
        t_list.append(ts + h * np.arange(M))
        dom.append(np.full(M, n + 1))
        durations.append(h * (M - 1))
        ts += h * (M - 1)
    q = np.vstack([D["q"] for D in U]); v = np.vstack([D["v"] for D in U])
    a = np.vstack([D["a"] for D in U]); u = np.vstack([D["u"] for D in U])
    lam = np.vstack([D["lam"] for D in U])
    fn = lam[..., 0]; fx = lam[..., 2] - lam[..., 1]
    F = fn[..., None] * nlp.nvec + fx[..., None] * nlp.t
    step_time = float(sum(durations))
    step_length = float(q[-1, 0] - q[0, 0])
    g = GaitResult(
        success=bool(success), status=status, status_code=int(status_code), iterations=int(iterations),
        solve_time=float(solve_time), max_violation=max_violation, cot=physical_cot(nlp, x),
        cot_objective=float(nlp.objective(x)),
        step_time=step_time, step_length=step_length, speed=step_length / step_time if step_time > 0 else float("nan"),
        dt=np.array([D["dt"] for D in U]), seed=seed, terrain=nlp.terrain, nodes=tuple(nlp.nodes),
        total_mass=r.total_mass, x=x, t=np.concatenate(t_list), q=q, v=v, a=a, u=u, contact_forces=F,
        domain=np.concatenate(dom), settings=nlp.settings.as_dict(), ipopt_options=dict(ipopt_options or {}),
        stats=dict(stats or {}, cot_variants=cot_variants(nlp, x), machine=machine_id()),
        durations=np.array(durations),
        sequence=nlp.seq.to_dict(),
        robot_spec=dict(r.spec) if r.spec else None)
    g.stats["cot_variants"]["motion"] = g.motion(r).cot
    return g
