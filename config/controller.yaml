# Parameters of the controller node (ros2 run auv_homing_ros controller --ros-args --params-file
# config/controller.yaml). Every key is also described in the node's ParameterDescriptors.
# Doubles must be written with a decimal point. Defaults: the paper's Section VI values.
controller:
  ros__parameters:
    # Hydrophone array: the same preset/file and sound speed as the usbl_driver's. The node compares
    # its fingerprint with usbl/geometry and refuses to start on a mismatch. Read-only.
    array: semi_spherical_17
    sound_speed: 1500.0                  # Vp [m/s], 1300.0 .. 1700.0. Read-only.
    # Vehicle model (masses, inertias, damping, buoyancy, actuator limits): a preset under
    # config/vehicles or a YAML path. Read-only.
    vehicle: sirene_like
    # Law gains (paper Section VI); settable at runtime (validated, then applied at once).
    desired_speed: 2.0                   # V_d [m/s], surge speed through the water, 0.01 .. 20.0
    K1: [0.0, 1.0e-4, 1.0e-4]            # diag(K1) [1/s]; k11 unused, k12 and k13 > 0
    k2: 0.025                            # surge speed error gain [1/s], > 0
    K3: [40.0, 40.0]                     # diag(K3) [1/s], pitch and yaw rate error gains, > 0
    use_current: true                    # true: Section V (current v - v_r); false: Section IV
    saturate: false                      # clip commands to the vehicle's limits
    # 0.0: a command on every AHRS sample; > 0: at most this many per second of AHRS stamps [Hz].
    control_rate: 0.0
    # Homing enabled at start; toggle with the ~/enable service (std_srvs/SetBool). Read-only.
    start_enabled: true
    # Wait for usbl/geometry and check it (false only for a TDOA source without the driver). Read-only.
    require_geometry: true
    # Allowed excess of |TDOA| over baseline / Vp before a TDOA array is rejected [s], 0.0 .. 1e-3.
    tdoa_tolerance: 2.0e-05
    # ROS-side frames: ned_frd (paper) or enu_flu (REP-103); same as every other node. Read-only.
    frame_convention: ned_frd
    body_frame_id: ""                    # empty: base_link_frd / base_link. Read-only.
    diagnostics_period: 1.0              # /diagnostics period [s], steady clock. Read-only.
    warn_period: 5.0                     # shortest interval between warnings on rejected input [s]
    use_sim_time: false                  # true in SIL (the simulator publishes /clock)
