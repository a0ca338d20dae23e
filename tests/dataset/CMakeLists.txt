calib_add_test(NAME dataset_test SOURCES dataset_test.cc LIBS calib::dataset)
