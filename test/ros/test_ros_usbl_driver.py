"""usbl_driver as a real process: arrivals → TDOA order, UDP input, bad input counted, parameters."""

from __future__ import annotations

import socket

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ros_processes import CONFIG, Collector, NodeProcess, ProcessLauncher, RosProbe
from std_msgs.msg import Float64MultiArray

from auv_homing_ros.core.usbl import UsblArray
from auv_homing_ros.devices.usbl_lines import format_ping_line
from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG / "usbl_driver.yaml"
# config/arrays/tetrahedral_4.yaml, written out here so that the test does not trust the loader.
TETRA = np.array([[0.15, 0.0, 0.0], [0.0, 0.15, 0.0], [0.0, -0.075, 0.129904], [0.0, -0.075, -0.129904]])
VP = 1500.0


def _plane_wave_arrivals(d: np.ndarray, t0: float = 100.0) -> np.ndarray:
    """Arrival times at the tetrahedral receivers for a plane wave from unit direction d (FRD)."""
    return t0 - TETRA @ d / VP


def _driver_status(msg: DiagnosticArray) -> conv.DiagnosticSample | None:
    for s in conv.parse_diagnostic_array(msg):
        if s.name == "usbl_driver: pings":
            return s
    return None


def _start_driver(launcher: ProcessLauncher, **params: object) -> NodeProcess:
    proc = launcher.start("usbl_driver", params_file=PARAMS_FILE, params={"array": "tetrahedral_4", **params})
    proc.wait_for_line(r"fingerprint [0-9a-f]{16}", timeout=30.0)
    return proc


@pytest.mark.parametrize("convention", ["ned_frd", "enu_flu"])
def test_arrivals_topic_to_tdoa_in_paper_pair_order(
    convention: str, launcher: ProcessLauncher, probe: RosProbe
) -> None:
    tdoa = probe.subscribe(topics.USBL_TDOA)
    direction = probe.subscribe(topics.USBL_DIRECTION)
    proc = _start_driver(launcher, frame_convention=convention)
    # Latched geometry reaches a subscriber that joins after it was published.
    geometry = probe.subscribe(topics.USBL_GEOMETRY).wait(1)[0]
    info = conv.parse_geometry(geometry)
    assert info.fingerprint == UsblArray.create(TETRA, [2.0, 0.0, 0.0], VP).fingerprint()
    assert info.source == "tetrahedral_4"

    d = np.array([0.6, -0.48, 0.64])  # unit, FRD: ahead, to port, below
    arrivals = _plane_wave_arrivals(d)
    pub = probe.advertise(topics.USBL_ARRIVALS)
    probe.publish_until(pub, conv.build_arrivals(arrivals), tdoa)
    msg = tdoa.messages[0]

    t = arrivals
    expected = [t[0] - t[1], t[0] - t[2], t[0] - t[3], t[1] - t[2], t[1] - t[3], t[2] - t[3]]
    assert msg.layout.dim[0].label == "pairs" and msg.layout.dim[0].size == 6
    # the ping's stamp in the two padding values (data_offset 2), then the 6 TDOAs
    assert msg.layout.data_offset == 2 and len(msg.data) == 8
    np.testing.assert_allclose(msg.data[2:], expected, rtol=0, atol=1e-12)

    dmsg = direction.wait(1)[0]
    if convention == "ned_frd":
        assert dmsg.header.frame_id == "base_link_frd"
        np.testing.assert_allclose([dmsg.vector.x, dmsg.vector.y, dmsg.vector.z], d, atol=1e-6)
    else:
        assert dmsg.header.frame_id == "base_link"
        np.testing.assert_allclose([dmsg.vector.x, dmsg.vector.y, dmsg.vector.z], d * [1, -1, -1], atol=1e-6)
    assert proc.stop() == 0, proc.output


def _udp_endpoint(probe: RosProbe) -> tuple[str, int]:
    diag = probe.subscribe(topics.DIAGNOSTICS)
    msg = diag.wait_for(lambda m: _driver_status(m) is not None, timeout=30.0, what="from usbl_driver")
    status = _driver_status(msg)
    assert status is not None
    return status.values["udp_address"], int(status.values["udp_port"])


def _prime_udp(probe: RosProbe, tdoa: Collector[Float64MultiArray], endpoint: tuple[str, int]) -> int:
    """Send good pings until one comes back on usbl/tdoa (the DDS path is matched); the number sent."""
    line = format_ping_line(1.0, _plane_wave_arrivals(np.array([0.0, 0.0, -1.0]))).encode()
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        while not tdoa.messages:
            assert sent < 200, "no TDOA after 200 UDP pings"
            s.sendto(line, endpoint)
            sent += 1
            probe.spin_until(lambda: bool(tdoa.messages), 0.1)
    return sent


