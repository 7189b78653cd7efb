"""SIL with the inputs of a real vehicle: a commercial USBL's fixes, mounted sensors, a dead hydrophone."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from ros_processes import CONFIG, NodeProcess, ProcessLauncher, RosProbe

from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics

pytestmark = [pytest.mark.ros, pytest.mark.slow]

#: A commercial USBL: bearing and elevation with 1° noise, one fix a second, 0.3 s after its ping.
COMMERCIAL_USBL = [
    "usbl.device=angles",
    "usbl.direction_source=direction",
    "usbl.angle_noise_std_deg=1.0",
    "usbl.ping_period=1.0",
    "usbl.fix_latency=0.3",
    "usbl.between_pings=rotate",
]
#: A DVL 1 m aft rotated 90° about z, an AHRS rotated 180° about x (upside down), in their own frames.
MOUNTING = {
    "dvl_frame_id": "dvl_link",
    "dvl_mount_rpy_deg": "[0.0,0.0,90.0]",
    "dvl_lever_arm": "[-1.0,0.0,0.0]",
    "ahrs_frame_id": "ahrs_link",
    "ahrs_mount_rpy_deg": "[180.0,0.0,0.0]",
}


def _summary(proc: NodeProcess) -> dict[str, object]:
    line = next(line for line in reversed(proc.lines) if line.startswith("{"))
    return dict(json.loads(line))


def _core_summary(*sets: str) -> dict[str, object]:
    """``auv-homing simulate paper_section6 --json`` (the core simulation): its JSON summary."""
    argv = [sys.executable, "-m", "auv_homing_ros.cli", "simulate", "paper_section6", "--json"]
    for s in sets:
        argv += ["--set", s]
    core = subprocess.run(argv, capture_output=True, text=True, check=True)
    return dict(json.loads(core.stdout.strip().splitlines()[-1]))


def _sil(launcher: ProcessLauncher, name: str, sets: list[str], args: list[str]) -> dict[str, object]:
    argv = ["auv-homing", "sil", "paper_section6", "--json", "--domain-id", os.environ["ROS_DOMAIN_ID"]]
    for s in sets:
        argv += ["--set", s]
    proc = launcher.start_command([*argv, *args], name=name)
    assert proc.wait_exit(timeout=1800.0) == 0, proc.output
    return _summary(proc)


def test_direction_source_fed_by_a_commercial_usbl_arrives_within_2_m(
    launcher: ProcessLauncher, tmp_path: Path
) -> None:
    """The paper scenario through the three nodes, the driver reading the simulator's Evologics
    sentences: the vehicle passes the pinger within 2 m and the controller declares the arrival. The
    simulator's own radius (5 cm) is out of reach, so the closest approach is measured, not where the
    run stopped."""
    sets = [*COMMERCIAL_USBL, "scenario.arrival_radius=0.05", "scenario.duration=760.0"]
    summary = _sil(launcher, "sil_commercial_usbl", sets, ["--log-dir", str(tmp_path)])
    assert float(summary["cpa_m"]) <= 2.0, summary  # type: ignore[arg-type]
    assert summary["controller_states"] == ["homing", "arrived"], summary["controller_states"]
    assert summary["late_commands"] == 0 and summary["late_pings"] == 0, summary
    controller = (tmp_path / "controller.log").read_text()
    assert "pings from usbl/direction" in controller
    assert "rejected" not in controller, controller  # no fix refused (stale, frame, norm)
    driver = (tmp_path / "usbl_driver.log").read_text()
    assert "device 'angles'" in driver and "rejected" not in driver, driver


def test_mounted_dvl_and_ahrs_declared_arrive_like_the_plain_paper_scenario(
    launcher: ProcessLauncher,
) -> None:
    """Both nodes get the mounting: the simulator simulates the sensors so, the controller compensates
    (v = R v_dvl − ω × r, R_body = R_ahrs Rᵀ); the arrival is the plain scenario's through SIL (sensors
    at the centre of mass in body axes) within 1 %."""
    plain = _sil(launcher, "sil_plain", [], [])
    assert plain["arrived"] is True, plain
    params = [f"--param={node}.{k}={v}" for node in ("simulator", "controller") for k, v in MOUNTING.items()]
    summary = _sil(launcher, "sil_mounted", [], params)
    assert summary["arrived"] is True and float(summary["cpa_m"]) <= 1.0, summary  # type: ignore[arg-type]
    t_sil, t_plain = float(summary["t_arrival_s"]), float(plain["t_arrival_s"])  # type: ignore[arg-type]
    assert abs(t_sil - t_plain) <= 0.01 * t_plain, (t_sil, t_plain)
    assert summary["controller_states"] == ["homing"], summary["controller_states"]
    assert summary["late_commands"] == 0, summary


def test_undeclared_mounting_is_rejected_by_frame_and_reported(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    """The simulator's DVL and AHRS publish in dvl_link and ahrs_link; the controller, told nothing,
    refuses every sample by its frame, stays safe (τ = 0) and says why on /diagnostics and in its log."""
    diag = probe.subscribe(topics.DIAGNOSTICS)
    state = probe.subscribe(topics.CONTROLLER_STATE, topics.LATCHED_QOS)
    sim_time = {"use_sim_time": True}
    launcher.start("usbl_driver", CONFIG / "usbl_driver.yaml", params={**sim_time, "answer_inputs": True})
    ctl = launcher.start(
        "controller", CONFIG / "controller.yaml", params={**sim_time, "diagnostics_period": 0.2}
    )
    mounted = {k: json.loads(v) if v.startswith("[") else v for k, v in MOUNTING.items()}
    launcher.start("simulator", CONFIG / "simulator.yaml", params={**mounted, "start_timeout": 60.0})

    def rejected_by_frame(m: object) -> bool:
        entries = {s.name: s for s in conv.parse_diagnostic_array(m)}  # type: ignore[arg-type]
        names = ("controller: ahrs", "controller: dvl_ground", "controller: dvl_water")
        return all(
            n in entries and int(entries[n].values.get("rejected_wrong_frame", "0")) >= 3 for n in names
        )

    msg = diag.wait_for(rejected_by_frame, timeout=90.0, what="refusing the DVL and AHRS by their frames")
    entries = {s.name: s for s in conv.parse_diagnostic_array(msg)}
    for name, frame in (("ahrs", "ahrs_link"), ("dvl_ground", "dvl_link"), ("dvl_water", "dvl_link")):
        e = entries[f"controller: {name}"]
        assert e.values["accepted"] == "0", e.values
        assert f"frame_id '{frame}' is not the expected 'base_link_frd'" in e.message, e.message
    homing = entries["controller: homing"]
    assert homing.level == conv.DiagnosticLevel.ERROR and homing.message.startswith("safe: ahrs stale"), (
        homing
    )
    assert [m.data for m in state.messages][-1] == "safe"
    assert "homing" not in [m.data for m in state.messages]
    ctl.wait_for_line(r"WARN.*rejected ahrs \(wrong_frame\): frame_id 'ahrs_link'", timeout=20.0)
    ctl.wait_for_line(r"WARN.*rejected dvl_(ground|water) \(wrong_frame\): frame_id 'dvl_link'", timeout=20.0)


def test_one_hydrophone_missing_from_every_ping_still_arrives(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    """Hydrophone 5 of 17 never detects: the driver drops its pairs in every ping (counted), the paper
    scenario arrives like the core simulation's (within 2 %). Pings are refused only in the near field
    (the last metres: no plane wave, ‖d̂‖ falls), as the core's supervised run refuses them with every
    hydrophone."""
    diag = probe.subscribe(topics.DIAGNOSTICS)
    core = _core_summary()
    argv = ["auv-homing", "sil", "paper_section6", "--json", "--domain-id", os.environ["ROS_DOMAIN_ID"]]
    proc = launcher.start_command([*argv, "--set", "faults.missing_hydrophones=[5]"], name="sil_missing")
    assert probe.spin_until(lambda: not proc.alive(), 1800.0), "sil did not end"
    assert proc.wait_exit(timeout=10.0) == 0, proc.output
    summary = _summary(proc)
    assert summary["arrived"] is True and float(summary["cpa_m"]) <= 1.0, summary  # type: ignore[arg-type]
    t_sil, t_core = float(summary["t_arrival_s"]), float(core["t_arrival_s"])  # type: ignore[arg-type]
    assert abs(t_sil - t_core) <= 0.02 * t_core, (t_sil, t_core)
    assert summary["controller_states"] == ["homing"], summary["controller_states"]
    assert summary["faults"] == {"missing_hydrophones": [5]}, summary["faults"]
    reports = [
        s for m in diag.messages for s in conv.parse_diagnostic_array(m) if s.name == "usbl_driver: pings"
    ]
    assert reports, "no usbl_driver report"
    last = reports[-1].values
    assert int(last["pings_accepted"]) > 10_000 and last["missing_receivers"] == last["pings_accepted"], last
    assert last["rejected_total"] == last["rejected_inconsistent_plane_wave"], last
    far = [r.values for r in reports if float(r.values["last_stamp"]) < t_sil - 2.0]
    refused_far = [v for v in far if v["rejected_total"] != "0"]
    assert far and not refused_far, refused_far[:1]
