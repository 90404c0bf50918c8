#include "sql_model_repositories.h"

#include <sstream>
#include <utility>
#include <vector>

#include "blob_codec.h"

namespace grasp {
namespace {

using sql::Database;
using sql::Statement;

std::string join(const std::vector<std::string>& labels) {
  std::string out;
  for (const auto& label : labels) out += (out.empty() ? "" : ",") + label;
  return out;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(item);
  return out;
}

}  // namespace

int SqlLearnedHeadRepository::save(const LearnedHead& head) {
  return connection_->with([&](Database& db) {
    Statement insert(
        db,
        "INSERT INTO learned_heads (base_model, created_at, labels, prior, mean, "
        "scale, weights, examples, l2, cv_accuracy, held_out_accuracy, "
        "baseline_accuracy) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12) "
        "RETURNING version");
    insert.bind(1, head.base_model)
        .bind(2, head.created_at)
        .bind(3, join(head.labels))
        .bind_blob(4, blob_codec::encode(head.prior))
        .bind_blob(5, blob_codec::encode(head.model.mean))
        .bind_blob(6, blob_codec::encode(head.model.scale))
        .bind_blob(7, blob_codec::encode(head.model.weights))
        .bind(8, static_cast<std::int64_t>(head.examples))
        .bind(9, head.l2)
        .bind(10, head.cv_accuracy)
        .bind(11, head.held_out_accuracy)
        .bind(12, head.baseline_accuracy)
        .step();
    return static_cast<int>(insert.column_int(0));
  });
}

std::optional<LearnedHead> SqlLearnedHeadRepository::latest(const std::string& base_model,
                                                            std::size_t dimensions) const {
  return connection_->with([&](Database& db) -> std::optional<LearnedHead> {
    Statement read(db,
                   "SELECT version, created_at, labels, prior, mean, scale, weights, examples, "
                   "l2, cv_accuracy, held_out_accuracy, baseline_accuracy FROM learned_heads "
                   "WHERE base_model = ?1 AND retired = 0 ORDER BY version DESC");
    read.bind(1, base_model);
    while (read.step()) {
      // A head's dimensions are its mean's.
      std::vector<double> mean = blob_codec::decode<double>(read.column_blob(4));
      if (dimensions != 0 && mean.size() != dimensions) continue;
      LearnedHead head;
      head.version = static_cast<int>(read.column_int(0));
      head.base_model = base_model;
      head.created_at = read.column_text(1);
      head.labels = split(read.column_text(2));
      head.prior = blob_codec::decode<double>(read.column_blob(3));
      head.model.mean = std::move(mean);
      head.model.scale = blob_codec::decode<double>(read.column_blob(5));
      head.model.weights = blob_codec::decode<double>(read.column_blob(6));
      head.model.classes = head.labels.size();
      head.model.dimensions = head.model.mean.size();
      head.examples = static_cast<std::size_t>(read.column_int(7));
      head.l2 = read.column_double(8);
      head.cv_accuracy = read.column_double(9);
      head.held_out_accuracy = read.column_double(10);
      head.baseline_accuracy = read.column_double(11);
      return head;
    }
    return std::nullopt;
  });
}

bool SqlLearnedHeadRepository::retire(int version) {
  return connection_->with([&](Database& db) {
    Statement update(db,
                     "UPDATE learned_heads SET retired = 1 WHERE version = ?1 AND retired = 0 "
                     "RETURNING version");
    update.bind(1, static_cast<std::int64_t>(version));
    bool any = false;
    while (update.step()) any = true;
    return any;
  });
}

std::optional<GraspDistribution> SqlPriorRepository::find(const std::string& model) const {
  return connection_->with([&](Database& db) -> std::optional<GraspDistribution> {
    Statement read(db, "SELECT grasp, probability FROM model_priors WHERE model = ?1");
    read.bind(1, model);
    GraspDistribution prior;
    while (read.step()) prior[read.column_text(0)] = read.column_double(1);
    if (prior.empty()) return std::nullopt;
    return prior;
  });
}

std::map<std::string, GraspDistribution> SqlPriorRepository::all() const {
  return connection_->with([](Database& db) {
    std::map<std::string, GraspDistribution> out;
    Statement read(db, "SELECT model, grasp, probability FROM model_priors");
    while (read.step()) out[read.column_text(0)][read.column_text(1)] = read.column_double(2);
    return out;
  });
}

void SqlPriorRepository::put(const std::string& model, const GraspDistribution& prior) {
  connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    Statement(db, "DELETE FROM model_priors WHERE model = ?1").bind(1, model).run();
    Statement insert(db,
                     "INSERT INTO model_priors (model, grasp, probability) VALUES (?1, ?2, ?3)");
    for (const auto& [grasp, p] : prior) {
      insert.bind(1, model).bind(2, grasp).bind(3, p).run();
      insert.reset();
    }
    transaction.commit();
  });
}

bool SqlPriorRepository::remove(const std::string& model) {
  return connection_->with([&](Database& db) {
    Statement removed(db, "DELETE FROM model_priors WHERE model = ?1 RETURNING model");
    removed.bind(1, model);
    bool any = false;
    while (removed.step()) any = true;
    return any;
  });
}

namespace {
constexpr std::int64_t kTrainingLock = 0x747261696e;  // "train" in ASCII
}  // namespace

bool SqlTrainingLock::try_acquire() {
  return connection_->with([](sql::Database& db) { return db.try_lock_session(kTrainingLock); });
}

void SqlTrainingLock::release() noexcept {
  try {
    connection_->with([](sql::Database& db) { db.unlock_session(kTrainingLock); });
  } catch (...) {
    // Only the mutex can throw here; the lock goes with the session anyway.
  }
}

std::int64_t others_changes_of(StoreConnection& connection, std::string_view table) {
  return connection.with([table](sql::Database& db) { return db.others_changes_of(table); });
}

}  // namespace grasp
