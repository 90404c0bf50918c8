# Hostile clients and the shipped reverse proxy against the built binary; the in-process security
# tests are api/api_security_test.cpp, api/access_control_test.cpp and api/static_files_test.cpp.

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
grasp_binary_test(e2e.reverse_proxy reverse_proxy_test.sh 120
                  ${PROJECT_SOURCE_DIR}/deploy/nginx/grasp-server.conf)
