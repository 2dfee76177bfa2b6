# Encoder kinematics (models/sensors.h EncoderKinematicsSpec) and the allocation-free kinematics
# it uses (models/kinematics.h *Into): readings against finite differences and closed forms, on
# a tree and through a parallelogram closure; validation; no allocation in Measure and Truth.
lb_add_test(encoder_kinematics_test SOURCES encoder_kinematics_test.cc LIBS lb_models)
lb_add_test(encoder_kinematics_alloc_test SOURCES encoder_kinematics_alloc_test.cc
            $<TARGET_OBJECTS:lb_test_alloc_counter> LIBS lb_models)
