"""Offline re-run of the core controller on a log, and plots from a log."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from log_test_utils import write_sil_like_log

from auv_homing_ros.cli import main as cli
from auv_homing_ros.core.control import HomingController
from auv_homing_ros.errors import LogFileError
from auv_homing_ros.interfaces import topics
from auv_homing_ros.log.rerun import rerun
from auv_homing_ros.settings.scenario import load_scenario

pytestmark = pytest.mark.slow  # the first call of the law compiles it (numba)


@pytest.fixture(scope="module")
def sil_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict]]:
    path = tmp_path_factory.mktemp("rerun") / "sil_like.mcap"
    return path, write_sil_like_log(path, seconds=3.0)


def test_unchanged_controller_reproduces_the_logged_wrench(sil_log: tuple[Path, list[dict]]) -> None:
    path, wrenches = sil_log
    result = rerun(path)
    assert result.t_s.shape[0] == len(wrenches)
    assert result.skipped == 0
    assert result.array_source.startswith("log usbl/geometry")
    np.testing.assert_array_equal(result.logged, np.array([w["tau"] for w in wrenches]))
    for axis in result.axes:
        assert axis.max_rel <= 1e-9, axis
        assert axis.first_divergence_s is None
    assert np.abs(result.logged).max(axis=0).min() > 0  # every axis was exercised


def test_rerun_gives_the_laws_direction_at_each_command_stamp(sil_log: tuple[Path, list[dict]]) -> None:
    path, wrenches = sil_log
    result = rerun(path)
    np.testing.assert_allclose(result.stamp_s, [w["stamp"] for w in wrenches], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.d, np.array([w["d"] for w in wrenches]), rtol=1e-12, atol=1e-15)
    assert np.allclose(np.linalg.norm(result.d, axis=1), 1.0, atol=1e-6)


def test_changed_gain_changes_the_wrench_as_the_core_predicts(sil_log: tuple[Path, list[dict]]) -> None:
    path, wrenches = sil_log
    k2_new = 0.05
    result = rerun(path, overrides=[f"controller.k2={k2_new}"])
    scn = load_scenario("paper_section6")
    changed = HomingController(scn.array.model, scn.vehicle, scn.gains._replace(k2=k2_new))
    expected = np.array([changed.compute(*w["inputs"]).tau for w in wrenches])
    np.testing.assert_allclose(result.recomputed, expected, rtol=1e-9, atol=1e-12)
    # Eq. (11): only τ_u depends on k2, by −m_u Δk2 z2.
    m_u = scn.vehicle.M[0]
    z2 = np.array([w["z2"] for w in wrenches])
    np.testing.assert_allclose(
        result.recomputed[:, 0] - result.logged[:, 0],
        -m_u * (k2_new - scn.gains.k2) * z2,
        rtol=1e-6,
        atol=1e-9,
    )
    np.testing.assert_allclose(result.recomputed[:, 1:], result.logged[:, 1:], rtol=1e-9, atol=1e-12)
    tau_u = result.axes[0]
    assert tau_u.max_abs > 0 and tau_u.first_divergence_s is not None
    assert result.axes[1].first_divergence_s is None and result.axes[2].first_divergence_s is None


def test_rerun_cli_json_and_plot(
    sil_log: tuple[Path, list[dict]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, wrenches = sil_log
    code = cli(
        ["rerun", str(path), "--set", "controller.K3=[20.0, 20.0]", "--json", "--plot", str(tmp_path / "p")]
    )
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["compared"] == len(wrenches)
    assert report["overrides"] == ["controller.K3=[20.0, 20.0]"]
    assert report["axes"]["tau_q"]["max_abs"] > 0 or report["axes"]["tau_r"]["max_abs"] > 0
    assert (tmp_path / "p" / "rerun_wrench.png").stat().st_size > 0


def test_plot_from_log_writes_the_figures(sil_log: tuple[Path, list[dict]], tmp_path: Path) -> None:
    path, _ = sil_log
    out = tmp_path / "figs"
    assert cli(["plot", str(path), "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"trajectory.png", "velocities.png", "attitude_inputs.png", "lyapunov.png", "bearing.png"} <= names
    assert all((out / n).stat().st_size > 1000 for n in names)


def test_rerun_needs_the_controller_topics(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from log_test_utils import sample_message
    from rclpy.serialization import serialize_message

    from auv_homing_ros.log.writer import McapLogWriter

    path = tmp_path / "imu_only.mcap"
    with McapLogWriter(path) as w:
        w.add_topic(topics.AHRS_IMU.fqn, "sensor_msgs/msg/Imu")
        w.write(topics.AHRS_IMU.fqn, serialize_message(sample_message("sensor_msgs/msg/Imu", 0)), 1_000)
    with pytest.raises(LogFileError, match="no usbl/tdoa topic"):
        rerun(path)
    assert cli(["rerun", str(path)]) == 2
    assert topics.USBL_TDOA.name in capsys.readouterr().err


def test_rerun_bad_override_is_one_line(
    sil_log: tuple[Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    path, _ = sil_log
    assert cli(["rerun", str(path), "--set", "controller.k2=-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("auv-homing: error:") and "\n" not in err


def test_rerun_takes_the_runs_node_parameters(
    sil_log: tuple[Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    """A declared mounting changes what the re-run feeds the law (the logged DVL is in the body frame,
    so rotating it by 90° about z changes every command after the first DVL sample)."""
    path, _ = sil_log
    rotated = rerun(path, params={"dvl_mount_rpy_deg": [0.0, 0.0, 90.0]}, rel_tol=1e-9)
    assert any(axis.first_divergence_s is not None for axis in rotated.axes)
    code = cli(["rerun", str(path), "--json", "--param", "controller.dvl_mount_rpy_deg=[0.0,0.0,90.0]"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert max(a["max_abs"] for a in report["axes"].values()) > 0


@pytest.mark.parametrize(
    ("item", "expected"),
    [
        ("controller.k2=0.1", "--set controller.k2"),  # a scenario setting: given with --set
        ("controller.no_such=1", "has no parameter 'no_such'"),
        ("simulator.rate=2.0", "no node 'simulator'"),
    ],
)
def test_rerun_refuses_a_parameter_it_cannot_use(
    sil_log: tuple[Path, list[dict]], capsys: pytest.CaptureFixture[str], item: str, expected: str
) -> None:
    path, _ = sil_log
    assert cli(["rerun", str(path), "--param", item]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and "\n" not in err, err


def test_rerun_of_the_direction_source_needs_its_messages(sil_log: tuple[Path, list[dict]]) -> None:
    path, _ = sil_log
    with pytest.raises(LogFileError, match="usbl/direction"):
        rerun(path, overrides=["usbl.direction_source=direction"])
