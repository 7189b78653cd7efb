# Parameters of the simulator node (ros2 run auv_homing_ros simulator --ros-args --params-file
# config/simulator.yaml). Every key is also described in the node's ParameterDescriptors.
# The simulator runs on wall time and publishes /clock: never set use_sim_time for it.
simulator:
  ros__parameters:
    # Scenario: a name under config/scenarios or a scenario YAML path (start, pinger, current,
    # vehicle, array, sensor rates and noise, time limit, arrival radius). Read-only.
    scenario: paper_section6
    # Real-time factor: simulated seconds per wall second; 0.0 = as fast as the loop goes (needs
    # lockstep). Runtime-settable.
    rate: 1.0
    # Wait for the wrench computed from each AHRS sample before integrating (the core simulation's
    # loop); needs the controller's control_rate 0.0. Read-only. Not bit-for-bit repeatable: the
    # TDOAs pass through usbl_driver without a wait, so a ping can reach the controller a step late.
    lockstep: true
    # With lockstep: integrate each step with the previous AHRS sample's wrench while the controller
    # computes the next one (one step of command delay; faster on several cores). Read-only.
    pipeline: false
    lockstep_timeout: 1.0                # [s wall] then go on with the held command (counted late)
    fault_wait: 0.02                     # [s wall] scenario faults.stop_ahrs: wait per skipped sample
    start_timeout: 120.0                 # [s wall] wait for controller/state 'homing'. Read-only.
    start_delay: 0.0                     # [s wall] shortest t = 0 handshake (recording). Read-only.
    start_wait_node: ""                  # hold t = 0 until this node (e.g. recorder) subscribes to each of
    start_wait_topics:                   # these topics that has a publisher (the recorder's defaults). Read-only.
      [usbl/arrivals, usbl/tdoa, usbl/direction, usbl/geometry, dvl/velocity, dvl/water_velocity, ahrs/imu,
       controller/wrench, controller/state, sim/ground_truth, /clock, /diagnostics]
    clock_period: 0.0                    # [s sim] period of /clock; 0.0 = every integration step
    ground_truth_rate: 10.0              # [Hz sim] rate of sim/ground_truth
    # Also publish usbl/range (array centre -> pinger, as a transponder's two-way travel time would
    # give) with every ping; the controller then slows down and declares arrival by range. Read-only.
    publish_range: false
    summary_file: ""                     # JSON summary written at the end (empty: none). Read-only.
    exit_on_end: false                   # exit at arrival / time limit (the SIL runner sets true)
    frame_convention: ned_frd            # ned_frd (paper) or enu_flu (REP-103). Read-only.
    world_frame_id: ""                   # empty: world_ned / world_enu. Read-only.
    body_frame_id: ""                    # empty: base_link_frd / base_link. Read-only.
    diagnostics_period: 1.0              # /diagnostics period [s, wall]. Read-only.
