# Tests of server/auth (gRPC-free): token file, hashing, policy table, Authorizer.
calib_add_test(NAME server_auth_test
  SOURCES authorizer_test.cc exposure_test.cc policy_test.cc token_file_test.cc
  LIBS calib_server_auth calib::proto)

# TLS files against a throwaway CA (openssl at test time; helper from tests/client).
if(TARGET calib_test_process)
  calib_add_test(NAME server_tls_files_test SOURCES tls_files_test.cc
    LIBS calib_server_auth calib_test_process)
endif()
