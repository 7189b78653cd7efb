# The paper's Section VI case (see paper_section6.yaml) with the sensors a vehicle has:
# USBL pings once a second with 1 us per-hydrophone timing noise, 1 us quantization and 5 % lost
# pings; DVL at 10 Hz with 0.01 m/s noise per axis; AHRS at 100 Hz with 1e-4 rad/s rate noise.
# Between pings the law is fed the last ping's TDOAs (zero-order hold).
description: Paper Section VI with sampled, noisy sensors (1 s pings, 1 us timing noise, 10 Hz DVL)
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
usbl:
  receivers: semi_spherical_17          # preset in config/arrays, a YAML path, or an N×3 list [m]
  # offset: [2.0, 0.0, 0.0]             # [m] array centre from the centre of mass (preset's if absent)
  sound_speed: 1500.0                   # V_p [m/s], used by the controller and the simulated water
  toa_noise_std: 1.0e-6                  # [s] per-hydrophone timing noise (std of a Gaussian)
  toa_quantization: 1.0e-6               # [s] timing quantization step (0: none)
  ping_period: 1.0                      # [s] time between pings (the paper assumes continuous TDOAs)
  ping_dropout: 0.05                    # probability that a ping is lost
  between_pings: hold                   # law input between pings: hold (last TDOAs) or rotate (AHRS)
sensors:
  ahrs_rate: 100.0                      # [Hz] AHRS rate; the law is evaluated on every sample
  dvl_rate: 10.0                        # [Hz] DVL rate (velocity over ground and through water)
  dvl_noise_std: 0.01                   # [m/s] DVL noise per axis
  gyro_noise_std: 1.0e-4                 # [rad/s] AHRS rate noise per axis
vehicle: sirene_like                    # preset in config/vehicles, a YAML path, or the parameters
sim:
  dt: 0.01                              # [s] RK4 step
  log_period: 0.1                       # [s] log decimation
