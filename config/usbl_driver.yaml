# Parameters of the usbl_driver node with their defaults, generated from the settings registry
# (auv_homing_ros/settings/): do not edit here, edit the registry and run
# `auv-homing params --write config`. Load with
#   ros2 run auv_homing_ros usbl_driver --ros-args --params-file config/usbl_driver.yaml
# The key /**/usbl_driver applies the file to the node in any namespace. Doubles need a decimal point.
/**/usbl_driver:
  ros__parameters:
    # hydrophone array: a preset name under config/arrays (semi_spherical_17, tetrahedral_4) or the
    #   path of a YAML file with keys receivers (N x 3, body FRD, m) and offset (3, m); the driver
    #   and the controller must load the same one (the controller checks usbl/geometry) (read-only)
    array: semi_spherical_17
    # speed of sound in water, Vp (sea water: 1450 .. 1570) [m/s]; in [1300, 1700] (read-only)
    sound_speed: 1500.0
    # allowed excess of |TDOA| over a pair's baseline / sound speed (timing noise, sound-speed
    #   error): a ping beyond the longest baseline is rejected, a pair beyond its own is an outlier
    #   [s]; in [0, 0.001] (settable at runtime)
    tdoa_tolerance: 2.0e-05
    # residual below which a TDOA pair is never an outlier [s]; in [1e-09, 0.001] (read-only)
    tdoa_outlier_abs: 1.0e-05
    # outlier threshold in robust standard deviations of the residuals [-]; in [0.5, 100]
    #   (read-only)
    tdoa_outlier_sigma: 4.0
    # largest accepted | |d_hat| - 1 | of the least-squares direction (plane-wave consistency; 1 or
    #   more accepts any direction) [-]; in [0.0001, 10] (read-only)
    tdoa_norm_tolerance: 0.2
    # smallest accepted ratio of the smallest to the largest singular value of the used pairs'
    #   baselines (4 non-coplanar receivers) [-]; positive (> 0) and at most 1 (read-only)
    tdoa_min_singular_ratio: 0.001
    # stop removing outlier pairs (and reject the ping) once this fraction of the valid pairs is
    #   gone [-]; in [0, 1) (read-only)
    tdoa_max_outlier_fraction: 0.5
    # where pings come from: 'topic' (usbl/arrivals messages and usbl/lines device lines) or 'udp'
    #   (the line protocol of msg_docs/udp_line_protocol.md on udp_address:udp_port); one of: topic,
    #   udp (read-only)
    input: topic
    # what the USBL delivers: 'arrivals' (one arrival time per hydrophone of the array; PING lines
    #   or usbl/arrivals), 'angles' (a commercial USBL's bearing and elevation in its frame: ANGLES
    #   or Evologics USBLANGLES lines) or 'position' (x, y, z in its frame: FIX lines);
    #   msg_docs/udp_line_protocol.md; one of: arrivals, angles, position (read-only)
    device: arrivals
    # numeric IP address the UDP socket binds to (input 'udp'); 0.0.0.0 listens on every interface;
    #   a numeric IP address (read-only)
    udp_address: 127.0.0.1
    # UDP port the socket binds to (input 'udp'); 0 lets the OS pick a free one (logged and reported
    #   on /diagnostics as udp_port); an integer; in [0, 65535] (read-only)
    udp_port: 15500
    # publish usbl/handled after each input handled (accepted or refused), after its outputs: the
    #   lockstep SIL simulator waits for it before the step's AHRS sample (auv-homing sil sets it)
    #   (read-only)
    answer_inputs: false
    # frames on the ROS side: 'ned_frd' (the paper's world NED / body FRD, frame ids world_ned /
    #   base_link_frd) or 'enu_flu' (REP-103 world ENU / body FLU, world_enu / base_link); the same
    #   on every node; one of: ned_frd, enu_flu (read-only)
    frame_convention: ned_frd
    # frame_id of the node's body-frame messages (controller/wrench, usbl/direction, the simulator's
    #   sensors); empty: base_link_frd (ned_frd) or base_link (enu_flu) (read-only)
    body_frame_id: ''
    # frame_id of an angles or position device's usbl/direction (the controller rejects a message in
    #   any other frame; the usbl_driver writes it); empty: the body frame id (body_frame_id)
    #   (read-only)
    usbl_frame_id: ''
    # period of /diagnostics reports (steady clock) [s wall]; in [0.1, 60] (read-only)
    diagnostics_period: 1.0
    # shortest interval between warnings about rejected input [s]; in [0.1, 3600] (settable at
    #   runtime)
    warn_period: 5.0
    # follow /clock (true in SIL, where the simulator publishes it; the simulator itself runs on
    #   wall time); fixed at start: the node's clocks and timers are built on it (read-only)
    use_sim_time: false
    # rclpy executor the node spins in: 'single' (SingleThreadedExecutor, for vehicles) or 'events'
    #   (the experimental EventsExecutor: less CPU per callback, faster SIL; upstream reports
    #   crashes on shutdown, so only when asked for); one of: single, events (read-only)
    executor: single
    # managed (lifecycle) node: configure and activate itself at start, as a plain node would;
    #   false: stay unconfigured until a lifecycle manager drives it through ~/change_state
    #   (read-only)
    autostart: true
