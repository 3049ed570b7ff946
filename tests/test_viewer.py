"""The browser viewer: its API without a browser, then the page in headless Debian chromium."""

from __future__ import annotations

import io
import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

import iksolve
from iksolve import viewer as viewer_module
from iksolve.cli import main
from iksolve.figures import builtin_model
from iksolve.goals import Position
from iksolve.viewer import Viewer, default_effectors

DATA = Path(__file__).parent / "data"
DOCS = Path(__file__).parent.parent / "docs"
CHROMIUM = Path("/usr/bin/chromium")  # Debian's package: apt-get install -y chromium
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 1280, "height": 800}
SCENE_CLIP = {"x": 0, "y": 170, "width": 880, "height": 630}  # left of the panel, below toasts


@pytest.fixture(scope="module")
def humanoid() -> iksolve.Model:
    return builtin_model("humanoid")


@pytest.fixture
def viewer(humanoid: iksolve.Model) -> Iterator[Viewer]:
    view = Viewer(humanoid, port=0)
    yield view
    view.close()


def _hand_target(view: Viewer, shift: tuple[float, float, float]) -> np.ndarray:
    """The world position of the left hand at the viewer's pose, shifted."""
    frame = view.model.fk_array(view.q)[view.model.frame_index("hand_l")]
    return frame[:3, 3] + np.array(shift)


# ----------------------------------------------------------------------------- no browser
def test_default_effectors_are_the_farthest_leaves(humanoid: iksolve.Model) -> None:
    assert default_effectors(humanoid) == ("hand_l", "hand_r", "toe_l", "toe_r")
    assert default_effectors(builtin_model("arm7")) == ("flange",)


def test_move_goal_solves_honestly(viewer: Viewer) -> None:
    start = viewer.q.copy()
    target = _hand_target(viewer, (0.0, 0.15, 0.1))
    result = viewer.move_goal("hand_l", target)
    assert result is not None and result is viewer.last_result
    assert np.abs(viewer.q - start).max() > 0.05
    np.testing.assert_array_equal(viewer.q, result.q)
    reached = viewer.model.fk_array(viewer.q)[viewer.model.frame_index("hand_l"), :3, 3]
    assert result.position_error >= np.linalg.norm(reached - target) - 1e-12
    assert result.success == (result.position_error <= 1e-4)
    assert result.method == "dls" and result.iterations <= 50
    goals = viewer.goals()
    assert all(isinstance(goal, Position) for goal in goals) and len(goals) == 4


def test_orientation_checkbox_makes_pose_goals(viewer: Viewer) -> None:
    viewer.orientation = True
    assert all(isinstance(goal, iksolve.Pose) for goal in viewer.goals())
    toe = viewer.model.fk(viewer.q)["toe_r"]
    result = viewer.move_goal("toe_r", toe[:3, 3] + (0.0, 0.05, 0.05), toe[:3, :3])
    assert result is not None and viewer.last_result is result
    reached = viewer.model.fk(viewer.q)["toe_r"]
    turn = np.clip((np.trace(reached[:3, :3].T @ toe[:3, :3]) - 1) / 2, -1.0, 1.0)
    assert result.angle_error >= np.arccos(turn) - 1e-9


def test_unknown_effector_is_refused(viewer: Viewer) -> None:
    with pytest.raises(iksolve.InputError, match="no gizmo"):
        viewer.move_goal("pelvis", (0.0, 1.0, 0.0))
    with pytest.raises(iksolve.InputError, match="unknown frame"):
        Viewer(viewer.model, effectors=["nose"], port=0)


def test_bvh_playback_sets_frames() -> None:
    model, motion = iksolve.load_bvh(DATA / "bvh" / "quirks.bvh")
    view = Viewer(model, motion, port=0)
    try:
        np.testing.assert_allclose(view.q, model.clamp(motion.frames[0]))
        view.set_frame(1)
        assert view.frame == 1
        np.testing.assert_allclose(view.q, model.clamp(motion.frames[1]))
        view.playing = True
        deadline = time.monotonic() + 5 * motion.frame_time + 2.0
        while view.frame == 1 and time.monotonic() < deadline:
            time.sleep(0.02)
        view.playing = False
        assert view.frame == 0
        np.testing.assert_allclose(view.q, model.clamp(motion.frames[0]))
    finally:
        view.close()


