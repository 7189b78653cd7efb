# The paper's Section VI case (see paper_section6.yaml) with a vehicle trimmed as real AUVs are:
# config/vehicles/sirene_like_buoyant_0p2.yaml, 0.2 % positively buoyant (B = 1.002 W), so that it
# surfaces when power fails. The paper's law assumes W = B: the steady heave through the water is not
# in d_d, and it passes the pinger at about 1.17 m, outside the 1 m arrival radius
# (benchmarks/bench_buoyancy.py). This preset therefore turns on controller.heave_compensation, the
# option beyond the paper that builds d_d from the commanded surge and the measured sway and heave
# through the water (docs/paper-to-code.md); with it the vehicle arrives. Every other value is
# paper_section6's.
#
# Frames: inertial NED (x north, y east, z down, m); body FRD (x forward, y starboard, z down).
description: Paper Section VI with a 0.2 % buoyant vehicle and heave compensation (beyond the paper)
scenario:
  start_position: [0.0, 0.0, 50.0]      # [m] NED, centre of mass at t = 0
  start_rpy_deg: [0.0, 0.0, 0.0]        # [deg] roll, pitch, yaw (ZYX) at t = 0
  start_velocity: [2.0, 0.0, 0.0]       # [m/s] body frame, velocity through the water at t = 0
  target_position: [500.0, 500.0, 500.0]  # [m] NED, the pinger
  current: [0.0, -1.0, 0.0]             # [m/s] NED, constant ocean current (inertial frame)
  duration: 1500.0                      # [s] time limit
  arrival_radius: 1.0                   # [m] stop when the USBL array centre is this close
  seed: 1                               # random seed (noise, dropouts)
controller:
  desired_speed: 2.0                    # V_d [m/s], surge speed through the water
  K1: [0.0, 1.0e-4, 1.0e-4]             # diag(K1) [1/s]; the first entry is unused by the law
  k2: 0.025                             # surge gain [1/s]
  K3: [40.0, 40.0]                      # diag(K3) [1/s], pitch and yaw rate error gains
  use_current: true                     # true: Section V (eqs. 11, 13); false: Section IV baseline
  saturate: false                       # clip commands to the vehicle's limits (paper: no limits)
  heave_compensation: true              # d_d from surge, measured sway and heave (beyond the paper)
usbl:
  receivers: semi_spherical_17          # preset in config/arrays, a YAML path, or an N×3 list [m]
  # offset: [2.0, 0.0, 0.0]             # [m] array centre from the centre of mass (preset's if absent)
  sound_speed: 1500.0                   # V_p [m/s], used by the controller and the simulated water
  toa_noise_std: 0.0                    # [s] per-hydrophone timing noise (std of a Gaussian)
  toa_quantization: 0.0                 # [s] timing quantization step (0: none)
  ping_period: 0.01                     # [s] time between pings (the paper assumes continuous TDOAs)
  ping_dropout: 0.0                     # probability that a ping is lost
  between_pings: hold                   # law input between pings: hold (last TDOAs) or rotate (AHRS)
sensors:
  ahrs_rate: 100.0                      # [Hz] AHRS rate; the law is evaluated on every sample
  dvl_rate: 100.0                       # [Hz] DVL rate (velocity over ground and through water)
  dvl_noise_std: 0.0                    # [m/s] DVL noise per axis
  gyro_noise_std: 0.0                   # [rad/s] AHRS rate noise per axis
vehicle: sirene_like_buoyant_0p2        # 0.2 % positively buoyant (B = 1.002 W)
sim:
  dt: 0.01                              # [s] RK4 step
  log_period: 0.1                       # [s] log decimation
# Optional fault injection, read by the SIL simulator node only (the core simulation ignores it).
# Intervals are [t0, t1] of sim time [s], active for t0 <= t < t1; every key is optional.
# faults:
#   stop_ahrs: [20.0, 22.0]             # no ahrs/imu messages
#   stop_tdoa: [30.0, 32.0]             # no pings
#   bottom_lock_loss: [40.0, 60.0]      # no dvl/velocity (dvl/water_velocity continues)
#   nan_burst_imu: [50.0, 50.5]         # ahrs/imu with NaN attitude and rates
#   outlier_rate: 0.01                  # fraction of TDOA pairs corrupted (multipath) per ping [-]
