# The paper's Section VI case (see paper_section6.yaml) with actuator saturation: the vehicle of
# config/vehicles/sirene_like.yaml with its pitch and yaw torques limited to 400 N m (the unlimited
# law asks for up to about 1.6 kN m in the first second of the turn) and the controller clipping
# its command to the limits. `--plot` draws the limits on the input figures.
description: Paper Section VI with saturated actuators (tau_q, tau_r limited to 400 N m)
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
  saturate: true                        # clip commands to the vehicle's limits (paper: no limits)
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
vehicle:                              # sirene_like (config/vehicles) with tighter torque limits
  M: [2200.0, 4000.0, 4000.0]         # m_u, m_v, m_w [kg], rigid body 2000 kg + added mass
  J: [600.0, 2500.0, 2500.0]          # J_xx, J_yy, J_zz [kg m^2], including added inertia
  D_lin: [100.0, 500.0, 500.0]        # X_u, Y_v, Z_w [N/(m/s)]
  D_quad: [200.0, 1500.0, 1500.0]     # X_|u|u, Y_|v|v, Z_|w|w [N/(m/s)^2]
  Dw_lin: [500.0, 2000.0, 2000.0]     # K_p, M_q, N_r [N m/(rad/s)]
  Dw_quad: [500.0, 4000.0, 4000.0]    # K_|p|p, M_|q|q, N_|r|r [N m/(rad/s)^2]
  r_B: [0.0, 0.0, -0.05]              # centre of buoyancy relative to the centre of mass [m]
  W: 19620.0                          # weight [N] (2000 kg x 9.81 m/s^2)
  B: 19620.0                          # buoyancy [N]; W = B: neutrally buoyant
  limits:
    tau_u: 3000.0                     # [N]
    tau_q: 400.0                      # [N m]
    tau_r: 400.0                      # [N m]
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
