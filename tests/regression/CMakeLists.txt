# Golden trajectories (README "Regression"): `loopbench bless` and `loopbench check` on a case
# folder's own references (the CLI test support of tests/cli runs the built binary).
lb_add_test(regression_test
            SOURCES regression_test.cc ${LB_ROOT}/tests/cli/cli_test_util.cc
            LIBS lb_golden)
add_dependencies(regression_test loopbench)

# `loopbench check --against FILE.csv --map CHANNEL=COLUMN` (README "External references").
lb_add_test(external_reference_test
            SOURCES external_reference_test.cc ${LB_ROOT}/tests/cli/cli_test_util.cc
            LIBS lb_golden)
add_dependencies(external_reference_test loopbench)

# The shipped references (bench/references/<scenario>/<engine>.{csv,json}): one CTest test per
# scenario that has them, `loopbench check` on every stored engine, labelled `regression`
# (README "Regression": which scenarios have references, and the tolerance policy).
file(GLOB lb_reference_dirs LIST_DIRECTORIES true ${LB_ROOT}/bench/references/*)
foreach(dir ${lb_reference_dirs})
  get_filename_component(scenario ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${LB_ROOT}/bench/scenarios/${scenario}.toml)
    add_test(NAME regression_${scenario}
             COMMAND loopbench check ${LB_ROOT}/bench/scenarios/${scenario}.toml
                     --references ${LB_ROOT}/bench/references
                     --out ${CMAKE_BINARY_DIR}/tests_tmp/regression_check)
    set_tests_properties(regression_${scenario} PROPERTIES LABELS regression TIMEOUT 120)
  endif()
endforeach()
