"""The gait library: continuation order, the build's bookkeeping (with a stand-in for the solve),
its file, nearest entries and the blend between them."""
import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from amber_opt import Flat, Ramp, Stairs
from amber_opt.library import (GaitLibrary, LibraryEntry, build_library, continuation_plan, root_cell,
                               terrain_coordinate)

TERRAINS = [Ramp(-0.1), Flat(), Ramp(0.1)]
SPEEDS = [0.6, 0.8, 1.0]


def test_continuation_plan_waves_and_parents():
    waves = continuation_plan(3, 4, (1, 1))
    cells = [c for w in waves for c, _ in w]
    assert sorted(cells) == [(i, j) for i in range(3) for j in range(4)]        # every cell once
    assert waves[0] == [((1, 1), [])]
    for k, wave in enumerate(waves):
        for (i, j), parents in wave:
            assert abs(i - 1) + abs(j - 1) == k
            for pi, pj in parents:                                               # one step nearer the root
                assert abs(pi - i) + abs(pj - j) == 1 and abs(pi - 1) + abs(pj - 1) == k - 1
            if j != 1:
                assert parents[0] == (i, j - int(np.sign(j - 1)))                # speed neighbour first
    assert [len(w) for w in waves] == [1, 4, 5, 2]
    with pytest.raises(ValueError, match="root"):
        continuation_plan(2, 2, (2, 0))


def test_root_is_the_flattest_terrain_and_the_middle_speed():
    assert root_cell(TERRAINS, SPEEDS) == (1, 1)
    assert root_cell([Ramp(0.2), Ramp(0.05)], [0.5, 0.7, 0.9, 1.1]) == (1, 1)
    assert terrain_coordinate(Stairs(0.08, 0.5)) == ("stairs w=0.5", 0.08)
    assert terrain_coordinate(Flat()) == terrain_coordinate(Ramp(0.0)) == ("slope", 0.0)


class FakeSolve:
    """Stands in for solve_task: records which parent each task was started from (or its seeds),
    fails the cells it is told to, returns the shared gait for the others."""

    def __init__(self, gait, fail=()):
        self.gait, self.fail, self.calls = gait, set(fail), []

    def __call__(self, params, i):
        task = params["tasks"][str(i)]
        key = (task["terrain"], task["speed"])
        parent = None if task["parent"] is None else (task["parent"]["terrain"], task["parent"]["speed"])
        self.calls.append((key, parent, tuple(task.get("seeds", ()))))
        start = (f"random seed {task['seeds'][0]}" if parent is None
                 else f"continuation from {parent[0]} at {parent[1]:g} m/s")
        ok = key not in self.fail
        att = [dict(start=start, status="Solve_Succeeded" if ok else "Maximum_Iterations_Exceeded", iterations=10,
                    solve_time=1.0, verified=True if ok else None, cot_motion=0.1 if ok else math.nan)]
        best = (self.gait, start) if ok else None
        return i, (att, best, dict(walks=None, sim_steps=None, sim_cot=None)), None


