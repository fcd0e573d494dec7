# USV of thesis section 3.1.4, Table 3.1 (identified from a real USV).
# Table 3.1 gives the inertia and damping of model (3) and l = 0.07 m. We read l as
# the lever arm of two differential thrusters (tau_r = l * (F_port - F_starboard)).
# The table gives no actuator limits or lags: the numbers under steering and
# propulsion are ours (see docs/thesis-deviations.md).
name: thesis-3.1
length_m: 1.0
m11: 1.956
m22: 2.405
m33: 0.403
d11: 2.436
d22: 12.992
d33: 0.0564
steering:
  kind: differential_thrust
  arm_m: 0.07            # Table 3.1: l
  limit_n: 6.0           # |F_port - F_starboard| -> |tau_r| <= 0.42 N m
  rate_limit_n_s: 30.0
  a_per_s: 10.0          # (42): u/u_o = b/(s + a), 0.1 s lag
  b_per_s: 10.0
propulsion:
  max_n: 8.0             # top speed max_n / d11 = 3.3 m/s
  min_n: -3.0
  rate_limit_n_s: 20.0
  a_per_s: 5.0
  b_per_s: 5.0