def test_udp_input_publishes_tdoa_and_counts_bad_lines(launcher: ProcessLauncher, probe: RosProbe) -> None:
    tdoa = probe.subscribe(topics.USBL_TDOA)
    diag = probe.subscribe(topics.DIAGNOSTICS)
    proc = _start_driver(launcher, input="udp", udp_port=0)
    host, port = _udp_endpoint(probe)
    assert host == "127.0.0.1" and port > 0
    primed = _prime_udp(probe, tdoa, (host, port))

    def all_primes_in(m: DiagnosticArray) -> bool:
        st = _driver_status(m)
        return st is not None and st.values["pings_accepted"] == str(primed)

    diag.wait_for(all_primes_in, timeout=30.0, what=f"with {primed} pings accepted")
    del tdoa.messages[:]

    d1 = np.array([1.0, 0.0, 0.0])
    d2 = np.array([0.0, 0.6, 0.8])
    good = [
        format_ping_line(10.0, _plane_wave_arrivals(d1)),
        format_ping_line(11.0, _plane_wave_arrivals(d2)),
    ]
    bad = [
        "PONG 1.0 0 0 0 0",  # bad_keyword
        "PING 1.0 0 0 0",  # wrong_count
        "PING 1.0 0 0 0 zero",  # not_a_number
        "PING -1.0 0 0 0 0",  # non_finite (negative stamp)
        "PING 1.0 0 0 nan 0",  # too_few_receivers (one of 4 hydrophones missing: 3 remain)
        "PING 1.0 0 0.001 0 0",  # exceeds_baseline (1 ms over the 0.26 m longest baseline)
        "PING 1.0 5 5 5 5",  # no_direction
    ]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        # Two pings in one datagram (CRLF), then every bad line, then a non-ASCII datagram.
        s.sendto((good[0] + "\r\n" + good[1] + "\n").encode(), (host, port))
        s.sendto("\n".join(bad).encode(), (host, port))
        s.sendto(b"\xff\xfe PING \x00", (host, port))
    msgs = tdoa.wait(2)
    arr = UsblArray.create(TETRA, [2.0, 0.0, 0.0], VP)
    (stamp1, tdoa1), (stamp2, tdoa2) = (conv.parse_tdoa_stamped(m) for m in msgs[:2])
    np.testing.assert_allclose(tdoa1, arr.tdoa_from_direction(d1), atol=1e-12)
    np.testing.assert_allclose(tdoa2, arr.tdoa_from_direction(d2), atol=1e-12)
    assert (stamp1, stamp2) == (10.0, 11.0)  # the lines' own stamps

    def counted(m: DiagnosticArray) -> bool:
        st = _driver_status(m)
        return st is not None and st.values["rejected_total"] == str(len(bad) + 1)

    st = _driver_status(diag.wait_for(counted, timeout=30.0, what="counting every bad line"))
    assert st is not None
    for reason in ("bad_keyword", "wrong_count", "not_a_number", "non_finite", "too_few_receivers"):
        assert st.values[f"rejected_{reason}"] == "1", (reason, st.values)
    assert st.values["rejected_exceeds_baseline"] == "1"
    assert st.values["rejected_no_direction"] == "1"
    assert st.values["rejected_not_text"] == "1"
    assert st.values["pings_accepted"] == str(primed + 2)
    assert st.level is conv.DiagnosticLevel.WARN
    proc.wait_for_line(r"WARN.*rejected a ping", timeout=10.0)
    assert proc.alive()
    assert proc.stop() == 0, proc.output


def test_bad_arrivals_message_is_counted_not_fatal(launcher: ProcessLauncher, probe: RosProbe) -> None:
    tdoa = probe.subscribe(topics.USBL_TDOA)
    diag = probe.subscribe(topics.DIAGNOSTICS)
    proc = _start_driver(launcher)
    pub = probe.advertise(topics.USBL_ARRIVALS)
    good = conv.build_arrivals(_plane_wave_arrivals(np.array([0.0, 0.0, 1.0])))
    probe.publish_until(pub, good, tdoa)
    wrong_label = conv.build_arrivals(np.zeros(4))
    wrong_label.layout.dim[0].label = "pairs"
    pub.publish(conv.build_arrivals(np.zeros(3)))  # 3 arrivals for 4 hydrophones
    pub.publish(wrong_label)
    pub.publish(conv.build_arrivals(np.array([0.0, np.inf, 0.0, 0.0])))
    pub.publish(good)
    tdoa.wait(len(tdoa.messages) + 1)

    def counted(m: DiagnosticArray) -> bool:
        st = _driver_status(m)
        return st is not None and st.values["rejected_total"] == "3"

    st = _driver_status(diag.wait_for(counted, timeout=30.0, what="counting 3 bad messages"))
    assert st is not None
    assert st.values["rejected_wrong_count"] == "1"
    assert st.values["rejected_bad_message"] == "1"
    assert st.values["rejected_non_finite"] == "1"
    assert proc.stop() == 0, proc.output