def test_closing_a_playing_viewer_stops_its_player_first(monkeypatch: pytest.MonkeyPatch) -> None:
    model, motion = iksolve.load_bvh(DATA / "bvh" / "quirks.bvh")
    view = Viewer(model, motion, port=0)
    entered, real_set_frame = threading.Event(), view.set_frame

    def slow_set_frame(frame: int) -> None:  # a frame still on its way when close is called
        entered.set()
        time.sleep(0.3)
        real_set_frame(frame)

    monkeypatch.setattr(view, "set_frame", slow_set_frame)
    failures: list[BaseException] = []
    monkeypatch.setattr(threading, "excepthook", lambda args: failures.append(args.exc_value))
    view.playing = True
    assert entered.wait(5.0)
    view.close()  # waits for that frame, then stops the server
    assert view._player is not None and not view._player.is_alive()
    assert failures == []


def test_cli_view_serves_until_closed(monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    served: list[Viewer] = []

    def serve_once(view: Viewer) -> None:
        served.append(view)
        view.close()

    monkeypatch.setattr(Viewer, "serve_forever", serve_once)
    assert main(["view", "humanoid", "--port", "0", "-e", "hand_l", "toe_l",
                 "--method", "lm"]) == 0
    assert served[0].effectors == ("hand_l", "toe_l") and served[0].method == "lm"
    assert "iksolve viewer at http://127.0.0.1:" in capsys.readouterr().out


def test_cli_view_without_viser_prints_the_hint(monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(viewer_module, "available", lambda: False)
    assert main(["view", "humanoid"]) == 2
    assert "pip install 'iksolve[viewer]'" in capsys.readouterr().err


# ----------------------------------------------------------------------------- browser
@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} missing: apt-get install -y chromium (.ci/run does)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM),
                                              args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


def _pixels(png: bytes) -> np.ndarray:
    """The (H, W, 3) float RGB of a PNG."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def _figure_pixels(image: np.ndarray) -> int:
    """How many pixels have the steel blue hue of the figure's boxes (any shading)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return int(((b - r > 40) & (g - r > 20) & (b > g)).sum())


def _wait_for(shot: Callable[[], np.ndarray], ready: Callable[[np.ndarray], bool],
              timeout: float = 20.0) -> np.ndarray:
    """Screenshots until `ready` holds for one (the last one is returned either way)."""
    deadline = time.monotonic() + timeout
    image = shot()
    while not ready(image) and time.monotonic() < deadline:
        time.sleep(0.25)
        image = shot()
    return image


def test_page_renders_and_follows_a_moved_goal(browser: object, viewer: Viewer) -> None:
    page = browser.new_page(viewport=VIEWPORT)  # type: ignore[attr-defined]
    try:
        page.goto(viewer.url)
        page.wait_for_selector("canvas", timeout=20_000)
        assert "method" in page.content()

        def scene() -> np.ndarray:
            return _pixels(page.screenshot(clip=SCENE_CLIP))

        before = _wait_for(scene, lambda image: _figure_pixels(image) > 2000)
        assert _figure_pixels(before) > 2000, "the figure's boxes were not drawn"
        assert before.std() > 10.0
        assert viewer.server.get_clients(), "the page did not connect to the server"

        viewer.move_goal("hand_l", _hand_target(viewer, (0.25, 0.45, 0.2)))
        after = _wait_for(scene, lambda image: np.abs(image - before).mean() > 0.5)
        assert np.abs(after - before).mean() > 0.5, "the drawing did not follow the pose"
        assert _figure_pixels(after) > 2000
        for toast in page.locator(".mantine-Notification-closeButton").all():
            toast.click()  # "software WebGL" notices, for the README's picture
        page.wait_for_function(
            "() => !document.querySelector('.mantine-Notification-closeButton')")
        if os.environ.get("IKSOLVE_UPDATE_DOCS"):  # the README's picture, only when asked
            page.screenshot(path=str(DOCS / "viewer.png"))
    finally:
        page.close()
