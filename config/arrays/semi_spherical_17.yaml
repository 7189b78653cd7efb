# The paper's 17-receiver semi-spherical USBL array on the nose (Section VI). The paper prints no
# coordinates: this is a symmetric layout of that kind, radius 0.25 m (pole + ring of 8 at 45 deg +
# ring of 8 on the equator, rotated 22.5 deg), mounted 2.0 m ahead of the centre of mass.
# Units: metres, body frame FRD (x forward, y starboard, z down), relative to the array centre.
# `offset` is the array centre relative to the vehicle's centre of mass (body frame, m).
# Receivers are numbered 1..N in this order; TDOA pair k follows the paper's order
# (1,2),(1,3),...,(1,N),(2,3),...,(N-1,N).
# N = 17, M = 136 pairs; max |TDOA| = 333.3 us at 1500 m/s.
receivers:
  - [0.250000, 0.000000, 0.000000]
  - [0.176777, 0.176777, 0.000000]
  - [0.176777, 0.125000, 0.125000]
  - [0.176777, 0.000000, 0.176777]
  - [0.176777, -0.125000, 0.125000]
  - [0.176777, -0.176777, 0.000000]
  - [0.176777, -0.125000, -0.125000]
  - [0.176777, -0.000000, -0.176777]
  - [0.176777, 0.125000, -0.125000]
  - [0.000000, 0.230970, 0.095671]
  - [0.000000, 0.095671, 0.230970]
  - [0.000000, -0.095671, 0.230970]
  - [0.000000, -0.230970, 0.095671]
  - [0.000000, -0.230970, -0.095671]
  - [0.000000, -0.095671, -0.230970]
  - [0.000000, 0.095671, -0.230970]
  - [0.000000, 0.230970, -0.095671]
offset: [2.000, 0.000, 0.000]
