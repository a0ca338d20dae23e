calib_add_test(NAME sim_scanner_test SOURCES scanner_test.cc LIBS calib::sim Threads::Threads)
