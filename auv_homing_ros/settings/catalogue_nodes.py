"""Node settings besides the controller's: those several nodes share, the driver's, simulator's, recorder's.

None of them is a scenario key except ``usbl.sound_speed`` (the array's sound speed, which the
driver and the controller declare as ``sound_speed``) and ``usbl.device`` (what the USBL delivers:
the driver's adapter, the simulated device). The sensors' mounting (``*_frame_id``,
``*_mount_rpy_deg``, ``*_lever_arm``) is declared by the controller, which compensates it, and by
the simulator, which simulates sensors mounted so.
"""

from __future__ import annotations

import ipaddress
from typing import Any

from auv_homing_ros.settings.setting import Rule, Setting

__all__ = ["FIRST_SHARED", "LAST_SHARED", "RECORDER_SETTINGS", "SIMULATOR_SETTINGS", "USBL_DRIVER_SETTINGS"]

_ARRAY_USERS = ("controller", "usbl_driver")
_FRAME_USERS = ("controller", "usbl_driver", "simulator")
_EVERY_NODE = ("controller", "usbl_driver", "simulator", "recorder")
_MOUNT_USERS = ("controller", "simulator")


def _ip_literal(value: Any) -> str | None:
    try:
        ipaddress.ip_address(value)
    except ValueError:
        return f"{value!r} is not a numeric IPv4/IPv6 address (e.g. 127.0.0.1, 0.0.0.0, ::1)"
    return None


FIRST_SHARED: tuple[Setting, ...] = (
    Setting(
        "node", "array", "semi_spherical_17", "",
        "hydrophone array: a preset name under config/arrays (semi_spherical_17, tetrahedral_4) or the path "
        "of a YAML file with keys receivers (N x 3, body FRD, m) and offset (3, m); the driver and the "
        "controller must load the same one (the controller checks usbl/geometry)",
        kind="str", nodes=_ARRAY_USERS,
    ),
    Setting(
        "usbl", "sound_speed", 1500.0, "m/s", "speed of sound in water, Vp (sea water: 1450 .. 1570)",
        lo=1300.0, hi=1700.0, scenario="required", nodes=_ARRAY_USERS,
    ),
)  # fmt: skip

