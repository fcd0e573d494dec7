# USV of thesis section 4.4.4, Table 4.3 (a model ship [138]) at its nominal mass
# m = 23.8 kg (m_0 = rho underbar of 4.4.4), for the LPV fault-tolerant controller
# (control law lpv-ftc). Table 4.3 gives its coefficients as functions of the mass m:
#   m11 = m + 2 = 25.8 kg          m22 = m - 10 = 13.8 kg       m33 = 2.76 kg m^2
#   d11 = 0.7225 kg/s              d22 = 0.8897 kg/s
#   d33 = 1.9 + 0.046 m = 1.9 + 1.0948 = 2.9948 kg m^2/s
#   N_theta = 0.0284 N m per degree of rudder = 0.0284 * 180/pi = 1.62720 N m/rad
# (B_r = N_theta / m33 = 0.01028 per degree, the thesis's B_a1.)
# The SITL flies this vessel on the thesis's surge-steering model (178)-(184)
# (dynamics: lpv-178) with the mass-dependent coefficients of ../lpv/thesis-table-4.3.yaml,
# starting at 23.8 kg; a mission's sim.payload changes the mass. The diagonal entries
# above are that model's at 23.8 kg (the loader checks them to 0.1 %) and are what the
# controllers read; m22 and d22 only matter with dynamics: 3dof, where model (3) with
# this small sway damping turns ~30 times slower than (178) (docs/thesis-deviations.md 47).
# The sway-yaw couplings m23 = m32 = 0.046 m and d23 = 9.25 + m, d32 = 7.9687 are
# left out: with them Table 4.3's sway-yaw block is open-loop unstable (an eigenvalue
# of +2.67/s at 23.8 kg, docs/thesis-deviations.md item 41), and (178) itself neglects
# sway (Assumption 7).
# Limits of 4.4.4: thrust within +-2 N, rudder within +-30 deg. The thesis models no
# actuator lag or rate limit ((178) takes theta and tau directly); the lags and rates
# below are ours, fast against the closed loop so that (178) stays a fair model.
name: thesis-4.3
dynamics: lpv-178
lpv:
  params: thesis-table-4.3     # the shipped ../lpv/thesis-table-4.3.yaml
  mass_kg: 23.8                # m_0 of 4.4.4
m11: 25.8
m22: 13.8
m33: 2.76
d11: 0.7225
d22: 0.8897
d33: 2.9948
steering:
  kind: rudder
  moment_per_rad_nm: 1.62720   # Table 4.3: N_theta = 0.0284 N m/deg
  limit_deg: 30.0              # 4.4.4
  rate_limit_deg_s: 60.0       # ours: 0.5 s from hard over to midships
  a_per_s: 10.0                # ours: (42) with a 0.1 s lag
  b_per_s: 10.0
propulsion:
  max_n: 2.0                   # 4.4.4
  min_n: -2.0                  # 4.4.4
  rate_limit_n_s: 10.0         # ours
  a_per_s: 5.0                 # ours: 0.2 s lag
  b_per_s: 5.0
