# The install and the set-up, through the programs a user runs (install_test.sh): `cmake
# --install` into a prefix that is then moved, the installed binary run from there (version,
# list, demo, a missing data folder), the version header outside a git checkout, and
# bench/quickstart's system check and re-configure (no root needed: no package is installed).
# Label `install`; in the default suite (about a minute: two configures of the project).
set(lb_install_cases
    relocated_install version_outside_git quickstart_refuses_unsupported_system
    quickstart_reconfigures_foreign_cache quickstart_reconfigures_failed_configure)
foreach(case ${lb_install_cases})
  add_test(NAME install:${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${case} ${LB_ROOT}
                   ${CMAKE_BINARY_DIR} ${PROJECT_VERSION}
                   ${CMAKE_BINARY_DIR}/tests_tmp/install/${case})
  set_tests_properties(install:${case} PROPERTIES LABELS install TIMEOUT 600)
endforeach()