LAST_SHARED: tuple[Setting, ...] = (
    Setting(
        "node", "frame_convention", "ned_frd", "",
        "frames on the ROS side: 'ned_frd' (the paper's world NED / body FRD, frame ids world_ned / "
        "base_link_frd) or 'enu_flu' (REP-103 world ENU / body FLU, world_enu / base_link); the same on "
        "every node",
        kind="str", choices=("ned_frd", "enu_flu"), nodes=_FRAME_USERS,
    ),
    Setting(
        "node", "body_frame_id", "", "",
        "frame_id of the node's body-frame messages (controller/wrench, usbl/direction, the simulator's "
        "sensors); empty: base_link_frd (ned_frd) or base_link (enu_flu)",
        kind="str", nodes=_FRAME_USERS,
    ),
    *(
        Setting(
            "node", f"{sensor}_frame_id", "", "",
            f"frame_id of {what} (the controller rejects a message in any other frame; the {writer} writes "
            "it); empty: the body frame id (body_frame_id)",
            kind="str", nodes=nodes,
        )
        for sensor, what, writer, nodes in (
            ("dvl", "the DVL's dvl/velocity and dvl/water_velocity", "simulator", _MOUNT_USERS),
            ("ahrs", "the AHRS's ahrs/imu", "simulator", _MOUNT_USERS),
            ("usbl", "an angles or position device's usbl/direction", "usbl_driver",
             ("controller", "usbl_driver")),
        )
    ),
    *(
        Setting(
            "node", f"{sensor}_mount_rpy_deg", [0.0, 0.0, 0.0], "deg",
            f"mounting rotation of the {what}: roll, pitch, yaw (ZYX) of its frame in the body frame, so "
            f"that a vector v_s in its axes is R v_s in body axes (the tf rotation body -> {sensor} frame); "
            "the simulator simulates a sensor mounted so",
            kind="floats", length=3, lo=-360.0, hi=360.0, nodes=_MOUNT_USERS,
        )
        for sensor, what in (("dvl", "DVL"), ("ahrs", "AHRS"), ("usbl", "USBL transceiver"))
    ),
    Setting(
        "node", "dvl_lever_arm", [0.0, 0.0, 0.0], "m",
        "DVL position from the centre of mass, body frame: velocities are brought to the centre of mass, "
        "v = R v_dvl - omega x r (the simulator simulates a DVL mounted there)",
        kind="floats", length=3, lo=-100.0, hi=100.0, nodes=_MOUNT_USERS,
    ),
    Setting(
        "node", "usbl_lever_arm", [0.0, 0.0, 0.0], "m",
        "USBL transceiver position from the centre of mass, body frame: with a fresh usbl/range rho the "
        "direction is taken from the centre of mass, (r + rho d)/|r + rho d|; without a range as measured",
        kind="floats", length=3, lo=-100.0, hi=100.0, nodes=("controller",),
    ),
    Setting(
        "node", "diagnostics_period", 1.0, "s wall", "period of /diagnostics reports (steady clock)",
        lo=0.1, hi=60.0, nodes=_FRAME_USERS,
    ),
    Setting(
        "node", "warn_period", 5.0, "s", "shortest interval between warnings about rejected input",
        lo=0.1, hi=3600.0, nodes=_ARRAY_USERS, runtime=True,
    ),
    Setting(
        "node", "use_sim_time", False, "",
        "follow /clock (true in SIL, where the simulator publishes it; the simulator itself runs on wall "
        "time); fixed at start: the node's clocks and timers are built on it",
        kind="bool", nodes=_EVERY_NODE,
    ),
    Setting(
        "node", "executor", "single", "",
        "rclpy executor the node spins in: 'single' (SingleThreadedExecutor, for vehicles) or 'events' "
        "(the experimental EventsExecutor: less CPU per callback, faster SIL; upstream reports crashes "
        "on shutdown, so only when asked for)",
        kind="str", choices=("single", "events"), nodes=_EVERY_NODE,
    ),
    Setting(
        "node", "autostart", True, "",
        "managed (lifecycle) node: configure and activate itself at start, as a plain node would; false: "
        "stay unconfigured until a lifecycle manager drives it through ~/change_state",
        kind="bool", nodes=_ARRAY_USERS,
    ),
)  # fmt: skip

USBL_DRIVER_SETTINGS: tuple[Setting, ...] = (
    Setting(
        "usbl_driver", "input", "topic", "",
        "where pings come from: 'topic' (usbl/arrivals messages and usbl/lines device lines) or 'udp' "
        "(the line protocol of msg_docs/udp_line_protocol.md on udp_address:udp_port)",
        kind="str", choices=("topic", "udp"), nodes=("usbl_driver",),
    ),
    Setting(
        "usbl", "device", "arrivals", "",
        "what the USBL delivers: 'arrivals' (one arrival time per hydrophone of the array; PING lines or "
        "usbl/arrivals), 'angles' (a commercial USBL's bearing and elevation in its frame: ANGLES or "
        "Evologics USBLANGLES lines) or 'position' (x, y, z in its frame: FIX lines); "
        "msg_docs/udp_line_protocol.md",
        kind="str", choices=("arrivals", "angles", "position"), scenario="optional", nodes=("usbl_driver",),
    ),
    Setting(
        "usbl_driver", "udp_address", "127.0.0.1", "",
        "numeric IP address the UDP socket binds to (input 'udp'); 0.0.0.0 listens on every interface",
        kind="str", rule=Rule("a numeric IP address", _ip_literal), nodes=("usbl_driver",),
    ),
    Setting(
        "usbl_driver", "udp_port", 15500, "",
        "UDP port the socket binds to (input 'udp'); 0 lets the OS pick a free one (logged and reported on "
        "/diagnostics as udp_port)",
        kind="int", lo=0, hi=65535, nodes=("usbl_driver",),
    ),
    Setting(
        "usbl_driver", "answer_inputs", False, "",
        "publish usbl/handled after each input handled (accepted or refused), after its outputs: the "
        "lockstep SIL simulator waits for it before the step's AHRS sample (auv-homing sil sets it)",
        kind="bool", nodes=("usbl_driver",),
    ),
)  # fmt: skip

