# The 1-DOF haptic handle and the passivity of the sampled virtual wall (models/haptic_1dof).
lb_add_test(haptic_1dof_test SOURCES haptic_1dof_test.cc LIBS lb_run)
