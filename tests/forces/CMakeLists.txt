# The velocity-source user (PointCoupling), the simulated hand (HandModel) and the current
# amplifier (CurrentAmplifier) of the shared model code, against hand computations and the
# linear ODEs they realise; on the engines through the multibody model's truth channels.
lb_add_test(point_forces_test SOURCES point_forces_test.cc
            $<TARGET_OBJECTS:lb_test_alloc_counter> LIBS lb_models)
