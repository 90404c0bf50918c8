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

# The driver against the built binary and the default model, on 12 shared photos; skips without
# the models (make models) or ../shared.
add_test(NAME eval.driver
  COMMAND /usr/bin/python3 -m unittest -v test_run_eval
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(eval.driver PROPERTIES
  TIMEOUT 600
  SKIP_REGULAR_EXPRESSION "skipped: needs"
  ENVIRONMENT "GRASP_SERVER=$<TARGET_FILE:grasp-server>;GRASP_EVAL_MODELS=${GRASP_MODELS_DIR}/default;GRASP_SHARED_DIR=${GRASP_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1")
