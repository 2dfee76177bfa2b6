# GSL's Daubechies wavelets are the reference the mrpid filter tables are checked against;
# only this test links it.
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)

lb_add_test(controllers_test
            SOURCES pid_test.cc pid_velocity_test.cc tdc_test.cc open_loop_test.cc loops_test.cc
                    registry_test.cc skyhook_test.cc task_pd_test.cc virtual_wall_test.cc
                    mrpid_test.cc wavenet_pid_test.cc discrete_tf_test.cc
                    $<TARGET_OBJECTS:lb_test_alloc_counter>
            LIBS lb_controllers PkgConfig::GSL)
