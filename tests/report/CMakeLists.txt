lb_add_test(report_test SOURCES metrics_test.cc oscillation_test.cc tube_test.cc iso2631_test.cc
            ride_metrics_test.cc LIBS lb_report)
# Evaluating model-declared metrics on a run (needs the runner).
lb_add_test(model_metrics_eval_test SOURCES model_metrics_eval_test.cc LIBS lb_run)
# rms_error and final_error of Evaluate on synthetic records (closed forms).
lb_add_test(tracking_metrics_test SOURCES tracking_metrics_test.cc LIBS lb_run)
