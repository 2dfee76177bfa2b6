# The closed-form PHANToM 1.5 dynamics of models/haptic_arm/haptic_arm_dynamics.* (Cavusoglu,
# Feygin, Tendick 2002): M, C, N, the tip kinematics and Jacobian. The source is compiled in
# directly and only Eigen is linked: the closed form depends on nothing else of the bench.
lb_add_test(haptic_arm_dynamics_test
            SOURCES haptic_arm_dynamics_test.cc
                    ${LB_ROOT}/models/haptic_arm/haptic_arm_dynamics.cc
            LIBS Eigen3::Eigen)
# The model: the spec's closed chain against the closed form, the reference, parameters.
lb_add_test(haptic_arm_model_test SOURCES haptic_arm_model_test.cc LIBS lb_models)
# Bullet and ODE against the reference on the open-loop scenario (first order in h).
lb_add_test(haptic_arm_engines_test SOURCES haptic_arm_engines_test.cc LIBS lb_run)
# In the loop: the encoder-derived sensors against the closed form at the quantised angles, the
# current amplifier, the velocity-source user's power and energy per cycle (Colgate & Schenkel),
# the wall with the hand.
lb_add_test(haptic_arm_loop_test SOURCES haptic_arm_loop_test.cc LIBS lb_run)
# The wavelet-PID chapter's experiment (bench/scenarios/haptic_arm_ch1_*.toml): the PD's and the
# MRPID's steady-state errors against N(theta)/K, the MRPID unstable at 1 kHz, the angle noise.
lb_add_test(haptic_arm_ch1_test SOURCES haptic_arm_ch1_test.cc LIBS lb_run)
