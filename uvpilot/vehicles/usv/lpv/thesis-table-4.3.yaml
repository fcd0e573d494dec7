# Surge-steering LPV model of thesis section 4.4, Table 4.3 (a model ship [138]).
# The coefficients are affine in the overall mass m:
#   m11 = m + m11_offset_kg, m33 = m33_kg, d11 = d11,
#   d33 = d33_0 + d33_per_kg * m,  N_theta = rudder moment per degree.
# The thesis's vertex matrices A_a1, B_a1 (m = 23.8 kg) reproduce these numbers
# (B_r = N_theta / m33 = 0.01028 per degree of rudder); we keep radians in code,
# so the moment is converted with 180/pi when loaded.
# Table 4.3's sway terms (m22 = m - 10, d23 = 9.25 + m, ...) are not used: the
# model (178) neglects sway (Assumption 7).
name: thesis-table-4.3
m11_offset_kg: 2.0
m33_kg: 2.76
d11: 0.7225
d33_0: 1.9
d33_per_kg: 0.046
rudder_moment_per_deg_nm: 0.0284
mass_min_kg: 23.8        # rho underbar of 4.4.4
mass_max_kg: 80.0        # rho bar of 4.4.4
effectiveness_min: 0.5   # (226) has 0.1; see the note below
thrust_limit_n: 2.0      # 4.4.4: propulsion force within +-2 N
rudder_limit_deg: 30.0   # 4.4.4: rudder within +-30 deg
# effectiveness_min: (226) spans the rudder effectiveness over [0.1, 1]. With that
# box the common-Lyapunov LMIs (188)-(189) end in a numerical error in Clarabel for
# our weights, so the design box stops at 0.5, the fault size of 4.4.4.