def test_build_continues_from_neighbours_resumes_and_writes_one_file(tmp_path, gait):
    fail = {(repr(Ramp(0.1)), 0.8)}
    fake = FakeSolve(gait, fail)
    with ThreadPoolExecutor(2) as ex:
        lib = build_library(TERRAINS, SPEEDS, tmp_path / "lib", executor=ex, run=fake, progress=False, walk_steps=0)
    assert len(lib) == 9 and len(lib.usable()) == 8
    parents = {key: parent for key, parent, _ in fake.calls}
    root = [seeds for key, _, seeds in fake.calls if key == (repr(Flat()), 0.8)]
    assert sorted(root) == [(0,), (1,), (2,)] and parents[(repr(Flat()), 0.8)] is None  # the root: a task per seed
    assert lib.entry(Flat(), 0.8).iterations == 30 and len(lib.entry(Flat(), 0.8).attempts) == 3
    assert parents[(repr(Flat()), 0.6)] == (repr(Flat()), 0.8)                   # speed neighbour
    assert parents[(repr(Ramp(0.1)), 0.8)] == (repr(Flat()), 0.8)                # terrain neighbour
    assert parents[(repr(Ramp(-0.1)), 0.6)] == (repr(Ramp(-0.1)), 0.8)
    # Ramp(0.1) at 0.8 failed: its speed neighbours go on from their terrain neighbours
    assert parents[(repr(Ramp(0.1)), 0.6)] == (repr(Flat()), 0.6)
    assert parents[(repr(Ramp(0.1)), 1.0)] == (repr(Flat()), 1.0)
    # the file holds every entry, gaits included
    back = GaitLibrary.load(tmp_path / "lib" / "library.npz")
    assert [e.record() == f.record() for e, f in zip(back.entries, lib.entries)] == [True] * 9
    e = back.entry(Ramp(0.1), 0.6)
    assert e.usable and np.array_equal(e.gait.q, gait.q) and e.gait.terrain == gait.terrain
    assert not back.entry(Ramp(0.1), 0.8).usable and back.entry(Ramp(0.1), 0.8).gait is None
    assert back.params["speeds"] == SPEEDS and "made_by" in back.params
    # resumable: nothing is solved again; another grid in the same store is refused
    again = FakeSolve(gait)
    with ThreadPoolExecutor(2) as ex:
        build_library(TERRAINS, SPEEDS, tmp_path / "lib", executor=ex, run=again, progress=False, walk_steps=0)
    assert again.calls == []
    # a store holding only its library.npz (as a repository keeps it) resumes from that file
    import shutil
    shutil.rmtree(tmp_path / "lib" / "cells")
    (tmp_path / "lib" / "build.json").unlink()
    again = FakeSolve(gait)
    with ThreadPoolExecutor(2) as ex:
        back2 = build_library(TERRAINS, SPEEDS, tmp_path / "lib", executor=ex, run=again, progress=False,
                              walk_steps=0)
    assert again.calls == [] and len(list((tmp_path / "lib" / "cells").iterdir())) == 9
    assert [e.record() for e in back2.entries] == [e.record() for e in lib.entries]
    shutil.rmtree(tmp_path / "lib" / "cells")
    (tmp_path / "lib" / "build.json").unlink()
    with pytest.raises(ValueError, match="restarts"):
        build_library(TERRAINS, SPEEDS, tmp_path / "lib", run=again, progress=False, walk_steps=0, restarts=2)
    with pytest.raises(ValueError, match="speeds"):
        build_library(TERRAINS, [0.6, 0.9], tmp_path / "lib", run=again, progress=False, walk_steps=0)
    assert "Maximum_Iterations_Exceeded" in back.table()
    # continuation off: every cell from random seeds, a task per seed
    base = FakeSolve(gait)
    with ThreadPoolExecutor(2) as ex:
        build_library(TERRAINS[:2], SPEEDS[:2], tmp_path / "rand", executor=ex, run=base, progress=False,
                      walk_steps=0, continuation=False, restarts=2)
    assert sorted(seeds for _, _, seeds in base.calls) == [(0,), (0,), (0,), (0,), (1,), (1,), (1,), (1,)]
    assert all(parent is None for _, parent, _ in base.calls)


def _library(gait):
    """A 2 x 2 library (flat and Ramp(0.1), 0.6 and 1.0 m/s) whose gaits differ by a known offset."""
    entries = []
    for a, ter in ((0.0, Flat()), (1.0, Ramp(0.1))):
        for b, v in ((0.0, 0.6), (1.0, 1.0)):
            g = dataclasses.replace(gait, q=gait.q + 10 * a + b, u=gait.u * (1 + b), speed=v,
                                    durations=np.asarray(gait.durations) * (1 + a))
            entries.append(LibraryEntry(terrain=repr(ter), speed=v, status="Solve_Succeeded", success=True,
                                        verified=True, cot_motion=0.1 + a + b, iterations=1, solve_time=1.0,
                                        start="", gait=g))
    return GaitLibrary([Flat(), Ramp(0.1)], [0.6, 1.0], entries)


