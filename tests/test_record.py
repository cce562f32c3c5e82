"""pistam.recording.observer: read the recordings back (rerun.chunk.RrdReader) and check what they hold against the
run."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pistam.algorithm.events import Observer
from pistam.algorithm.loop import run
from pistam.config import Config
from pistam.env import ACTION_NAMES
from pistam.evaluation.heatmaps import HEATMAP_CELL, HEATMAP_EXTENT, grid_centres
from pistam.experiments.reproduce import reproduce
from pistam.recording.observer import RerunObserver, read_entities, recording_id

CONFIG = Config.quick()
EVENTS = (
    "run_started",
    "iteration_started",
    "rollin_step",
    "search_done",
    "model_fitted",
    "trial_step",
    "trial_done",
    "iteration_done",
    "run_done",
)


def rerun_cli() -> str:
    found = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    assert Path(found).exists(), "the rerun CLI (rerun-sdk) is not installed next to python"
    return found


class Tee(Observer):
    """Forwards every event to several observers."""

    def __init__(self, *observers: Observer) -> None:
        self.observers = observers
        self.wants_trace = any(o.wants_trace for o in observers)
        for name in EVENTS:
            setattr(self, name, self._forward(name))

    def _forward(self, name):
        def call(**kwargs):
            for o in self.observers:
                getattr(o, name)(**kwargs)

        return call


class MaskCounter(Observer):
    """Counts masks per search two independent ways: from UCT's own ``legal_calls`` counter (minus the calls made
    inside rollouts) and from the trace's nodes."""

    wants_trace = True

    def __init__(self) -> None:
        self.by_counter, self.by_nodes = {}, {}

    def search_done(self, *, algorithm, iteration, t, result) -> None:
        rollout_calls = 0
        for level in result.trace if CONFIG.rollout == "random" else ():  # guided rollouts ask no legal sets
            for e, r in zip(level.expansions, level.rollouts, strict=True):
                # a new node's own legal set serves the rollout's first step; every other step asks legal_fn
                rollout_calls += len(r.actions) - (1 if len(r.actions) and not e.transposed else 0)
        self.by_counter[(iteration, t)] = result.legal_calls - rollout_calls
        self.by_nodes[(iteration, t)] = sum(n.legal is not None for lvl in result.trace for n in lvl.nodes)


def temporal(batches: list, column: str) -> dict[str, list]:
    """All rows of an entity's chunks that carry ``column``, as {column name: values} (lists concatenated)."""
    out: dict[str, list] = {}
    for b in batches:
        if column in b.schema.names:
            for name in b.schema.names:
                out.setdefault(name, []).extend(b.column(name).to_pylist())
    return out


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return reproduce(CONFIG, out, figures=False, progress=False)


@pytest.fixture(scope="module")
def rerun_with_counter(tmp_path_factory):
    """The π-STAM run again (same seed), recorded with a mask counter side by side."""
    path = tmp_path_factory.mktemp("again") / "pistam.rrd"
    counter = MaskCounter()
    result = run(CONFIG, "pistam", observer=Tee(RerunObserver(path), counter), progress=False)
    return path, counter, result


@pytest.fixture(scope="module")
def entities(experiment):
    return {a: read_entities(p) for a, p in experiment.recordings.items()}


