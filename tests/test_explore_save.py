"""The explorer's Save (the library call behind the button) writes only under its save directory, never over a
file unasked; its server refuses cross-origin websocket handshakes; a non-loopback --host prints a warning."""

import hashlib
import os
import socket
from pathlib import Path

import numpy as np
import pytest
from explore_runs import tiny_runs  # noqa: F401 (fixture)

from motioncomp.explore.engine import Engine, Request, Start
from motioncomp.explore.origins import is_loopback, origin_allowed, warning_for_host
from motioncomp.explore.saving import save_request
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import load_trajectories


@pytest.fixture(scope="module")
def engine(tiny_runs):  # noqa: F811
    return Engine(tiny_runs, "cpu")


def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*"))}


REQ = Request(weights=(0.5, 0.5), n=3, seed=1, start=Start("random"))  # random start: a q0 file beside the output


def test_save_writes_inside_the_save_dir_and_the_q0_file_beside_it(engine, tmp_path):
    (tmp_path / "sub").mkdir()
    out, cmd = save_request(engine, REQ, tmp_path, "sub/c.npz")
    assert out == (tmp_path / "sub" / "c.npz").resolve() and "--out" in cmd
    assert np.array_equal(load_trajectories(out).q, engine.compose(REQ).composed.q)
    assert (tmp_path / "sub" / "c_q0.npy").is_file()


@pytest.mark.parametrize("name, needle", [("../x.npz", "'..'"), ("sub/../../x.npz", "'..'"), ("ABS", "relative"),
                                          ("~/x.npz", "relative"), ("link/x.npz", "symlink"),
                                          ("x.txt", ".npz"), ("missing/x.npz", "no directory"), ("", "relative")])
def test_save_refuses_names_that_leave_the_save_dir_and_writes_nothing(engine, tmp_path, name, needle):
    save_dir, outside = tmp_path / "save", tmp_path / "outside"
    save_dir.mkdir()
    outside.mkdir()
    (save_dir / "link").symlink_to(outside)  # a symlink escape
    name = str(outside / "x.npz") if name == "ABS" else name
    before = _tree(tmp_path)
    with pytest.raises(MotioncompError, match=needle) as e:
        save_request(engine, REQ, save_dir, name)
    assert "\n" not in str(e.value)
    assert _tree(tmp_path) == before


def test_save_over_an_existing_file_needs_the_confirmation(engine, tmp_path):
    first, _ = save_request(engine, REQ, tmp_path, "c.npz")
    before = _tree(tmp_path)
    other = Request(weights=(1.0, 0.0), n=3, seed=2, start=Start("random"))
    with pytest.raises(MotioncompError, match="overwrite existing"):
        save_request(engine, other, tmp_path, "c.npz")
    assert _tree(tmp_path) == before  # byte-identical, q0 file included
    (tmp_path / "c.npz").unlink()
    with pytest.raises(MotioncompError, match="c_q0.npy exists"):  # the q0 file is guarded too
        save_request(engine, other, tmp_path, "c.npz")
    save_request(engine, other, tmp_path, "c.npz", overwrite=True)
    assert np.array_equal(load_trajectories(first).q, engine.compose(other).composed.q)


def test_save_never_replaces_another_kind_of_file_even_when_confirmed(engine, tmp_path):
    (tmp_path / "d.npz").mkdir()  # a directory named like the output
    (tmp_path / "d.npz" / "keep.txt").write_text("mine\n")
    with pytest.raises(MotioncompError, match="existing directory"):
        save_request(engine, Request(weights=(0.5, 0.5), n=2), tmp_path, "d.npz", overwrite=True)
    assert (tmp_path / "d.npz" / "keep.txt").read_text() == "mine\n"


def test_origin_rule():
    assert origin_allowed(None, "127.0.0.1:8080", True)  # not a web page
    assert origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080", True)
    assert origin_allowed("http://localhost:8080", "localhost:8080", True)
    assert not origin_allowed("https://evil.example", "127.0.0.1:8080", True)
    assert not origin_allowed("http://127.0.0.1:9999", "127.0.0.1:8080", True)  # another local server's page
    assert not origin_allowed("http://evil.example:8080", "evil.example:8080", True)  # DNS rebinding to 127.0.0.1
    assert origin_allowed("http://box.lan:8080", "box.lan:8080", False)
    assert not origin_allowed("http://evil.example", "box.lan:8080", False)
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and warning_for_host("127.0.0.1") is None
    assert "write and replace" in warning_for_host("0.0.0.0")


def _handshake(port: int, origin: str | None) -> int:
    """The HTTP status of a websocket handshake to the explorer with this Origin header."""
    import viser
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    try:
        with connect(f"ws://127.0.0.1:{port}", origin=origin, subprotocols=[f"viser-v{viser.__version__}"],
                     open_timeout=10):
            return 101
    except InvalidStatus as e:
        return e.response.status_code


def test_server_refuses_cross_origin_websockets(tiny_runs, tmp_path):  # noqa: F811
    from motioncomp.explore.server import start_explorer

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server, app = start_explorer(tiny_runs, port=port, save_dir=tmp_path)
    try:
        assert _handshake(port, f"http://127.0.0.1:{port}") == 101  # the explorer's own page
        assert _handshake(port, "https://evil.example") == 403
        assert _handshake(port, f"http://evil.example:{port}") == 403
    finally:
        app.close()
        server.stop()


def test_non_loopback_host_warns_and_a_missing_save_dir_is_a_one_line_error(tiny_runs, tmp_path, capsys):  # noqa: F811
    from motioncomp.cli.main import main

    with pytest.raises(SystemExit) as e:
        main(["explore", *map(str, tiny_runs), "--host", "0.0.0.0", "--port", "1", "--save-dir", str(tmp_path / "no")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "--save-dir" in err and err.count("\n") == 1
    with pytest.raises(SystemExit) as e:
        main(["explore", *map(str, tiny_runs), "--host", "0.0.0.0", "--port", "0", "--save-dir", os.fspath(tmp_path)])
    err = capsys.readouterr().err
    assert "warning: --host 0.0.0.0 serves the explorer to other machines" in err and "--port" in err
