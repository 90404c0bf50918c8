# `make eval`'s pieces (bench/eval): the split, the metrics and the inputs, pure and always run;
# and the driver end to end.
function(eval_python_test name module)
  add_test(NAME eval.${name}
    COMMAND /usr/bin/python3 -m unittest -v ${module}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(eval.${name} PROPERTIES
    TIMEOUT 60
    ENVIRONMENT "GRASP_SHARED_DIR=${GRASP_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1")
endfunction()

eval_python_test(split test_grasp_split)
eval_python_test(metrics test_grasp_metrics)
eval_python_test(inputs test_eval_inputs)
eval_python_test(recalibration test_recalibration)
eval_python_test(hand_sheets_layout test_hand_sheets.Layout)

# The driver against the built binary and the default model, on 12 shared photos; skips without
# the models (make models) or ../shared.
add_test(NAME eval.driver
  COMMAND /usr/bin/python3 -m unittest -v test_run_eval
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(eval.driver PROPERTIES
  TIMEOUT 600
  SKIP_REGULAR_EXPRESSION "skipped: needs"
  ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_EVAL_MODELS=${GRASP_MODELS_DIR}/default;GRASP_SHARED_DIR=${GRASP_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1")

# The hand sheets against the built binary on 8 shared photos; skips as the driver does.
add_test(NAME eval.hand_sheets
  COMMAND /usr/bin/python3 -m unittest -v test_hand_sheets.OnEightPhotos
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(eval.hand_sheets PROPERTIES
  TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "skipped: needs"
  ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_EVAL_MODELS=${GRASP_MODELS_DIR}/default;GRASP_SHARED_DIR=${GRASP_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1")