def test_nearest_and_interpolation(gait):
    lib = _library(gait)
    assert lib.nearest(Ramp(0.08), 0.65).terrain == repr(Ramp(0.1))
    assert lib.nearest(Ramp(0.02), 0.95).speed == 1.0
    assert lib.nearest(Stairs(0.05, 0.5), 0.6).terrain in (repr(Flat()), repr(Ramp(0.1)))  # no stairs: any kind
    ref0 = lib.interpolate(Flat(), 0.6)                                          # on a grid point: that entry
    assert ref0.weights == [1.0] and ref0.sources == [(repr(Flat()), 0.6)]
    assert ref0.q.shape == (50 * len(gait.durations), gait.q.shape[1])
    ref = lib.interpolate(Ramp(0.025), 0.7)                                      # a quarter along each axis
    assert sorted(round(w, 4) for w in ref.weights) == sorted([0.5625, 0.1875, 0.1875, 0.0625])
    base = lib.interpolate(Flat(), 0.6)
    assert np.allclose(ref.q - base.q, 10 * 0.25 + 0.25)                          # the offsets blend linearly
    assert np.allclose(ref.durations, base.durations * 1.25)
    assert ref.speed == pytest.approx(0.7) and ref.step_time == pytest.approx(float(np.sum(ref.durations)))
    assert np.all(np.diff(ref.t) >= 0) and ref.t[0] == 0.0 and ref.t[-1] < ref.step_time
    # outside the grid, or with an unusable corner: the nearest entry alone
    assert lib.interpolate(Ramp(0.2), 0.7).weights == [1.0]
    lib.entries[3].verified = False
    assert lib.interpolate(Ramp(0.05), 0.8).weights == [1.0]
    for bad in (0, -1, "fast"):
        with pytest.raises(ValueError, match="speed"):
            lib.nearest(Flat(), bad)


def test_course_sections_take_the_exact_terrain_nearest_the_speed(gait):
    lib = _library(gait)
    secs = lib.course([(Flat(), 3), (Ramp(0.1), 2), (Flat(), 1)], 0.9)
    assert [(n, s) for n, _, s in secs] == [("Flat() at 1 m/s", 3), ("Ramp(0.1) at 1 m/s", 2), ("Flat() at 1 m/s", 1)]
    assert secs[1][1] is lib.entry(Ramp(0.1), 1.0).gait
    lib.entries[3].verified = False                                              # Ramp(0.1) at 1.0 unusable
    assert lib.course([(Ramp(0.1), 1)], 0.9)[0][1] is lib.entry(Ramp(0.1), 0.6).gait
    with pytest.raises(ValueError, match=r"spec: the library has no usable entry on Ramp\(0.05\)"):
        lib.course([(Ramp(0.05), 2)], 0.9)                                   # a neighbouring terrain will not do
    with pytest.raises(ValueError, match=r"spec: item 0"):
        lib.course([Flat()], 0.9)


@pytest.mark.parametrize("kw,field", [(dict(speeds=[]), "speeds"), (dict(speeds=[0.5, -0.1]), "speeds"),
                                      (dict(speeds=[0.5, 0.5]), "speeds"), (dict(terrains=[]), "terrains"),
                                      (dict(restarts=0), "restarts"), (dict(speed=0.5), "speed"),
                                      (dict(mu=-1), "mu"), (dict(walk_steps=-1), "walk_steps"),
                                      (dict(terrains=[Flat(), Flat()]), "terrains")])
def test_bad_arguments_name_the_field(tmp_path, kw, field):
    args = dict(terrains=TERRAINS, speeds=SPEEDS, store=tmp_path / "x", progress=False)
    args.update(kw)
    with pytest.raises((ValueError, TypeError), match=field):
        build_library(**args)
    assert not (tmp_path / "x").exists()


def test_library_figures(gait, tmp_path):
    from amber_opt.plots import cot_speed, library_map
    lib = _library(gait)
    lib.entries[1].verified = False
    lib.entries[2].walks = False
    for f, name in ((library_map, "map.png"), (cot_speed, "cot.png")):
        f(lib, out=tmp_path / name)
        assert (tmp_path / name).stat().st_size > 5000
