# `make eval`'s pieces (bench/eval): the split, the metrics, the inputs, the recalibration and the
# hand sheets' layout, pure and always run; then the driver and the hand sheets end to end.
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

# Tests against the built binary and the default model on some of the shared photos; they skip,
# saying why, without the models (make models) or ../shared.
function(eval_binary_test name module timeout)
  add_test(NAME eval.${name}
    COMMAND /usr/bin/python3 -m unittest -v ${module}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(eval.${name} PROPERTIES
    TIMEOUT ${timeout}
    SKIP_REGULAR_EXPRESSION "skipped: needs"
    ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_EVAL_MODELS=${GRASP_MODELS_DIR}/default;GRASP_SHARED_DIR=${GRASP_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1")
endfunction()

eval_binary_test(driver test_run_eval 600)  # the driver end to end, on 12 photos
eval_binary_test(hand_sheets test_hand_sheets.OnEightPhotos 300)  # the hand sheets, on 8
