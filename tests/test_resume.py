"""Runs that survive being killed: SIGKILL at every kind of write boundary, then ``--resume``, gives the
uninterrupted run.

The instants are write boundaries: a run is killed just before its k-th atomic rename into the run or recordings
folder (the files land with ``os.replace``, ``pistam.artifacts`` and the recording's parts alike), for every k
but those inside one iteration's artifacts (a kill before the first of them stands for the rest: none is
recorded in ``run.json`` until all are there), and once after the run's end. A killed run and its resume are
each a ``pistam`` command in a process forked from one that has imported pistam (``_serve``, this file run as a
script), two at a time, so that the many instants fit in the suite's time. Each resumed run is compared with an
uninterrupted one: every table (wall-clock columns aside), dataset, θ, π and config, the manifest, and each
recording (``rerun rrd compare --unordered``, where the bytes differ).
"""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from pistam.algorithm.loop import WALL_CLOCK_COLUMNS
from pistam.config import Config
from pistam.experiments.runfolder import MANIFEST
from pistam.recording.observer import read_entities

ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), **ONE_THREAD}
SMALL = dict(iterations=2, rollin_steps=1, trials=1, trial_steps=5, k_max=1, policy_k_max=1, d0_per_action=2, d0_walk=0,
             policy="gmm")  # fmt: skip
"""The smallest run with two algorithms, iterations 0–2 and recordings (``Config.quick`` made smaller), with the GMM
π: its ``policy.npz`` compares byte for byte, where each of the many resumed runs' ``policy.skops`` would have to be
loaded and compared by its probabilities (six per instant, the suite's slowest step)."""
ARTIFACTS = ("dataset.parquet", "theta.npz", "policy.npz", "trials.parquet", "searches.parquet", "summary.parquet")
"""What an iteration writes before ``run.json`` records it, in order (``pistam.algorithm.results``)."""


def _arguments(config: Path) -> list[str]:
    return ["reproduce", "--config", str(config), "--workers", "1", "--no-progress", "--no-ladder", "--no-figures"]


# -- the forking server (this file run as a script) -------------------------------------------------------------


def _kill_before(roots: tuple[str, ...], k: int, log: str | None) -> None:
    """Make this process SIGKILL itself just before its ``k``-th rename into ``roots`` (0: never); with
    ``log``, write each renamed path there."""
    rename, count = os.replace, [0]

    def replace(src, dst, *args, **kwargs):
        if os.path.abspath(dst).startswith(roots):
            count[0] += 1
            if count[0] == k:
                os.kill(os.getpid(), signal.SIGKILL)
            if log is not None:
                with open(log, "a") as f:
                    f.write(f"{os.path.relpath(dst, roots[0])}\n")
        return rename(src, dst, *args, **kwargs)

    os.replace = replace


def _fork(argv: list[str], output: str, folder: str, *, kill_at: int = 0, log: str | None = None) -> int:
    """A child process running ``pistam ARGV`` into ``folder``, stdout and stderr to ``output``.{stdout,stderr}."""
    pid = os.fork()
    if pid:
        return pid
    code = 99
    try:
        for fd, name in ((1, "stdout"), (2, "stderr")):
            os.dup2(os.open(f"{output}.{name}", os.O_WRONLY | os.O_CREAT | os.O_TRUNC), fd)
        _kill_before((folder + os.sep,), kill_at, log)
        from pistam.cli import main

        code = main([*argv, "--out", f"{folder}/run", "--recordings", f"{folder}/rec"])
    except BaseException:
        import traceback

        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def _serve(root: str, config: str, parallel: int) -> None:
    """The uninterrupted run (its renames logged), then each instant's killed run and its resume; prints JSON."""
    import pistam.cli
    import pistam.experiments.reproduce
    import pistam.recording.observer  # noqa: F401  (what every child needs, imported once)
    from pistam.evaluation import heatmaps

    if hasattr(heatmaps, "config_world_gains"):  # computed once here, inherited by every child
        heatmaps.config_world_gains(Config.load(config))
    argv, log = _arguments(Path(config)), f"{root}/reference.writes"
    _, status = os.waitpid(_fork(argv, f"{root}/reference", f"{root}/reference", log=log), 0)
    writes = Path(log).read_text().split()
    skipped = {k for k, w in enumerate(writes, 1) if Path(w).name in ARTIFACTS[1:] and "iteration_" in w}
    pending = [k for k in range(2, len(writes) + 2) if k not in skipped]  # k = len + 1: after the end
    results, running = {}, {}
    while pending or running:
        while pending and len(running) < parallel:
            k = pending.pop(0)
            running[_fork(argv, f"{root}/{k:03d}.killed", f"{root}/{k:03d}", kill_at=k)] = (k, "killed")
        pid, status_k = os.wait()
        k, stage = running.pop(pid)
        results.setdefault(k, {})[stage] = os.waitstatus_to_exitcode(status_k)
        if stage == "killed":
            running[_fork([*argv, "--resume"], f"{root}/{k:03d}.resumed", f"{root}/{k:03d}")] = (k, "resumed")
    print(json.dumps(dict(reference=os.waitstatus_to_exitcode(status), writes=writes, instants=results)))


