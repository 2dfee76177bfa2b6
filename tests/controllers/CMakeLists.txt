lb_add_test(controllers_test
            SOURCES pid_test.cc pid_velocity_test.cc tdc_test.cc open_loop_test.cc loops_test.cc
                    registry_test.cc skyhook_test.cc task_pd_test.cc virtual_wall_test.cc
            LIBS lb_controllers)