def test_every_recording_verifies(experiment, rerun_with_counter):
    paths = [*experiment.recordings.values(), rerun_with_counter[0]]
    assert len(paths) == 3
    for path in paths:
        done = subprocess.run([rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr


def test_same_seed_gives_equal_recordings(experiment, rerun_with_counter):
    a, b = experiment.recordings["pistam"], rerun_with_counter[0]
    done = subprocess.run([rerun_cli(), "rrd", "compare", str(a), str(b)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]


def test_different_runs_do_not_compare_equal(experiment):
    a, b = experiment.recordings["pistam"], experiment.recordings["baseline"]
    done = subprocess.run([rerun_cli(), "rrd", "compare", str(a), str(b)], capture_output=True, text=True)
    assert done.returncode != 0


def test_recording_ids_are_deterministic_and_distinct(experiment):
    from rerun.chunk import RrdReader

    for algorithm, path in experiment.recordings.items():
        (entry,) = RrdReader(path).recordings()
        assert entry.recording_id == recording_id(CONFIG, algorithm)
    assert recording_id(CONFIG, "pistam") != recording_id(CONFIG.replace(seed=1), "pistam")


def test_mask_count_equals_nodes_with_legal_sets(rerun_with_counter):
    path, counter, result = rerun_with_counter
    masks = temporal(read_entities(path)["/search/masks"], "log_f")
    logged: dict = {}
    for i, t in zip(masks["iteration"], masks["rollin_step"], strict=True):
        logged[(i, t)] = logged.get((i, t), 0) + 1
    assert counter.by_counter == counter.by_nodes
    assert logged == counter.by_counter
    assert set(logged) == set(zip(result.searches["iteration"], result.searches["t"], strict=True))
    per_iteration: dict = {}
    for (i, _), n in logged.items():
        per_iteration[i] = per_iteration.get(i, 0) + n
    expected = [k for i in sorted(per_iteration) for k in range(per_iteration[i])]
    assert masks["node"] == expected  # mask index within each iteration, no gaps


@pytest.mark.parametrize("algorithm", ["pistam", "baseline"])
def test_each_mask_has_27_named_actions(entities, algorithm):
    batches = entities[algorithm]["/search/masks"]
    static = temporal(batches, "action_names")
    assert static["action_names"][0] == list(ACTION_NAMES)
    rows = temporal(batches, "log_f")
    assert len(rows["log_f"]) > 0
    assert 1 in rows["iteration"] and 2 in rows["iteration"]
    for log_f, legal, reason, threshold in zip(
        rows["log_f"], rows["legal"], rows["reason"], rows["log_threshold"], strict=True
    ):
        assert len(log_f) == len(legal) == len(reason) == 27
        assert any(legal)
        assert [r > 0 for r in reason] == legal
        if algorithm == "baseline":
            assert set(reason) == {3} and threshold == [-np.inf]
        else:  # from iteration 1 on (θ_0 of the default's demonstrations: ε_1 = ε), Eq. 2 (λ lowered to the k-th
            # largest f): legal by affordance iff log f > log λ; else by ε or not
            by_affordance = [r == 1 for r in reason]
            assert by_affordance == [f > threshold[0] for f in log_f]
            assert set(reason) <= {0, 1, 2}


@pytest.mark.parametrize("algorithm", ["pistam", "baseline"])
def test_expansions_and_rollouts_for_every_search(experiment, entities, algorithm):
    table = experiment.tables["searches"].query("algorithm == @algorithm")
    expected = {(int(r.iteration), int(r.t)): int(r.expanded) for r in table.itertuples()}
    e = entities[algorithm]
    for entity in ("/search/expansions", "/search/rollouts"):
        rows = temporal(e[entity], "expansion")
        got: dict = {}
        for i, t in zip(rows["iteration"], rows["rollin_step"], strict=True):
            got[(i, t)] = got.get((i, t), 0) + 1
        assert got == expected, entity
    tree = temporal(e["/search/tree/rollouts"], "LineStrips3D:strips")
    keys = zip(tree["iteration"], tree["rollin_step"], strict=True)
    per_search = dict(zip(keys, tree["LineStrips3D:strips"], strict=True))
    assert {k: len(v) for k, v in per_search.items()} == {k: 3 * n for k, n in expected.items()}
    reasons = [r for (r,) in temporal(e["/search/expansions"], "expansion")["reason"]]
    by_reason = {k: int(table[f"expanded_{k}"].sum()) for k in ("affordance", "random", "all")}
    assert by_reason == {k: reasons.count(code) for k, code in (("affordance", 1), ("random", 2), ("all", 3))}


@pytest.mark.parametrize("algorithm", ["pistam", "baseline"])
def test_heatmaps_for_every_action_and_iteration(entities, algorithm):
    x, y = grid_centres(HEATMAP_EXTENT, HEATMAP_CELL)
    e = entities[algorithm]
    for name in ACTION_NAMES:
        meta = temporal(e[f"/heatmaps/{name}"], "cell")
        assert meta["iteration"] == list(range(CONFIG.iterations + 1))
        assert meta["cell"] == [[HEATMAP_CELL]] * (CONFIG.iterations + 1)
        assert meta["extent"] == [list(HEATMAP_EXTENT)] * (CONFIG.iterations + 1)
        assert meta["shape"] == [[len(y), len(x)]] * (CONFIG.iterations + 1)
        np.testing.assert_allclose(meta["x"][0], x)
        grid = temporal(e[f"/world/heatmaps/{name}"], "GridMap:cell_size")
        assert grid["iteration"] == list(range(CONFIG.iterations + 1))
        np.testing.assert_allclose(grid["GridMap:cell_size"], HEATMAP_CELL)
        fmt = grid["GridMap:format"][0][0]
        assert (fmt["width"], fmt["height"]) == (len(x), len(y))
        assert all(len(d) == len(x) * len(y) for (d,) in grid["GridMap:data"])
        assert all(len(v) == len(x) * len(y) for v in meta["log_f"])
        assert all(
            floor[0] <= min(v) and max(v) <= top[0]
            for v, floor, top in zip(meta["log_f"], meta["log_floor"], meta["log_max"], strict=True)
        )
        image = temporal(e[f"/heatmaps/{name}"], "Image:buffer")["Image:format"][0][0]
        assert (image["width"], image["height"]) == (len(x), len(y))


def test_blueprint_is_embedded(experiment):
    from rerun.chunk import RrdReader

    for path in experiment.recordings.values():
        reader = RrdReader(path)
        (blueprint,) = reader.blueprints()
        paths = {c.entity_path.split("/")[1] for c in reader.stream(store=blueprint).to_chunks()}
        assert {"container", "view"} <= paths


def test_scene_cameras_trials_and_results(entities):
    e = entities["pistam"]
    geoms = [k for k in e if k.startswith("/world/bodies/") and k.count("/") == 4]
    assert "/world/bodies/ball/ball" in geoms and "/world/bodies/world/floor" in geoms
    base = temporal(e["/world/bodies/base"], "Transform3D:translation")
    assert len(base["Transform3D:translation"]) > 0
    for cam in ("camera_top", "camera_bottom"):
        frames = temporal(e[f"/world/cameras/{cam}/image"], "EncodedImage:blob")
        assert set(frames["trial"]) == {0}  # frames_trials = 1
        assert sorted(set(frames["iteration"])) == list(range(CONFIG.iterations + 1))
    for i in range(CONFIG.iterations + 1):
        for k in range(CONFIG.trials):
            reward = temporal(e[f"/eval/iteration_{i}/trial_{k}/reward"], "Scalars:scalars")
            assert reward["episode_step"] == list(range(1, len(reward["episode_step"]) + 1))
            assert "success" in temporal(e[f"/eval/iteration_{i}/trial_{k}/outcome"], "success")
    results = temporal(e["/results/reward"], "Scalars:scalars")
    assert results["iteration"] == list(range(CONFIG.iterations + 1))
    assert not any(k.startswith("/results/seconds") for k in e)  # no wall-clock data by default


def test_record_model_logs_theta_s_heatmaps_and_leaves_the_env_alone(experiment, tmp_path):
    from pistam.env import HandoverEnv
    from pistam.evaluation.heatmaps import affordance_heatmaps, log_window, reference_ball
    from pistam.recording.oneoff import record_model

    theta = experiment.runs["pistam"].theta
    env = HandoverEnv()
    env.reset(seed=4)
    before = env.get_state()
    path = record_model(tmp_path / "model.rrd", theta, env=env, config=CONFIG, iteration=2, heatmap_nats=30.0)
    assert path == tmp_path / "model.rrd" and not (tmp_path / ".model.parts").exists()
    assert np.array_equal(env.get_state().physics, before.physics)
    e = read_entities(path)
    ball = reference_ball()
    for hm in affordance_heatmaps(theta):
        name, window = ACTION_NAMES[hm.action], log_window(hm, 30.0)
        meta = temporal(e[f"/heatmaps/{name}"], "log_f")
        assert meta["iteration"] == [2]
        np.testing.assert_array_equal(meta["log_f"][0], window.values.ravel())
        assert meta["log_max"] == [[window.top]] and meta["log_floor"] == [[window.floor]]
        grid = temporal(e[f"/world/heatmaps/{name}"], "GridMap:data")
        assert bytes(grid["GridMap:data"][0][0]) == (window.normalised * 255).astype(np.uint8).tobytes()
        translation = temporal(e[f"/world/heatmaps/{name}"], "GridMap:translation")["GridMap:translation"][0][0]
        np.testing.assert_allclose(translation, [ball[0] + hm.extent[0], ball[1] + hm.extent[2], 0.002])


def test_record_trial_is_the_trial_of_run_trial(tmp_path):
    from pistam.algorithm.evaluate import run_trial
    from pistam.env import HandoverEnv
    from pistam.env.scripted import scripted_action
    from pistam.recording.oneoff import record_trial

    trial = record_trial(tmp_path / "trial.rrd", HandoverEnv(), scripted_action, seed=1, steps=12, frames_trials=0)
    plain = run_trial(HandoverEnv(), scripted_action, seed=1, steps=12)
    np.testing.assert_array_equal(trial.states, plain.states)
    np.testing.assert_array_equal(trial.rewards, plain.rewards)
    outcome = temporal(read_entities(tmp_path / "trial.rrd")["/eval/iteration_0/trial_0/outcome"], "steps_taken")
    assert outcome["steps_taken"] == [[trial.steps_taken]] and trial.steps_taken == 12
