# Parameters of the simulator node with their defaults, generated from the settings registry
# (auv_homing_ros/settings/): do not edit here, edit the registry and run
# `auv-homing params --write config`. Load with
#   ros2 run auv_homing_ros simulator --ros-args --params-file config/simulator.yaml
# The key /**/simulator applies the file to the node in any namespace. Doubles need a decimal point.
/**/simulator:
  ros__parameters:
    # scenario to simulate: a name under config/scenarios or the path of a scenario YAML (start,
    #   pinger, current, vehicle, array, sensor rates and noise, time limit, arrival radius)
    #   (read-only)
    scenario: paper_section6
    # overrides of scenario keys, as auv-homing --set takes them (KEY=VALUE, YAML value), applied in
    #   order; a list of strings (read-only)
    scenario_set: []
    # real-time factor: simulation seconds per wall second; 0 = as fast as possible (needs lockstep)
    #   [-]; in [0, 10000] (settable at runtime)
    rate: 1.0
    # wait for the wrench computed from each AHRS sample before integrating (the core simulation's
    #   loop), and for the driver's usbl/handled of each USBL input before publishing the step's
    #   AHRS sample, so that the controller sees every step's inputs in one order and a run is
    #   reproducible; needs a controller that answers every sample (control_rate 0) and a
    #   usbl_driver with answer_inputs (read-only)
    lockstep: true
    # with lockstep: integrate each step with the wrench of the previous AHRS sample, so the
    #   controller computes while the simulator integrates (one integration step of command delay;
    #   faster on a multi-core machine); the next step's messages still wait for that wrench
    #   (read-only)
    pipeline: false
    # longest wait for the command of one AHRS sample before going on with the held one (counted as
    #   late), and for the driver's usbl/handled of one USBL input (counted as a late ping) [s
    #   wall]; in [0.001, 60] (settable at runtime)
    lockstep_timeout: 1.0
    # also publish usbl/range (range array centre -> pinger, as a transponder's two-way travel time
    #   would give) with every ping (read-only)
    publish_range: false
    # lockstep, during a scenario 'faults.stop_ahrs' interval: longest wait per skipped AHRS sample
    #   for a watchdog wrench of the controller [s wall]; in [0, 1] (settable at runtime)
    fault_wait: 0.02
    # longest wait before t = 0 for the controller's controller/state and for every subscriber and
    #   publisher of the node's topics to be matched; then the node exits with an error naming what
    #   is not [s wall]; in [0.1, 3600] (read-only)
    start_timeout: 120.0
    # wait this long, once every endpoint this node sees is matched (and start_wait_node has
    #   subscribed), before t = 0: the far end of a match (another node's subscription) can lag this
    #   node's side [s wall]; in [0, 60] (read-only)
    start_delay: 0.5
    # hold t = 0 until the node of this name (in this namespace; e.g. 'recorder') subscribes to each
    #   of start_wait_topics that has a publisher, so that a recording starts with the run; empty:
    #   do not wait (read-only)
    start_wait_node: ''
    # the topics start_wait_node must subscribe to; empty: the recorder's default (every topic of
    #   the package); relative names resolve in this node's namespace; a list of strings (read-only)
    start_wait_topics: []
    # period of /clock in sim time; 0: every integration step. Nodes with use_sim_time read the time
    #   from it (their header stamps and receive times are quantised to it); every /clock message
    #   costs each of them a callback [s]; in [0, 10] (read-only)
    clock_period: 0.0
    # rate of sim/ground_truth in sim time [Hz]; in [0.01, 10000] (read-only)
    ground_truth_rate: 10.0
    # write the run's JSON summary to this path when it ends (empty: do not write) (read-only)
    summary_file: ''
    # write the run's progress (sim time, real-time factor, controller state, stalls) as JSON to
    #   this path every progress_period wall seconds (empty: do not write); the SIL runner reads it
    #   (read-only)
    progress_file: ''
    # period of progress_file updates (steady clock) [s wall]; in [0.1, 60] (read-only)
    progress_period: 1.0
    # a wall-clock gap at least this long between two simulation steps (the simulator stopped), or
    #   without an on-time command (the controller or driver stopped), is reported as a stall; the
    #   SIL runner sets the controller's stall_timeout [s wall]; in [0.01, 60] (read-only)
    stall_gap: 1.0
    # exit the process when the run ends (arrival or time limit); the SIL runner sets it (read-only)
    exit_on_end: false
    # frame_id of sim/ground_truth; empty: world_ned (ned_frd) or world_enu (enu_flu) (read-only)
    world_frame_id: ''
    # frames on the ROS side: 'ned_frd' (the paper's world NED / body FRD, frame ids world_ned /
    #   base_link_frd) or 'enu_flu' (REP-103 world ENU / body FLU, world_enu / base_link); the same
    #   on every node; one of: ned_frd, enu_flu (read-only)
    frame_convention: ned_frd
    # frame_id of the node's body-frame messages (controller/wrench, usbl/direction, the simulator's
    #   sensors); empty: base_link_frd (ned_frd) or base_link (enu_flu) (read-only)
    body_frame_id: ''
    # frame_id of the DVL's dvl/velocity and dvl/water_velocity (the controller rejects a message in
    #   any other frame; the simulator writes it); empty: the body frame id (body_frame_id)
    #   (read-only)
    dvl_frame_id: ''
    # frame_id of the AHRS's ahrs/imu (the controller rejects a message in any other frame; the
    #   simulator writes it); empty: the body frame id (body_frame_id) (read-only)
    ahrs_frame_id: ''
    # mounting rotation of the DVL: roll, pitch, yaw (ZYX) of its frame in the body frame, so that a
    #   vector v_s in its axes is R v_s in body axes (the tf rotation body -> dvl frame); the
    #   simulator simulates a sensor mounted so [deg]; 3 numbers; in [-360, 360] (every element)
    #   (read-only)
    dvl_mount_rpy_deg: [0.0, 0.0, 0.0]
    # mounting rotation of the AHRS: roll, pitch, yaw (ZYX) of its frame in the body frame, so that
    #   a vector v_s in its axes is R v_s in body axes (the tf rotation body -> ahrs frame); the
    #   simulator simulates a sensor mounted so [deg]; 3 numbers; in [-360, 360] (every element)
    #   (read-only)
    ahrs_mount_rpy_deg: [0.0, 0.0, 0.0]
    # mounting rotation of the USBL transceiver: roll, pitch, yaw (ZYX) of its frame in the body
    #   frame, so that a vector v_s in its axes is R v_s in body axes (the tf rotation body -> usbl
    #   frame); the simulator simulates a sensor mounted so [deg]; 3 numbers; in [-360, 360] (every
    #   element) (read-only)
    usbl_mount_rpy_deg: [0.0, 0.0, 0.0]
    # DVL position from the centre of mass, body frame: velocities are brought to the centre of
    #   mass, v = R v_dvl - omega x r (the simulator simulates a DVL mounted there) [m]; 3 numbers;
    #   in [-100, 100] (every element) (read-only)
    dvl_lever_arm: [0.0, 0.0, 0.0]
    # period of /diagnostics reports (steady clock) [s wall]; in [0.1, 60] (read-only)
    diagnostics_period: 1.0
    # follow /clock (true in SIL, where the simulator publishes it; the simulator itself runs on
    #   wall time); fixed at start: the node's clocks and timers are built on it (read-only)
    use_sim_time: false
    # rclpy executor the node spins in: 'single' (SingleThreadedExecutor, for vehicles) or 'events'
    #   (the experimental EventsExecutor: less CPU per callback, faster SIL; upstream reports
    #   crashes on shutdown, so only when asked for); one of: single, events (read-only)
    executor: single
