# Scenario loading: `--set` overrides (TOML values, bare words, errors that name the argument)
# and the effective scenario a run folder holds (it re-runs, table files included).
lb_add_test(scenario_test SOURCES overrides_test.cc effective_test.cc LIBS lb_run)
add_dependencies(scenario_test loopbench)
