# The protocols other tools speak: OpenAPI, the Open Inference Protocol v2, and our Python client.
grasp_test(protocol_tests
  SOURCES
    label_config_test.cpp
    label_studio_fetcher_test.cpp
    label_studio_service_test.cpp
    label_studio_test.cpp
    oip_api_test.cpp
    oip_codec_test.cpp
    openapi_conformance_test.cpp
    openapi_test.cpp
  LIBS grasp_app)
target_include_directories(protocol_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
# Label Studio's requests as its clients send them (fixtures/README.md).
target_compile_definitions(protocol_tests PRIVATE
  GRASP_PROTOCOL_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")

grasp_test(protocol_config_tests
  SOURCES label_studio_config_test.cpp
  LIBS grasp_config)

# The Python client (clients/python, standard library only) against the built binary.
add_test(NAME clients.python_client
  COMMAND /usr/bin/python3 -m unittest -v test_grasp_client
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/clients)
set_tests_properties(clients.python_client PROPERTIES
  TIMEOUT 120
  SKIP_REGULAR_EXPRESSION "skipped .needs GRASP_SERVER"
  ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_TEST_MODEL=${GRASP_TEST_MODELS}/colour;PYTHONDONTWRITEBYTECODE=1")

# README's curl examples for these protocols, against the built binary.
add_test(NAME e2e.protocols_curl
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/protocols_curl_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.protocols_curl PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)

# /openapi.json of the built binary, validated by an independent OpenAPI validator from npm.
find_program(GRASP_NODE NAMES node nodejs)
if(GRASP_NODE)
  add_test(NAME e2e.openapi_document_valid
    COMMAND ${GRASP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/openapi_document/validate.mjs
            --server $<TARGET_FILE:grasp-server> --model ${GRASP_TEST_MODELS}/colour)
  set_tests_properties(e2e.openapi_document_valid PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77)
endif()