_S = ("simulator",)
SIMULATOR_SETTINGS: tuple[Setting, ...] = (
    Setting(
        "simulator", "scenario", "paper_section6", "",
        "scenario to simulate: a name under config/scenarios or the path of a scenario YAML (start, pinger, "
        "current, vehicle, array, sensor rates and noise, time limit, arrival radius)",
        kind="str", nodes=_S,
    ),
    Setting(
        "simulator", "scenario_set", [], "",
        "overrides of scenario keys, as auv-homing --set takes them (KEY=VALUE, YAML value), applied in "
        "order",
        kind="strs", nodes=_S,
    ),
    Setting(
        "simulator", "rate", 1.0, "-",
        "real-time factor: simulation seconds per wall second; 0 = as fast as possible (needs lockstep)",
        lo=0.0, hi=10000.0, nodes=_S, runtime=True,
    ),
    Setting(
        "simulator", "lockstep", True, "",
        "wait for the wrench computed from each AHRS sample before integrating (the core simulation's loop), "
        "and for the driver's usbl/handled of each USBL input before publishing the step's AHRS sample, so "
        "that the controller sees every step's inputs in one order and a run is reproducible; needs a "
        "controller that answers every sample (control_rate 0) and a usbl_driver with answer_inputs",
        kind="bool", nodes=_S,
    ),
    Setting(
        "simulator", "pipeline", False, "",
        "with lockstep: integrate each step with the wrench of the previous AHRS sample, so the controller "
        "computes while the simulator integrates (one integration step of command delay; faster on a "
        "multi-core machine); the next step's messages still wait for that wrench",
        kind="bool", nodes=_S,
    ),
    Setting(
        "simulator", "lockstep_timeout", 1.0, "s wall",
        "longest wait for the command of one AHRS sample before going on with the held one (counted as "
        "late), and for the driver's usbl/handled of one USBL input (counted as a late ping)",
        lo=0.001, hi=60.0, nodes=_S, runtime=True,
    ),
    Setting(
        "simulator", "publish_range", False, "",
        "also publish usbl/range (range array centre -> pinger, as a transponder's two-way travel time "
        "would give) with every ping",
        kind="bool", nodes=_S,
    ),
    Setting(
        "simulator", "fault_wait", 0.02, "s wall",
        "lockstep, during a scenario 'faults.stop_ahrs' interval: longest wait per skipped AHRS sample for a "
        "watchdog wrench of the controller",
        lo=0.0, hi=1.0, nodes=_S, runtime=True,
    ),
    Setting(
        "simulator", "start_timeout", 120.0, "s wall",
        "longest wait before t = 0 for the controller's controller/state and for every subscriber and "
        "publisher of the node's topics to be matched; then the node exits with an error naming what is not",
        lo=0.1, hi=3600.0, nodes=_S,
    ),
    Setting(
        "simulator", "start_delay", 0.5, "s wall",
        "wait this long, once every endpoint this node sees is matched (and start_wait_node has subscribed), "
        "before t = 0: the far end of a match (another node's subscription) can lag this node's side",
        lo=0.0, hi=60.0, nodes=_S,
    ),
    Setting(
        "simulator", "start_wait_node", "", "",
        "hold t = 0 until the node of this name (in this namespace; e.g. 'recorder') subscribes to each of "
        "start_wait_topics that has a publisher, so that a recording starts with the run; empty: do not wait",
        kind="str", nodes=_S,
    ),
    Setting(
        "simulator", "start_wait_topics", [], "",
        "the topics start_wait_node must subscribe to; empty: the recorder's default (every topic of the "
        "package); relative names resolve in this node's namespace",
        kind="strs", nodes=_S,
    ),
    Setting(
        "simulator", "clock_period", 0.0, "s",
        "period of /clock in sim time; 0: every integration step. Nodes with use_sim_time read the time from "
        "it (their header stamps and receive times are quantised to it); every /clock message costs each of "
        "them a callback",
        lo=0.0, hi=10.0, nodes=_S,
    ),
    Setting(
        "simulator", "ground_truth_rate", 10.0, "Hz", "rate of sim/ground_truth in sim time",
        lo=0.01, hi=10000.0, nodes=_S,
    ),
    Setting(
        "simulator", "summary_file", "", "",
        "write the run's JSON summary to this path when it ends (empty: do not write)", kind="str", nodes=_S,
    ),
    Setting(
        "simulator", "progress_file", "", "",
        "write the run's progress (sim time, real-time factor, controller state, stalls) as JSON to this "
        "path every progress_period wall seconds (empty: do not write); the SIL runner reads it",
        kind="str", nodes=_S,
    ),
    Setting(
        "simulator", "progress_period", 1.0, "s wall", "period of progress_file updates (steady clock)",
        lo=0.1, hi=60.0, nodes=_S,
    ),
    Setting(
        "simulator", "stall_gap", 1.0, "s wall",
        "a wall-clock gap at least this long between two simulation steps (the simulator stopped), or "
        "without an on-time command (the controller or driver stopped), is reported as a stall; the SIL "
        "runner sets the controller's stall_timeout",
        lo=0.01, hi=60.0, nodes=_S,
    ),
    Setting(
        "simulator", "exit_on_end", False, "",
        "exit the process when the run ends (arrival or time limit); the SIL runner sets it",
        kind="bool", nodes=_S,
    ),
    Setting(
        "simulator", "world_frame_id", "", "",
        "frame_id of sim/ground_truth; empty: world_ned (ned_frd) or world_enu (enu_flu)",
        kind="str", nodes=_S,
    ),
)  # fmt: skip

