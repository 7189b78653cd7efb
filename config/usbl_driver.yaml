# Parameters of the usbl_driver node (ros2 run auv_homing_ros usbl_driver --ros-args --params-file
# config/usbl_driver.yaml). Every key is also described in the node's ParameterDescriptors
# (`ros2 param describe /usbl_driver <name>`). Doubles must be written with a decimal point.
usbl_driver:
  ros__parameters:
    # Hydrophone array: a preset under config/arrays (semi_spherical_17, tetrahedral_4) or the path
    # of a YAML file with keys `receivers` (N x 3, body FRD, m) and `offset` (3, m). Read-only.
    # The controller must load the same array: it compares the fingerprint on usbl/geometry.
    array: semi_spherical_17
    # Speed of sound in water Vp [m/s], 1300.0 .. 1700.0. Read-only.
    sound_speed: 1500.0
    # Where pings come from: `topic` (usbl/arrivals, Float64MultiArray of arrival times) or `udp`
    # (the line protocol of msg_docs/udp_line_protocol.md). Read-only.
    input: topic
    # UDP input only: numeric address to bind (127.0.0.1 keeps it on this machine; 0.0.0.0 listens
    # on every interface) and port (0 = let the OS pick; reported on /diagnostics). Read-only.
    udp_address: 127.0.0.1
    udp_port: 15500
    # Allowed excess of |TDOA| over a pair's baseline / Vp before the ping is rejected [s],
    # 0.0 .. 1e-3. Settable at runtime.
    tdoa_tolerance: 2.0e-05
    # ROS-side frames: ned_frd (paper: NED world, FRD body) or enu_flu (REP-103). Read-only.
    frame_convention: ned_frd
    # frame_id of usbl/direction; empty = base_link_frd (ned_frd) / base_link (enu_flu). Read-only.
    body_frame_id: ""
    # Period of /diagnostics reports [s], 0.1 .. 60.0 (steady clock). Read-only.
    diagnostics_period: 1.0
    # Shortest interval between two warnings about rejected input [s], 0.1 .. 3600.0. Runtime.
    warn_period: 5.0
    # Follow /clock (true in SIL, where the simulator publishes it).
    use_sim_time: false
