# The project documents itself: no README, comment, scenario or generated-report string points
# at files outside the clone or at the source papers by file name (self_contained_test.cc).
lb_add_test(docs_test SOURCES self_contained_test.cc)
