# `make eval`'s pieces (bench/eval): the split, the metrics and the inputs, pure and always run.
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
