add_library(grasp_config STATIC config.cpp labelled_folder.cpp)
target_include_directories(grasp_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_config PUBLIC grasp_core)

# The one wiring of every concrete type, which main.cpp and the in-process API tests both run.
add_library(grasp_app STATIC application.cpp)
target_include_directories(grasp_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_app PUBLIC grasp_config grasp_api grasp_models grasp_storage
                                       grasp_lexicon)

# The composition root, built where a user expects it: build/grasp-server.
add_executable(grasp-server main.cpp)
target_link_libraries(grasp-server PRIVATE grasp_app)
set_target_properties(grasp-server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(grasp-server PRIVATE GRASP_SERVER_VERSION="${PROJECT_VERSION}")
