# Scenario loading: `--set` overrides (TOML values, bare words, errors that name the argument).
lb_add_test(scenario_test SOURCES overrides_test.cc LIBS lb_run)
