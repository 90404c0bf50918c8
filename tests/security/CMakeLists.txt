# Hostile input and access control: static files, keys, CORS, body limits, SQL with hostile names.
grasp_test(security_tests
  SOURCES
    access_control_test.cpp
    api_security_test.cpp
    static_files_test.cpp
  LIBS grasp_app ZLIB::ZLIB)
# The shared helpers (grasp_test adds only this folder's support/).
target_include_directories(security_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# Hostile and clumsy clients against the built binary, over raw sockets on 127.0.0.1: framing,
# smuggling, floods, pipelining, slow and idle clients, the drain. Each loop is bounded.
add_test(NAME e2e.hostile_clients
  COMMAND /usr/bin/python3 -m unittest -v hostile_clients_test
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(e2e.hostile_clients PROPERTIES
  TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "skipped: needs GRASP_SERVER"
  ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_TEST_MODEL=${GRASP_TEST_MODELS}/colour;PYTHONDONTWRITEBYTECODE=1")

# deploy/nginx/grasp-server.conf in front of the built binary; skips without nginx.
add_test(NAME e2e.reverse_proxy
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reverse_proxy_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour ${PROJECT_SOURCE_DIR}/deploy/nginx/grasp-server.conf)
set_tests_properties(e2e.reverse_proxy PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