if __name__ == "__main__":
    _serve(sys.argv[1], sys.argv[2], int(sys.argv[3]))


# -- comparing runs --------------------------------------------------------------------------------------------


def _tree(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}  # fmt: skip


def _rrd(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rerun", "rrd", *args], capture_output=True, text=True, timeout=300)


def _manifest(out: Path) -> dict:
    try:
        return json.loads((out / MANIFEST).read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return {}


def _differences(a: Path, b: Path) -> list[str]:
    """How run folder ``b`` (``run/``, ``rec/``) differs from ``a``: [] when it is the same run."""
    found = []
    ta, tb = _tree(a / "run"), _tree(b / "run")
    if set(ta) != set(tb):
        found.append(f"files {sorted(set(ta) ^ set(tb))}")
    for name in sorted(set(ta) & set(tb)):
        if name.endswith(".parquet") and ta[name] != tb[name]:
            x, y = (pd.read_parquet(f / "run" / name).drop(columns=list(WALL_CLOCK_COLUMNS), errors="ignore")
                    for f in (a, b))  # fmt: skip
            if not x.equals(y):
                found.append(f"table {name}")
        elif not name.endswith((".parquet", MANIFEST)) and ta[name] != tb[name]:
            found.append(f"file {name}")
    ma, mb = _manifest(a / "run"), _manifest(b / "run")
    if (mb.get("status"), mb.get("completed")) != ("complete", ma.get("completed")):
        found.append(f"manifest {mb}")
    ra, rb = _tree(a / "rec"), _tree(b / "rec")
    if set(ra) != set(rb):
        found.append(f"recordings folder {sorted(set(ra) ^ set(rb))}")
    for name in sorted(set(ra) & set(rb)):
        if ra[name] != rb[name]:
            compared = _rrd("compare", "--unordered", str(a / "rec" / name), str(b / "rec" / name))
            if compared.returncode != 0:
                found.append(f"recording {name}: {compared.stderr.strip()[-300:]}")
    return found


def _printed_paths_exist(stdout: str) -> list[str]:
    """The ``recording NAME: PATH`` lines of a command's output whose PATH does not exist."""
    lines = [line for line in stdout.splitlines() if line.startswith("recording ")]
    return [line for line in lines if not Path(line.split(": ", 1)[1].split("  (")[0]).is_file()]


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """The uninterrupted run, and each instant's killed and resumed run (``_serve``)."""
    root = tmp_path_factory.mktemp("resume")
    config = root / "config.json"
    config.write_text(Config.quick(**SMALL).to_json())
    served = subprocess.run([sys.executable, __file__, str(root), str(config), "2"], env=ENV, capture_output=True,
                            text=True, timeout=900)  # fmt: skip
    assert served.returncode == 0, served.stderr[-3000:]
    result = json.loads(served.stdout)
    assert result["reference"] == 0, (root / "reference.stderr").read_text()[-3000:]
    return root, result


def test_sigkill_at_every_write_boundary_then_resume_gives_the_uninterrupted_run(killed):
    root, result = killed
    writes, instants = result["writes"], {int(k): v for k, v in result["instants"].items()}
    assert len(instants) >= 20
    assert {"rec/pistam.rrd", "rec/baseline.rrd", "run/run.json"} <= set(writes)
    failed = {}
    for k, codes in sorted(instants.items()):
        folder = root / f"{k:03d}"
        resumed = (root / f"{k:03d}.resumed.stdout").read_text()
        problems = [] if k > len(writes) or codes["killed"] == -signal.SIGKILL else [f"not killed: {codes}"]
        if codes["resumed"] != 0:
            problems.append(f"resume exited {codes['resumed']}: {(root / f'{k:03d}.resumed.stderr').read_text()}")
        problems += [f"printed a path it did not write: {line}" for line in _printed_paths_exist(resumed)]
        problems += _differences(root / "reference", folder)
        if problems:
            failed[f"{k} (before {writes[k - 1] if k <= len(writes) else 'nothing: after the end'})"] = problems
    assert failed == {}, f"{len(failed)} of {len(instants)} instants failed: {json.dumps(failed, indent=1)}"


# -- a stop on request, and folders that are refused ---------------------------------------------------------


def _command(root: Path, out: Path, recordings: Path, *extra: str) -> list[str]:
    arguments = [*_arguments(root / "config.json"), "--out", str(out), "--recordings", str(recordings), *extra]
    return [sys.executable, "-m", "pistam.cli", *arguments]


def _run(root: Path, out: Path, recordings: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(_command(root, out, recordings, *extra), env=ENV, capture_output=True, text=True,
                          timeout=600)  # fmt: skip


def test_sigterm_stops_cleanly_with_a_verifying_partial_recording_then_resumes(tmp_path, killed):
    root = killed[0]
    out, recordings = tmp_path / "run", tmp_path / "rec"
    process = subprocess.Popen(_command(root, out, recordings), env=ENV, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 300
    while _manifest(out).get("completed", {}).get("pistam", 0) < 2:
        assert process.poll() is None, "the run ended before the stop point"
        assert time.monotonic() < deadline, "the stop point was never reached"
        time.sleep(0.02)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 128 + signal.SIGTERM
    assert "--resume" in stderr and "Traceback" not in stderr
    manifest = _manifest(out)
    assert manifest["status"] == "interrupted" and manifest["completed"]["pistam"] >= 2
    partial = recordings / ("pistam.rrd" if manifest["completed"]["pistam"] < 3 else "baseline.rrd")
    verified = _rrd("verify", str(partial))
    assert verified.returncode == 0, verified.stderr[-2000:]
    assert any(path.strip("/") == "status" for path in read_entities(partial))  # marked partial
    assert not list(out.rglob("*.tmp")) and not list(recordings.rglob("*.tmp"))
    resumed = _run(root, out, recordings, "--resume")
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert _differences(root / "reference", tmp_path) == []


def test_a_folder_holding_a_run_is_refused_and_left_as_it_was_without_resume_or_overwrite(killed):
    root = killed[0]
    out, recordings = root / "reference" / "run", root / "reference" / "rec"
    before = _tree(out), _tree(recordings)
    again = _run(root, out, recordings)
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert again.stderr.startswith(f"pistam: error: run folder {out} already holds a run of this config")
    assert "--resume" in again.stderr and "--overwrite" in again.stderr
    other = _run(root, out, recordings, "--seed", "1")
    assert other.returncode == 2
    assert other.stderr.startswith("pistam: error: run folder") and "--overwrite" in other.stderr
    assert "another config" in other.stderr and "Traceback" not in other.stderr
    resume_other = _run(root, out, recordings, "--seed", "1", "--resume")
    assert resume_other.returncode == 2 and "another config" in resume_other.stderr
    assert (_tree(out), _tree(recordings)) == before


def test_resume_needs_a_run_and_a_file_is_not_a_run_folder(tmp_path, killed):
    root = killed[0]
    empty = _run(root, tmp_path / "nothing", tmp_path / "rec", "--resume")
    assert empty.returncode == 2 and "nothing to resume" in empty.stderr
    file = tmp_path / "a_file"
    file.write_text("keep me")
    refused = _run(root, file, tmp_path / "rec")
    assert refused.returncode == 2 and "is a file" in refused.stderr
    assert file.read_text() == "keep me" and sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
