# Unmanned quadrotor helicopter (UQH) of thesis sections 2.1.2, 4.1 and 4.2:
# model (4), mixer (5), motors (7)-(10). Table 4.1 gives m, I_x, I_y, I_z, L, C,
# K_m and omega_m; every other number below says where it comes from.
# Loaded by uvpilot.models.quadrotor.load_airframe.
name: thesis-4.1
mass_kg: 1.4                  # Table 4.1: m
# Not in Table 4.1; 9.81 is the value the thesis writes wherever it gives g a number.
gravity_mps2: 9.81
ix_kgm2: 0.03                 # Table 4.1: I_x
iy_kgm2: 0.03                 # Table 4.1: I_y
iz_kgm2: 0.04                 # Table 4.1: I_z
arm_m: 0.25                   # Table 4.1: L
# Table 4.1: C = 1 (listed without unit; in (5) it turns a thrust in N into a yaw
# moment in N m, so it is a length in m).
thrust_to_moment_m: 1.0
motor_gain_n: 120.0           # Table 4.1: K_m (N of steady thrust per unit PWM)
motor_bandwidth_rad_s: 15.0   # Table 4.1: omega_m
# Drag K_1..K_6 of (4): not in Table 4.1. We take the values usually quoted with this
# model form in the literature (K_1 = K_2 = K_3 = 0.01 N s/m, K_4 = K_5 = K_6 = 0.012
# N m s/rad). They are small on purpose: at 1 m/s the drag is 0.01 N against a
# 13.7 N weight, which is why (6) may drop them.
drag_translational_ns_m: [0.01, 0.01, 0.01]    # K_1, K_2, K_3
drag_rotational_nms_rad: [0.012, 0.012, 0.012] # K_4, K_5, K_6
pwm_min: 0.0                  # sections 4.1.3 and 4.2.3: PWM in [0, 0.05]
pwm_max: 0.05
pwm_rate_limit_per_s: 0.05    # section 4.2.3: PWM rate under 0.05 per second
# Phi_d and Phi_r of (9)-(10): not given. Phi_d = K_m * pwm_max = 6 N is the most a
# motor can make with the PWM range above; Phi_r = K_m * 0.05 /s = 6 N/s is the thrust
# rate the PWM rate limit implies when F follows K_m u_pwm (F ~ K_m u_pwm => |F_r| ~
# K_m |du_pwm/dt|). Thrust is limited to [0, Phi_d] (propellers do not reverse).
thrust_limit_n: 6.0
thrust_rate_limit_n_s: 6.0
# The landing gear on the ground (not in the thesis: model (4) has no ground). Coulomb
# friction of rubber feet on wet concrete, mu_s = 0.7 and mu_k = 0.5 (textbook friction
# tables; dry concrete is 1.0 / 0.7, so these err towards sliding). A touchdown faster
# than 0.5 m/s (a 1.3 cm drop; the speed the landing legs are flown at) is a crash.
ground:
  static_friction: 0.7
  kinetic_friction: 0.5
  crash_speed_mps: 0.5
