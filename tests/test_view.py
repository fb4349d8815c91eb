"""``zmpwalk view``: the replay page in a real headless Chromium, the data it receives, bad input.

The browser tests start ``zmpwalk view`` on a short walk made here, open the page in Debian's
``chromium`` (driven by Playwright) and wait for the scene by polling with a deadline; they skip
with a message where no Chromium (or Playwright) exists. ``ZMPWALK_VIEWER_SCREENSHOT=PATH``
saves the page's screenshot there (the docs' picture).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from zmpwalk.cli import main
from zmpwalk.engine.record import JOINT_COLUMNS
from zmpwalk.engine.runlog import read_log

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ZMPWALK = [sys.executable, "-m", "zmpwalk"]
DEADLINE_S = 90.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A 3-step walk with a push (about 3 s simulated)."""
    out = tmp_path_factory.mktemp("view") / "run"
    done = subprocess.run([*ZMPWALK, "walk", "--steps", "3", "--no-plots", "--no-progress",
                           "--push", "2.0,10,8,0.1", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return out


def _read_url(proc: subprocess.Popen) -> str:
    line = proc.stdout.readline()  # the server's one line, printed once it listens
    assert "serving" in line, (line, proc.stderr.read() if proc.poll() is not None else "")
    return line.split(" at ")[1].split()[0]


@pytest.fixture(scope="module")
def server(run_dir):
    proc = subprocess.Popen([*ZMPWALK, "view", str(run_dir), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        yield _read_url(proc)
    finally:
        proc.terminate()
        proc.wait(timeout=20)


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no chromium on this machine (Debian: apt-get install chromium); the browser "
                    "tests need it")  # fmt: skip
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright not installed "
                                   "(pip install -e '.[dev]')")  # fmt: skip
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox",
                              "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        yield b
        b.close()


def _decode(payload: bytes):
    """A viser websocket frame: 16-byte header, zstd msgpack, then 8-aligned raw buffers."""
    import msgpack
    import zstandard

    n_inner, n_zip = int.from_bytes(payload[:8], "little"), int.from_bytes(payload[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(payload[16:16 + n_zip], max_output_size=n_inner)
    data = msgpack.unpackb(inner, raw=False, strict_map_key=False)
    offset, buffers = 16 + n_zip, []
    for length in data["binaryBufferLengths"]:
        offset += (8 - offset % 8) % 8
        buffers.append(payload[offset:offset + length])
        offset += length

    def value(v):
        if isinstance(v, dict) and "__binary_index" in v:
            return np.frombuffer(buffers[v["__binary_index"]], dtype=np.dtype(v["dtype"]))
        return v

    return [{k: (value(v) if k != "updates" else {a: value(b) for a, b in v.items()})
             for k, v in m.items()} for m in data["messages"]]  # fmt: skip


class _Page:
    """The page and what it received over its websocket."""

    def __init__(self, browser, url: str):
        self.page = browser.new_page(viewport={"width": 1280, "height": 800})
        self.messages: list[dict] = []
        self.hosts: set[str] = set()
        self.page.on("request", lambda r: self.hosts.add(r.url.split("/")[2]))
        self.page.on("websocket", lambda ws: ws.on("framereceived", self._frame))
        self.page.goto(url)

    def _frame(self, payload) -> None:
        if isinstance(payload, bytes):
            self.messages.extend(_decode(payload))

    def wait(self, check, what: str):
        end = time.monotonic() + DEADLINE_S
        while time.monotonic() < end:
            out = check()
            if out is not None:
                return out
            self.page.wait_for_timeout(200)  # let the page's event loop run (frames arrive)
        raise AssertionError(f"the page never showed {what} within {DEADLINE_S:.0f} s")

    def robot_pose(self, since: int = 0):
        """The last pose of ``/robot`` (position, wxyz) and of its boxes sent after message
        ``since`` (None until all three arrived)."""
        pos = wxyz = boxes = None
        for m in self.messages[since:]:
            if m.get("name") == "/robot" and "position" in m:
                pos = np.array(m["position"])
            if m.get("name") == "/robot" and "wxyz" in m:
                wxyz = np.array(m["wxyz"])
            if m.get("name") == "/robot/boxes" and "batched_positions" in m.get("updates", {}):
                boxes = m["updates"]["batched_positions"].reshape(-1, 3)
        return None if pos is None or wxyz is None or boxes is None else (pos, wxyz, boxes)

    def slider_to(self, key: str) -> int:
        mark = len(self.messages)
        slider = self.page.locator("[role=slider]").first
        slider.focus()
        self.page.keyboard.press(key)
        return mark

    def screenshot(self) -> np.ndarray:
        from io import BytesIO

        from PIL import Image

        return np.asarray(Image.open(BytesIO(self.page.screenshot())).convert("RGB"), float)


def _body_pixels(img: np.ndarray) -> int:
    """Pixels of the scene's centre region (the robot, which the camera looks at) that are far
    from the background colour (the region's median: floor and grid)."""
    h, w, _ = img.shape
    region = img[int(0.2 * h):int(0.8 * h), int(0.2 * w):int(0.55 * w)]
    background = np.median(region.reshape(-1, 3), axis=0)
    return int((np.abs(region - background).sum(axis=2) > 60).sum())


def _drawn(img: np.ndarray):
    return img if _body_pixels(img) > 2000 else None


def _changed(img: np.ndarray, before: np.ndarray):
    return img if (np.abs(img - before).sum(axis=2) > 60).sum() > 500 else None


@pytest.mark.slow
def test_page_draws_the_robot_and_the_slider_moves_it(server, browser):
    page = _Page(browser, server)
    page.wait(lambda: page.robot_pose(), "the robot's pose")
    before = page.wait(lambda: _drawn(page.screenshot()), "the robot drawn")
    if os.environ.get("ZMPWALK_VIEWER_SCREENSHOT"):
        Path(os.environ["ZMPWALK_VIEWER_SCREENSHOT"]).write_bytes(page.page.screenshot())
    mark = page.slider_to("End")
    page.wait(lambda: page.robot_pose(mark), "a new pose after the slider moved")
    after = page.wait(lambda: _changed(page.screenshot(), before), "the pose change on screen")
    assert _body_pixels(after) > 2000  # still a robot there, in another pose
    assert page.hosts <= {server.split("/")[2]}, f"the page loaded from elsewhere: {page.hosts}"
    page.page.close()


def _expected(run_dir: Path, i: int):
    """The log's pose at tick ``i``: torso position and orientation, and the left foot's box
    centre in the torso frame from the closed-form leg kinematics (not the viewer's tree)."""
    from scipy.spatial.transform import Rotation

    from zmpwalk.nao import description as nao
    from zmpwalk.nao.leg_kinematics import ANKLE, leg_fk

    log = read_log(run_dir / "log.csv")
    pos = np.array([log["torso_x"][i], log["torso_y"][i], log["torso_z"][i]])
    rot = Rotation.from_euler("ZYX", [log["torso_yaw"][i], log["imu_pitch"][i],
                                      log["imu_roll"][i]])  # fmt: skip
    q = np.array([log[c][i] for c in JOINT_COLUMNS])
    ankle = leg_fk("left", q[list(nao.LEG_INDEX["left"])], foot_offset=ANKLE)
    box = nao.load_parameters()["suggested_collision_primitives"]["l_ankle"]["pos"]
    foot = ankle[:3, 3] + ankle[:3, :3] @ np.array(box)
    return pos, rot, foot, log["t"][i]


@pytest.mark.slow
def test_page_data_equals_the_log(server, browser, run_dir):
    from scipy.spatial.transform import Rotation

    from zmpwalk.view.body import default_body

    body = default_body()
    names = body.model.link_names
    foot_index = [names[i] for i, *_ in body.kinds["boxes"]].index("l_ankle")
    page = _Page(browser, server)
    page.wait(lambda: page.robot_pose(), "the robot's pose")
    n = len(read_log(run_dir / "log.csv")["t"])
    for key, i in (("End", n - 1), ("Home", 0)):
        want_pos, want_rot, want_foot, t = _expected(run_dir, i)
        page.slider_to(key)

        def arrived(want=want_pos):  # the last pose received is the tick's (the slider is shared)
            got = page.robot_pose()
            return got if got is not None and np.allclose(got[0], want, atol=1e-4) else None

        pos, wxyz, boxes = page.wait(arrived, f"the pose of t = {t} after {key}")
        np.testing.assert_allclose(pos, want_pos, atol=1e-6, err_msg=f"torso at t = {t}")
        got = Rotation.from_quat(np.roll(wxyz, -1))
        assert (got.inv() * want_rot).magnitude() < 1e-5, f"torso orientation at t = {t}"
        np.testing.assert_allclose(boxes[foot_index], want_foot, atol=2e-5,
                                   err_msg=f"left foot at t = {t}")  # fmt: skip
    assert not np.allclose(_expected(run_dir, 0)[0], _expected(run_dir, n - 1)[0])
    page.page.close()


def test_bad_input_exit_codes(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["view", str(empty)]) == 2
    assert "holds no run" in capsys.readouterr().err
    assert main(["view", str(tmp_path / "missing")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    old = tmp_path / "old"
    old.mkdir()
    (old / "metrics.json").write_text(json.dumps({"outcome": "completed"}))
    (old / "log.csv").write_text("t,phase,zmp_ref_x\n0.0,0,0.0\n")
    assert main(["view", str(old)]) == 2
    err = capsys.readouterr().err
    assert "older zmpwalk" in err and err.count("\n") == 1


@pytest.mark.slow
def test_port_in_use_exit_4(run_dir, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["view", str(run_dir), "--port", str(port)]) == 4
    err = capsys.readouterr().err
    assert f"--port {port}" in err and "in use" in err and err.count("\n") == 1


def test_live_publisher_never_blocks_and_drops_frames():
    """publish() only queues (bounded): 20000 records with no page connected and none drawn."""
    from zmpwalk.engine.record import TickRecord
    from zmpwalk.view.live import _QUEUE, LivePublisher

    pub = LivePublisher(port=0)
    try:
        records = [TickRecord(t=0.01 * k) for k in range(20000)]
        for r in records:
            pub.publish(r)
        assert pub.published == 20000
        assert len(pub._queue) == _QUEUE and pub._queue[-1] is records[-1]
        assert pub.drawn == 0  # no page: nothing drawn
    finally:
        pub.close()
