# A minimal 4-receiver non-coplanar array (forward tip + triangle in the y-z plane), 0.15 m.
# Units: metres, body frame FRD (x forward, y starboard, z down), relative to the array centre.
# `offset` is the array centre relative to the vehicle's centre of mass (body frame, m).
# Receivers are numbered 1..N in this order; TDOA pair k follows the paper's order
# (1,2),(1,3),...,(1,N),(2,3),...,(N-1,N).
# N = 4, M = 6 pairs; max |TDOA| = 173.2 us at 1500 m/s.
receivers:
  - [0.150000, 0.000000, 0.000000]
  - [0.000000, 0.150000, 0.000000]
  - [0.000000, -0.075000, 0.129904]
  - [0.000000, -0.075000, -0.129904]
offset: [2.000, 0.000, 0.000]
