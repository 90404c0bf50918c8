# The protocols other tools speak, against the built binary: README's curl examples, the OpenAPI
# document, and our Python client. Their in-process tests are api/api_oip_test.cpp and the like.

# The Python client (clients/python, standard library only) against the built binary.
add_test(NAME clients.python_client
  COMMAND /usr/bin/python3 -m unittest -v test_grasp_client
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/clients)
set_tests_properties(clients.python_client PROPERTIES
  TIMEOUT 120
  SKIP_REGULAR_EXPRESSION "skipped .needs GRASP_SERVER"
  ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_TEST_MODEL=${GRASP_TEST_MODELS}/colour;PYTHONDONTWRITEBYTECODE=1")

# README's curl examples for these protocols, against the built binary.
grasp_binary_test(e2e.protocols_curl protocols_curl_test.sh 120)

# /openapi.json of the built binary, validated by an independent OpenAPI validator from npm.
find_program(GRASP_NODE NAMES node nodejs)
if(GRASP_NODE)
  add_test(NAME e2e.openapi_document_valid
    COMMAND ${GRASP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/openapi_document/validate.mjs
            --server $<TARGET_FILE:grasp-server> --model ${GRASP_TEST_MODELS}/colour)
  set_tests_properties(e2e.openapi_document_valid PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77)
endif()