_R = ("recorder",)
RECORDER_SETTINGS: tuple[Setting, ...] = (
    Setting(
        "recorder", "output", "", "", "MCAP file to write; empty: auv_homing_<date>-<time>.mcap",
        kind="str", nodes=_R,
    ),
    Setting(
        "recorder", "topics", [], "",
        "topics to record; empty: every topic of the package (the topic registry); relative names resolve "
        "in this node's namespace",
        kind="strs", nodes=_R,
    ),
    Setting(
        "recorder", "flush_period", 0.5, "s wall",
        "time between flushes to disk (steady clock): the most a SIGKILL loses", lo=0.05, hi=1.0, nodes=_R,
    ),
    Setting(
        "recorder", "discovery_period", 0.2, "s wall",
        "time between looks for new publishers of the configured topics", lo=0.01, hi=10.0, nodes=_R,
    ),
    Setting(
        "recorder", "queue_depth", 1000, "",
        "subscription history depth (messages) per topic; absorbs write stalls",
        kind="int", lo=1, hi=100000, nodes=_R,
    ),
    Setting(
        "recorder", "compression", "zstd", "", "MCAP chunk compression",
        kind="str", choices=("zstd", "lz4", "none"), nodes=_R,
    ),
    Setting(
        "recorder", "chunk_size", 1024 * 1024, "bytes",
        "uncompressed MCAP chunk size at which a chunk is closed early", kind="int", lo=1024, hi=1 << 30,
        nodes=_R,
    ),
)  # fmt: skip
