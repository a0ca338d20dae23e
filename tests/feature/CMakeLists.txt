calib_add_test(NAME feature_apex_test SOURCES apex_test.cc
               LIBS calib::feature calib::sim Threads::Threads)
