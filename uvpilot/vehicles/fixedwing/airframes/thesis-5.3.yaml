# The UAV of thesis section 5.3 (its source [180]): the linear model (232) about a
# wings-level trim, SI units, angles in rad. Loaded by
# uvpilot.loading.catalogue.load_fixedwing_airframe into uvpilot.models.fixedwing.FixedWingParams.
# Every change from the printed matrices is an entry of docs/thesis-deviations.md (section
# "Fixed-wing UAV (chapter 5)"); the numbers below are the printed ones except where a
# comment says otherwise.
name: thesis-5.3
# Not printed. The beta row of A_l has g/V = 0.0706 in its fourth column, so
# V = 9.81 / 0.0706 = 139 m/s: the matrices belong to this speed, not to the
# leader's 10 m/s of 5.3.1.
trim_speed_mps: 139.0
gravity_mps2: 9.81           # the -9.81 of A_f's v row
# The airspeeds a mission may ask for: +-10 % of the trim speed, where a linear model
# about 139 m/s is still the model (our choice; the thesis flies 10 m/s on it).
speed_min_mps: 125.0
speed_max_mps: 153.0
# A_f: states [v, alpha, q, theta]
a_long:
  - [-0.0334, -2.977,   0.0,   -9.81]
  - [-0.0016, -4.133,   0.98,   0.0]
  - [ 0.0077, -140.2,  -4.435,  0.0]
  - [ 0.0,     0.0,     1.0,    0.0]
# B_f: inputs [elevator, throttle]. The printed throttle column is [-0.2453, -4.133, 0, 0]:
# its -4.133 repeats A_f's Z_alpha/V and its negative X_dt would slow the aircraft with
# more throttle. Here: [+0.2453, 0, 0, 0], thrust along the velocity.
b_long:
  - [-1.075,   0.2453]
  - [ 0.347,   0.0]
  - [-140.22,  0.0]
  - [ 0.0,     0.0]
# A_l: states [beta, p, r, phi]. The printed fourth state is psi with the row [0 0 1 0];
# the 0.0706 = g/V in the beta row is the bank angle's, so the fourth state is phi and its
# row is phi' = p: [0 1 0 0]. The heading psi' = r is a fifth state added in the model.
a_lat:
  - [-0.732,   -0.0143, -0.996,  0.0706]
  - [-893.0,   -9.059,   2.044,  0.0]
  - [ 101.673,  0.0186, -1.283,  0.0]
  - [ 0.0,      1.0,     0.0,    0.0]
# B_l: inputs [aileron, rudder], as printed.
b_lat:
  - [ 0.0,      0.244]
  - [ 328.653,  308.498]
  - [ 47.528,   102.891]
  - [ 0.0,      0.0]
# 5.3.1: "the deflections of actuators are all constrained in [-25 deg, 25 deg]" (238).
limit_deg: 25.0
# Not the thesis's. A throttle is not a deflection: +-25 "deg" of it would give
# +-0.2453 * 0.436 = +-0.107 m/s^2 of thrust, +-4.6 % of the trim thrust, and the aircraft
# could not hold its altitude more than 3.6 m/s off trim. The range follows from the
# model instead: in level trim the thrust equals the drag, and a drag ~ V^2 gives
# X_u = -2 D_0 / (m V), so D_0 / m = 0.0334 * 139 / 2 = 2.32 m/s^2; with the trim at half of
# the full thrust and idle at none (a stated assumption), the throttle spans +-D_0 / m
# about trim: 2.32 / 0.2453 = 9.46 units of B_f's throttle column (docs/thesis-deviations.md).
throttle_limit: 9.463
# Not in the thesis. The surface rates of the F-16 model in Stevens and Lewis, Aircraft
# Control and Simulation (from Nguyen et al., NASA TP-1538, 1979), whose elevator has the
# same +-25 deg limit: elevator 60, aileron 80, rudder 120 deg/s. The throttle (a
# "deflection" in Table 5.1) gets the elevator's 60, read as 1.047 units/s: from trim to full
# thrust in 9 s, a turbine's spool-up time.
rate_limit_deg_s: {elevator: 60.0, throttle: 60.0, aileron: 80.0, rudder: 120.0}
