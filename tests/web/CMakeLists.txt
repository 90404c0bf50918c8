# The web page in static/, tested two ways: its pure logic under node's own test runner, and the
# whole page in Debian's Chromium (playwright-core from npm) against the built grasp-server.
# The browser test exits 77 (a ctest skip, with its reason printed) when Chromium or
# playwright-core cannot be had; `make test` installs Chromium from tools/debian-packages-test.txt.
find_program(NODE_EXECUTABLE NAMES node nodejs)
# Debian's python, which has python3-onnx for the tiny test model (not a pyenv or venv one).
set(GRASP_WEB_PYTHON /usr/bin/python3)

if(NOT NODE_EXECUTABLE)
  add_test(NAME web_page COMMAND ${CMAKE_COMMAND} -E echo
           "SKIP: node is not installed (Debian package nodejs), so the web page is not tested")
  set_tests_properties(web_page PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP:")
  return()
endif()

add_test(NAME web_page_logic
         COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/unit/)
set_tests_properties(web_page_logic PROPERTIES TIMEOUT 60)

# README's screenshots are rewritten only on request (cmake -DGRASP_WRITE_DOCS=ON), so that
# `make test` leaves the work tree clean.
option(GRASP_WRITE_DOCS "web test: also write docs/screenshots/*.png" OFF)
set(GRASP_WEB_DOCS_ARGS)
if(GRASP_WRITE_DOCS)
  set(GRASP_WEB_DOCS_ARGS --docs ${PROJECT_SOURCE_DIR}/docs/screenshots)
endif()

add_test(NAME web_page_in_chromium
         COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run.mjs
                 --server $<TARGET_FILE:grasp-server>
                 --static ${PROJECT_SOURCE_DIR}/static
                 --python ${GRASP_WEB_PYTHON}
                 --make-model ${PROJECT_SOURCE_DIR}/tools/make_test_model.py
                 --artifacts ${CMAKE_BINARY_DIR}/web-artifacts
                 ${GRASP_WEB_DOCS_ARGS}
                 --default-model ${CMAKE_BINARY_DIR}/models/default
                 --shared ${PROJECT_SOURCE_DIR}/../shared
                 --make-video $<TARGET_FILE:make_test_video>)
# Chromium and the server share two cores: run alone, so other tests' timings stay honest.
set_tests_properties(web_page_in_chromium PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 330 RUN_SERIAL TRUE)
