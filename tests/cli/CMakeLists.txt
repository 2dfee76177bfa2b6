# The command-line contract, by command: runs the built `loopbench` binary (exit codes,
# configuration and usage errors, run folders, checks and divergence, demo, parity, determinism,
# describe and list, rendering, sweep, tune and study inputs, the exit-code rule, output folders
# that hold one run only).
lb_add_test(cli_test
            SOURCES cli_test_util.cc config_errors_test.cc config_values_test.cc usage_test.cc
                    run_test.cc parity_determinism_test.cc describe_list_test.cc
                    render_test.cc sweep_test.cc tune_study_test.cc
                    exit_codes_test.cc output_folders_test.cc wavelet_config_test.cc
            LIBS lb_run)
add_dependencies(cli_test loopbench)
