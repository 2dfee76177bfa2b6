# Engine-level checks of the Bullet and ODE plants against kinematics and closed-form dynamics.
lb_add_test(engines_test SOURCES engines_test.cc LIBS lb_bullet lb_ode)
# Closed kinematic chains on both engines: closed forms, energy, agreement, allocation.
lb_add_test(closed_chain_test SOURCES closed_chain_test.cc $<TARGET_OBJECTS:lb_test_alloc_counter>
            LIBS lb_bullet lb_ode)
# Joint armature on both engines (folded into the body inertia): one step, a yaw-pitch chain
# against M + diag(J), energy, and the refusals.
lb_add_test(armature_test SOURCES armature_test.cc LIBS lb_bullet lb_ode)
# The SCARA in a vertical plane: G(q) closed form against the spec, held by G(q) on every
# realisation, the acceleration from rest, the horizontal default unchanged; the planar-robot
# scenarios (the MRPID's gravity sag k_H e = G(q), the potentiometer noise bound).
lb_add_test(scara_vertical_test SOURCES scara_vertical_test.cc LIBS lb_run)
