#pragma once

#include <string>
#include <vector>

namespace grasp {

// Schema migrations, applied in order: entry i moves PRAGMA user_version from i to i + 1.
// Append only; never edit a migration that has shipped.
const std::vector<std::string>& schema_migrations();

// The same schema on PostgreSQL, whose history starts at the current one: entry i moves the
// schema_version table's row from i to i + 1. Every table notifies postgres::Database::kChannel
// when a statement changes it, so replicas drop what they cached.
const std::vector<std::string>& postgres_migrations();

}  // namespace grasp
