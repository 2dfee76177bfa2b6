# Golden trajectories (README "Regression"): `loopbench bless` and `loopbench check` on a case
# folder's own references (the CLI test support of tests/cli runs the built binary).
lb_add_test(regression_test
            SOURCES regression_test.cc ${LB_ROOT}/tests/cli/cli_test_util.cc
            LIBS lb_golden)
add_dependencies(regression_test loopbench)
