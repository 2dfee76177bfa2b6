lb_add_test(studies_test SOURCES bhat_test.cc LIBS lb_run)
lb_add_test(dc_motor_test SOURCES dc_motor_test.cc LIBS lb_run)
lb_add_test(scara_controllers_test SOURCES scara_controllers_test.cc LIBS lb_study)
