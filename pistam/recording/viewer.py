"""A headless Rerun viewer for checks and screenshots: open a recording, wait until it settles, look at it.

``headless_viewer()`` starts ``rerun --headless`` (software Vulkan, e.g. Debian's ``mesa-vulkan-drivers``, is
enough) on a free port and yields a connected ``rerun.experimental.ViewerClient``; the viewer process is
stopped by its PID on exit. ``open_settled`` sends a recording's every chunk to the viewer and waits until the
viewer holds all of it (each timeline's range as in the file) and the views' reports stop changing; ``screenshot``
does both and saves a PNG (``pistam screenshot``).

A file opened by path (``ViewerClient.open``) is served to the viewer piece by piece as the views ask for it, and
the viewer's ``loading`` list is empty long before a large recording has arrived: a screenshot then shows
loading spinners. Sending the chunks (``RecordingStream.send_chunks``) puts the whole recording in the viewer.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

WINDOW = "1920x1080"
RRD_MAGIC = b"RRF"
"""The first bytes of every Rerun ``.rrd`` file (then the format's version digit)."""


class ViewerUnavailable(RuntimeError):
    """The headless viewer could not start here (no Vulkan driver, or no viewer binary)."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def headless_viewer(*, window: str = WINDOW, timeout: float = 60.0, settle: float = 2.0) -> Iterator:
    """A connected ``ViewerClient`` of a new headless viewer (``window`` as WIDTHxHEIGHT). The viewer must answer
    within ``timeout`` seconds and still be running ``settle`` seconds later: without a usable renderer it
    answers first and exits a moment after, and that is a ``ViewerUnavailable`` too, not a viewer."""
    import rerun.experimental as rre

    port = _free_port()
    command = [sys.executable, "-m", "rerun", "--headless", "--port", str(port), "--window-size", window]
    log = tempfile.TemporaryFile()  # a file, not a pipe: a viewer that logs much never blocks on it
    # its own process group: ``python -m rerun`` starts the viewer binary as a child, and both must stop
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=log, start_new_session=True)
    try:
        deadline, answered = time.monotonic() + timeout, None
        while answered is None or time.monotonic() < answered + settle:
            if process.poll() is not None:
                raise ViewerUnavailable(f"the headless Rerun viewer exited ({process.returncode}): {_last_words(log)}")
            try:
                client = rre.ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
                client.get_state()
                answered = time.monotonic() if answered is None else answered
            except Exception as error:  # not listening yet
                if answered is None and time.monotonic() > deadline:
                    message = f"the headless Rerun viewer did not answer in {timeout:.0f} s: {error}"
                    raise ViewerUnavailable(message) from None
            time.sleep(0.25)
        yield client
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
        log.close()
        _wait_closed(port, timeout=30.0)  # the viewer binary (a child) dies a moment after its parent


def _last_words(log) -> str:
    """The viewer's own message from its log: the panic line when it panicked, else the log's end."""
    log.seek(0)
    text = log.read().decode(errors="replace")
    panics = [line.strip() for line in text.splitlines() if "panicked at" in line]
    return panics[-1] if panics else text[-800:]


def _wait_closed(port: int, *, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) != 0:
                return
        time.sleep(0.1)
    raise ViewerUnavailable(f"the headless Rerun viewer still listens on port {port} after being killed")


def check_recording(path: str | Path) -> Path:
    """``path`` if it is a Rerun ``.rrd`` file (by its first bytes); otherwise a ValueError, at once."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"recording {path} does not exist")
    with open(path, "rb") as f:
        magic = f.read(len(RRD_MAGIC) + 1)
    if not (magic.startswith(RRD_MAGIC) and magic[len(RRD_MAGIC) :].isdigit()):
        raise ValueError(f"{path} is not a Rerun recording (.rrd): it does not start with {RRD_MAGIC.decode()}")
    return path


def _send(client, path: Path) -> dict[str, tuple[int, int]]:
    """Send every chunk of the recording ``path`` and the default blueprint to the viewer of ``client``; returns
    each timeline's (first, last) time in the file, what the viewer shows once all of it has arrived."""
    import rerun as rr
    from rerun.chunk import RrdReader

    from pistam.recording.blueprint import default_blueprint

    reader = RrdReader(path)
    entries = reader.recordings()
    if not entries:
        raise ValueError(f"{path} holds no recording")
    entry = entries[0]
    chunks = list(reader.stream(store=entry).to_chunks())
    ranges: dict[str, tuple[int, int]] = {}
    for chunk in chunks:
        batch = chunk.to_record_batch()
        for name in chunk.timeline_names:
            column = batch.column(name).cast("int64").to_numpy(zero_copy_only=False)
            if len(column):
                low, high = ranges.get(name, (int(column.min()), int(column.max())))
                ranges[name] = (min(low, int(column.min())), max(high, int(column.max())))
    rec = rr.RecordingStream(entry.application_id, recording_id=entry.recording_id)
    rec.set_log_time_enabled(False)
    rec.connect_grpc(client.url, default_blueprint=default_blueprint())
    rec.send_chunks(chunks)
    rec.flush()
    rec.disconnect()
    return ranges


def _sent(client, path: Path, timeout: float) -> dict[str, tuple[int, int]]:
    """``_send`` with a deadline: the Rerun calls that send wait on the viewer, and a viewer that has died
    would keep them waiting for ever; after ``timeout`` seconds this raises a TimeoutError instead. A daemon thread
    of its own, not a ``concurrent.futures`` pool, whose threads the interpreter joins at exit, hung or not."""
    result: list = []

    def work() -> None:
        try:
            result.append(_send(client, path))
        except BaseException as error:  # handed to the caller's thread
            result.append(error)

    thread = threading.Thread(target=work, name="send-recording", daemon=True)
    thread.start()
    thread.join(timeout)
    if not result:
        raise TimeoutError(f"the viewer had not taken {path} in {timeout:.0f} s (has it exited?)")
    if isinstance(result[0], BaseException):
        raise result[0]
    return result[0]


def open_settled(client, path: str | Path, *, timeout: float = 300.0, quiet: float = 2.0):
    """Send the recording ``path`` to the viewer and return the viewer's state once it holds the whole recording
    (every timeline's range as in the file, nothing loading) and the views' reports are unchanged for ``quiet``
    seconds; a TimeoutError (one line: what had arrived) after ``timeout`` seconds."""
    path = check_recording(path)
    deadline = time.monotonic() + timeout
    expected = _sent(client, path.resolve(), timeout)
    last, since, arrived = None, time.monotonic(), {}
    while time.monotonic() < deadline:
        try:
            state = client.get_state()
        except TimeoutError:  # the viewer is busy taking the chunks in: ask again
            continue
        arrived = {t.name: (t.start, t.end) for r in state.recordings for t in r.timelines if t.start is not None}
        if not state.loading and all(arrived.get(name) == span for name, span in expected.items()):
            key = sorted((v.view_id, tuple((r.severity, r.summary) for r in v.reports)) for v in state.views)
            if key != last:
                last, since = key, time.monotonic()
            elif time.monotonic() - since >= quiet:
                return state
        time.sleep(0.25)
    short = sorted(name for name, span in expected.items() if arrived.get(name) != span)
    raise TimeoutError(
        f"{path} had not loaded in the viewer after {timeout:.0f} s: timelines {', '.join(short) or 'none'} "
        f"short of their range in the file (of {len(expected)})"
    )


def parse_time(text: str) -> tuple[str, int]:
    """``TIMELINE=VALUE`` (a sequence index) as ``(timeline, value)``."""
    name, sep, value = text.partition("=")
    if not sep or not name or not value.lstrip("-").isdigit():
        raise ValueError(f"--time must be TIMELINE=INTEGER (e.g. episode_step=20), got {text!r}")
    return name, int(value)


def screenshot(
    recording: str | Path,
    out: str | Path,
    *,
    view: str | None = None,
    time_point: tuple[str, int] | None = None,
    window: str = WINDOW,
) -> Path:
    """Save a PNG of ``recording`` in the headless viewer: the whole window, or the view named ``view``;
    at ``time_point`` = (timeline, sequence) when given."""
    recording, out = check_recording(recording), Path(out)
    if out.suffix.lower() != ".png":
        raise ValueError(f"the screenshot must be a .png file, got {out}")
    with headless_viewer(window=window) as client:
        state = open_settled(client, recording)
        view_id = None
        if view is not None:
            named = {v.name: v.view_id for v in state.views}
            if view not in named:
                raise ValueError(f"no view named {view!r} in {recording}; the views: {sorted(named)}")
            view_id = named[view]
        if time_point is not None:
            timelines = {t.name for r in state.recordings for t in r.timelines}
            if time_point[0] not in timelines:
                raise ValueError(f"no timeline {time_point[0]!r} in {recording}; the timelines: {sorted(timelines)}")
            client.set_time(time_point[0], sequence=time_point[1])
            time.sleep(2.0)  # let the viewer fetch and paint that time
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(f".{out.stem}.partial.png")  # the viewer picks the format from the suffix
        try:
            client.save_screenshot(str(partial.resolve()), view_id=view_id)
            os.replace(partial, out)
        finally:
            partial.unlink(missing_ok=True)
    return out
