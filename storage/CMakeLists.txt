# The SQLite adapter behind AffordanceRepository.
add_library(grasp_storage STATIC
  migrations.cpp
  seed_affordances.cpp
  sqlite.cpp
  affordance_read_cache.cpp
  affordance_rows.cpp
  sqlite_affordance_repository.cpp
  sqlite_annotation_repository.cpp
  sqlite_connection.cpp
  sqlite_model_repositories.cpp
)
target_include_directories(grasp_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_storage PUBLIC grasp_core PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
