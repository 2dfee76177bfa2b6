# `loopbench report` tested as a person looks at it: a small metrics study with videos is
# reported and the page is opened in headless Chromium (bench/quickstart installs it; the test
# fails without it): the DOM's table rows, plots and videos, no console error, and a screenshot
# that is not blank (decoded with libpng). Also the step and sweep layouts, a run folder, a
# parity folder and the exit-2 errors. Label `browser` (`ctest -L browser`); it is part of the
# default suite (which leaves out `long` only).
add_executable(report_html_test report_html_test.cc $<TARGET_OBJECTS:lb_catch_main>)
target_link_libraries(report_html_test PRIVATE Catch2::Catch2 PkgConfig::LIBPNG)
target_include_directories(report_html_test PRIVATE ${LB_ROOT})
target_compile_definitions(report_html_test PRIVATE LB_SOURCE_DIR="${LB_ROOT}"
                                                    LB_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(report_html_test loopbench)
catch_discover_tests(report_html_test WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                     EXTRA_ARGS -w NoTests
                     PROPERTIES TIMEOUT 600 LABELS browser)
