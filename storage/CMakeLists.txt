# The repositories on SQL (sql.h), and its two back ends: an SQLite file, a PostgreSQL server.
add_library(grasp_storage STATIC
  migrations.cpp
  seed_affordances.cpp
  sqlite.cpp
  postgres.cpp
  affordance_read_cache.cpp
  affordance_rows.cpp
  sql_affordance_repository.cpp
  sql_annotation_repository.cpp
  store_connection.cpp
  sql_model_repositories.cpp
)
target_include_directories(grasp_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_storage PUBLIC grasp_core PRIVATE SQLite::SQLite3 PkgConfig::LIBPQ nlohmann_json::nlohmann_json)
