# `python` controllers (controllers/python): the example PI against the built-in pid, and every
# failure mode through the built `loopbench` (exit code, message, traceback, divergence).
lb_add_test(python_controller_test
            SOURCES python_controller_test.cc ${LB_ROOT}/tests/cli/cli_test_util.cc
                    $<TARGET_OBJECTS:lb_test_alloc_counter>
            LIBS lb_run)
add_dependencies(python_controller_test loopbench)
