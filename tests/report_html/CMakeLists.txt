# `loopbench report` tested as a person looks at it: a small metrics study with videos is
# reported and the page is opened in headless Chromium (bench/quickstart installs it; the test
# fails without it): the DOM's table rows, plots and videos, no console error, and a screenshot
# that is not blank (decoded with libpng). Also the step and sweep layouts, a run folder, a
# parity folder and the exit-2 errors.
lb_add_test(report_html_test SOURCES report_html_test.cc LIBS PkgConfig::LIBPNG)
add_dependencies(report_html_test loopbench)