def test_answer_inputs_answers_every_input_accepted_or_refused(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    """With ``answer_inputs`` one ``usbl/handled`` per input message, refused ones included (the
    lockstep SIL's handshake); without it the driver has no such publisher."""
    plain = _start_driver(launcher)
    assert probe.spin_until(lambda: probe.node.count_publishers(topics.USBL_TDOA.fqn) == 1, 20.0)
    assert probe.node.count_publishers(topics.USBL_HANDLED.fqn) == 0
    assert plain.stop() == 0, plain.output

    tdoa = probe.subscribe(topics.USBL_TDOA)
    handled = probe.subscribe(topics.USBL_HANDLED)
    proc = _start_driver(launcher, answer_inputs=True)
    assert probe.spin_until(lambda: probe.node.count_publishers(topics.USBL_HANDLED.fqn) == 1, 20.0)
    pub = probe.advertise(topics.USBL_ARRIVALS)
    good = conv.build_arrivals(_plane_wave_arrivals(np.array([0.0, 0.0, 1.0])))
    probe.publish_until(pub, good, handled)
    probe.spin_for(0.5)
    accepted, answered = len(tdoa.messages), len(handled.messages)
    assert answered == accepted > 0
    pub.publish(conv.build_arrivals(np.zeros(3)))  # 3 arrivals for 4 hydrophones: refused
    pub.publish(conv.build_arrivals(np.array([0.0, np.inf, 0.0, 0.0])))  # refused
    pub.publish(good)
    handled.wait(answered + 3)
    tdoa.wait(accepted + 1)
    probe.spin_for(0.5)
    assert (len(handled.messages), len(tdoa.messages)) == (answered + 3, accepted + 1)
    assert proc.stop() == 0, proc.output


@pytest.mark.parametrize(
    ("params", "named"),
    [
        ({"sound_speed": -5.0}, "sound_speed"),
        ({"sound_speed": 1500}, "sound_speed"),  # an integer for a double
        ({"array": "no_such_array"}, "array"),
        ({"input": "serial"}, "input"),
        ({"udp_address": "localhost"}, "udp_address"),
        ({"frame_convention": "enu"}, "frame_convention"),
        ({"tdoa_tolerance": 1.0}, "tdoa_tolerance"),
        ({"sound_sped": 1500.0}, "sound_sped"),  # a typo is not silently ignored
    ],
)
def test_invalid_parameter_at_start_exits_nonzero_naming_it(
    params: dict[str, object], named: str, launcher: ProcessLauncher
) -> None:
    proc = launcher.start("usbl_driver", params_file=PARAMS_FILE, params=params)
    code = proc.wait_exit(timeout=30.0)
    assert code != 0
    line = proc.wait_for_line(r"FATAL", timeout=5.0)
    assert f"'{named}'" in line, proc.output


def test_udp_port_in_use_is_a_clear_start_error(launcher: ProcessLauncher) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        proc = launcher.start(
            "usbl_driver", params_file=PARAMS_FILE, params={"input": "udp", "udp_port": port}
        )
        assert proc.wait_exit(timeout=30.0) == 2
    line = proc.wait_for_line(r"FATAL", timeout=5.0)
    assert "'udp_port'" in line and "cannot bind" in line


def test_runtime_set_parameters_rejects_invalid_with_reason(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    diag = probe.subscribe(topics.DIAGNOSTICS)
    proc = _start_driver(launcher)
    cases = {
        "tdoa_tolerance": (-1.0, "out of range"),
        "warn_period": (0.0, "out of range"),
        "sound_speed": (1480.0, "read-only"),
        "array": ("semi_spherical_17", "read-only"),
    }
    for name, (value, why) in cases.items():
        (result,) = probe.set_parameters("usbl_driver", {name: value})
        assert not result.successful, name
        assert why in result.reason and name in result.reason, result.reason
    (wrong_type,) = probe.set_parameters("usbl_driver", {"tdoa_tolerance": "big"})
    assert not wrong_type.successful and "type" in wrong_type.reason
    assert probe.get_parameters("usbl_driver", ["tdoa_tolerance"]) == [2e-5]

    # A valid change is accepted and applied (the processor's tolerance on /diagnostics).
    (ok,) = probe.set_parameters("usbl_driver", {"tdoa_tolerance": 5e-5})
    assert ok.successful, ok.reason

    def applied(m: DiagnosticArray) -> bool:
        st = _driver_status(m)
        return st is not None and float(st.values["tdoa_tolerance"]) == 5e-5

    diag.wait_for(applied, timeout=30.0, what="with tdoa_tolerance 5e-5")
    assert proc.stop() == 0, proc.output


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_clean_exit_on_signal(sig: str, launcher: ProcessLauncher) -> None:
    import signal

    proc = _start_driver(launcher, input="udp", udp_port=0)
    proc.proc.send_signal(getattr(signal, sig))
    assert proc.wait_exit(timeout=15.0) == 0, proc.output
    assert "Traceback" not in proc.output
