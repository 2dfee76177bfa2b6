# `loopbench tune pid` on LTI plants with closed-form K_u, T_u; both tuners on the two-mass
# stage (a discrete-time linear analysis, the saturated limit cycle, the NCTF design end to end
# and its bad-input messages); the relay controller and caller-built controllers in the
# runner; the tuner table.
lb_add_test(tune_test SOURCES tune_test.cc tune_two_mass_test.cc relay_test.cc tuners_test.cc
            LIBS lb_run lb_tune)
# The FOPTD rules (Li et al. 2012, ch. 9 Table 1): the method of moments, the step-response
# identification, each rule's formula, the GPM margins, TunePid and the tuner table; and
# `loopbench tune pid --rule imc` on tests/tune/foptd_lti.toml with its bad input (exit 2).
lb_add_test(foptd_test SOURCES foptd_test.cc foptd_models_test.cc LIBS lb_run lb_tune)
lb_add_test(foptd_cli_test SOURCES foptd_cli_test.cc ${LB_ROOT}/tests/cli/cli_test_util.cc
            LIBS lb_run)
add_dependencies(foptd_cli_test loopbench)
