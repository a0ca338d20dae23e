# Tests of server/auth (gRPC-free): token file, hashing, policy table, Authorizer.
calib_add_test(NAME server_auth_test
  SOURCES authorizer_test.cc policy_test.cc token_file_test.cc
  LIBS calib_server_auth calib::proto)
