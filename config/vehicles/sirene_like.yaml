# A representative shuttle-class AUV of the SIRENE kind, for the paper's Section VI scenario.
#
# Provenance: the paper simulates "a simplified model of the SIRENE vehicle" (its ref. [3]) but
# prints no parameter table. These values are NOT SIRENE's data: they are round numbers of the
# right order for a box-shaped ~4 m, ~2 t underwater shuttle, chosen by this project, that keep the
# paper's assumptions: neutral buoyancy (W = B, so g_v = 0), equal sway and heave added masses
# (m_v = m_w, needed by the proof of Theorem 1 through eq. 9), centre of buoyancy above the centre
# of mass (r_B with negative z in the FRD body frame: roll and pitch are statically stable).
#
# Units: SI. Body frame FRD (x forward, y starboard, z down), origin at the centre of mass.
name: sirene_like
M: [2200.0, 4000.0, 4000.0]         # m_u, m_v, m_w [kg], rigid body 2000 kg + added mass
J: [600.0, 2500.0, 2500.0]          # J_xx, J_yy, J_zz [kg m^2], including added inertia
D_lin: [100.0, 500.0, 500.0]        # X_u, Y_v, Z_w [N/(m/s)]
D_quad: [200.0, 1500.0, 1500.0]     # X_|u|u, Y_|v|v, Z_|w|w [N/(m/s)^2]
Dw_lin: [500.0, 2000.0, 2000.0]     # K_p, M_q, N_r [N m/(rad/s)]
Dw_quad: [500.0, 4000.0, 4000.0]    # K_|p|p, M_|q|q, N_|r|r [N m/(rad/s)^2]
r_B: [0.0, 0.0, -0.05]              # centre of buoyancy relative to the centre of mass [m]
W: 19620.0                          # weight [N] (2000 kg x 9.81 m/s^2)
B: 19620.0                          # buoyancy [N]; W = B: neutrally buoyant
# Actuator saturation (used by the controller's limiter). The paper assumes unlimited actuators;
# these are what a thruster set of this class could give: about 3x the 1.0 kN surge force needed
# for 2 m/s, and moments well above those the Section VI manoeuvre demands.
limits:
  tau_u: 3000.0                     # [N]
  tau_q: 3000.0                     # [N m]
  tau_r: 3000.0                     # [N m]
