"""A viewer that fails is an error, never a hang: one that answers and then exits (no usable renderer) is
``ViewerUnavailable`` with its own message, and sending a recording to a viewer that stopped taking it ends in a
TimeoutError. No viewer is needed: a stand-in process plays the viewer's part."""

import sys
import threading
import time

import pytest
import rerun.experimental as rre

from pistam.recording import viewer
from pistam.recording.viewer import ViewerUnavailable, headless_viewer

PANIC = "thread 'main' panicked at 'Failed to get render context'"


class _Answers:
    """A ``ViewerClient`` stand-in whose every ``get_state`` answers."""

    def get_state(self):
        return None


def _stand_in(monkeypatch, tmp_path, *, lives: float, code: int = 102):
    """``python -m rerun …`` replaced by a script that logs the panic, lives ``lives`` seconds and exits ``code``;
    every connection to it answers."""
    script = tmp_path / "fake-python"
    script.write_text(f'#!/bin/sh\necho "{PANIC}" >&2\nsleep {lives}\nexit {code}\n')
    script.chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(script))
    monkeypatch.setattr(rre.ViewerClient, "connect", staticmethod(lambda url: _Answers()))


def test_a_viewer_that_answers_and_then_exits_is_unavailable_with_its_own_message(monkeypatch, tmp_path):
    _stand_in(monkeypatch, tmp_path, lives=0.5)
    start = time.monotonic()
    with pytest.raises(ViewerUnavailable, match=r"exited \(102\): thread 'main' panicked at 'Failed to get render"):
        with headless_viewer(timeout=10, settle=3.0):
            pytest.fail("a viewer that exits during its settle time must not be yielded")
    assert time.monotonic() - start < 3.0  # it fails when the process exits, not at the end of the settle time


def test_a_viewer_that_keeps_running_is_yielded_after_its_settle_time(monkeypatch, tmp_path):
    _stand_in(monkeypatch, tmp_path, lives=30)
    start = time.monotonic()
    with headless_viewer(timeout=10, settle=1.0) as client:
        assert isinstance(client, _Answers)
        assert time.monotonic() - start >= 1.0


def test_sending_to_a_viewer_that_never_takes_the_recording_times_out(monkeypatch, tmp_path):
    release = threading.Event()
    monkeypatch.setattr(viewer, "_send", lambda client, path: release.wait())
    start = time.monotonic()
    try:
        with pytest.raises(TimeoutError, match=r"had not taken .*run\.rrd in 1 s"):
            viewer._sent(None, tmp_path / "run.rrd", 1.0)
    finally:
        release.set()
    assert time.monotonic() - start < 10


def test_what_sending_raises_reaches_the_caller_and_what_it_returns_too(monkeypatch, tmp_path):
    def refuse(client, path):
        raise ValueError(f"{path} holds no recording")

    monkeypatch.setattr(viewer, "_send", refuse)
    with pytest.raises(ValueError, match="holds no recording"):
        viewer._sent(None, tmp_path / "empty.rrd", 5.0)
    monkeypatch.setattr(viewer, "_send", lambda client, path: {"step": (0, 9)})
    assert viewer._sent(None, tmp_path / "run.rrd", 5.0) == {"step": (0, 9)}
