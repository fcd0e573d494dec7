# USV of thesis section 3.2.5, Table 3.2 (a 1.2 m model ship [111]).
# b_2 = 0.0028385 is the yaw acceleration per degree of rudder in (40); as a moment
# per radian that is b_2 * m33 * 180/pi = 0.44887 N m/rad. W1 = W2 = 1 give the
# rudder lag a = b = 1/s of (42)-(43). Rudder +-35 deg, rate +-20 deg/s as in 3.2.5.
# The propulsion numbers are ours (Table 3.2 gives none).
name: thesis-3.2
length_m: 1.2
m11: 25.8
m22: 33.8
m33: 2.76
d11: 12.0
d22: 17.0
d33: 0.5
steering:
  kind: rudder
  moment_per_rad_nm: 0.44887
  limit_deg: 35.0
  rate_limit_deg_s: 20.0
  a_per_s: 1.0           # Table 3.2: W1
  b_per_s: 1.0           # Table 3.2: W2
propulsion:
  max_n: 10.0
  min_n: -5.0
  rate_limit_n_s: 10.0
  a_per_s: 2.0
  b_per_s: 2.0
