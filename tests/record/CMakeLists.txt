# record: the CSV sink and reader (shortest round-trip numbers, non-finite values, the earlier
# %.17g form, malformed input).
lb_add_test(recorder_test SOURCES recorder_test.cc LIBS lb_run)
