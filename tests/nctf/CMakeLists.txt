lb_add_test(nctf_test SOURCES nctf_controller_test.cc nctf_design_test.cc
            LIBS lb_controllers lb_nctf_design)
