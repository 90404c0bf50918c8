#include "sql_annotation_repository.h"

#include <algorithm>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "affordance_rows.h"
#include "blob_codec.h"
#include "error.h"
#include "grasp_taxonomy.h"
#include "utc_time.h"

namespace grasp {
namespace {

using sql::Database;
using sql::Statement;
namespace rows = affordance_rows;

constexpr const char* kColumns =
    "id, object, grasp, subject, source, image_sha256, created_at, feature_model, features, "
    "classifier, image, purpose, task, mirrored_features";

// p(g|i) as a JSON object, {"tripod":0.75}: doubles round-trip exactly.
std::string encode_distribution(const GraspDistribution& distribution) {
  return nlohmann::json(distribution).dump();
}

// Throws internal, naming the annotation, for a column that is not a JSON object of numbers
// (a file written by hand, or an old row that migration 6 could not convert).
GraspDistribution decode_distribution(const std::string& text, std::int64_t id) {
  const auto corrupt = [&](const std::string& why) {
    return Error(ErrorCode::kInternal, "annotation " + std::to_string(id) +
                                           ": the stored classifier column is corrupt (" + why +
                                           ")");
  };
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, false);
  if (!parsed.is_object()) throw corrupt("not a JSON object");
  GraspDistribution out;
  for (const auto& [grasp, p] : parsed.items()) {
    if (!p.is_number()) throw corrupt("the probability of '" + grasp + "' is not a number");
    out[grasp] = p.get<double>();
  }
  return out;
}

Annotation read_row(const Statement& s) {
  Annotation a;
  a.id = s.column_int(0);
  a.object = s.column_text(1);
  a.grasp = s.column_text(2);
  a.subject = s.column_text(3);
  a.source = s.column_text(4);
  a.image_sha256 = s.column_text(5);
  a.created_at = s.column_text(6);
  a.feature_model = s.column_text(7);
  a.features = blob_codec::decode<float>(s.column_blob(8));
  a.classifier = decode_distribution(s.column_text(9), a.id);
  if (!s.column_is_null(10)) a.image = s.column_blob(10);
  // The column's CHECK admits only the three names.
  a.purpose = parse_annotation_purpose(s.column_text(11)).value_or(AnnotationPurpose::kAffordance);
  a.task = s.column_text(12);
  a.mirrored_features = blob_codec::decode<float>(s.column_blob(13));  // NULL: none
  return a;
}

// The WHERE clause for a filter, with its parameters in order from ?1.
struct Where {
  std::string sql;
  std::vector<std::string> parameters;
};

Where where_of(Database& db, const AnnotationFilter& filter) {
  Where where;
  std::vector<std::string> terms;
  const auto placeholder = [&](const std::string& value) {
    where.parameters.push_back(value);
    return "?" + std::to_string(where.parameters.size());
  };
  const auto in_list = [&](const char* column, const std::vector<std::string>& values,
                           bool negate) {
    std::string list;
    for (const auto& value : values) list += (list.empty() ? "" : ", ") + placeholder(value);
    terms.push_back(std::string(column) + (negate ? " NOT IN (" : " IN (") + list + ")");
  };
  if (filter.object) {
    // A known object's labels by its id (any of its names); else those linked to no object whose
    // name has the same name_key(), as the object would adopt them were it made (labels of an
    // object not created, training or evaluation ones, or of one deleted since).
    const std::string key = name_key(*filter.object);
    if (auto id = rows::owner_of(db, key)) {
      terms.push_back("object_id = " + placeholder(std::to_string(*id)));
    } else {
      std::vector<std::string> spellings = rows::unlinked_names(db, key);
      if (spellings.empty()) spellings.push_back(*filter.object);  // IN () is no SQL
      in_list("object", spellings, false);
      terms.back() = "(object_id IS NULL AND " + terms.back() + ")";
    }
  }
  if (!filter.subjects.empty()) in_list("subject", filter.subjects, false);
  if (!filter.exclude_subjects.empty()) in_list("subject", filter.exclude_subjects, true);
  if (!filter.sources.empty()) in_list("source", filter.sources, false);
  if (filter.feature_model)
    terms.push_back("feature_model = " + placeholder(*filter.feature_model));
  if (!filter.purposes.empty()) {
    std::vector<std::string> names;
    for (AnnotationPurpose purpose : filter.purposes) names.push_back(to_string(purpose));
    in_list("purpose", names, false);
  }
  for (std::size_t i = 0; i < terms.size(); ++i) {
    where.sql += (i == 0 ? " WHERE " : " AND ") + terms[i];
  }
  return where;
}

void bind_all(Statement& statement, const Where& where) {
  for (std::size_t i = 0; i < where.parameters.size(); ++i) {
    statement.bind(static_cast<int>(i + 1), where.parameters[i]);
  }
}

// The affordance's revision, bumped once the first time a write needs it: annotations that move
// no count leave the revision (and with it every ETag and Label Studio's model_version) alone.
class LazyRevision {
 public:
  explicit LazyRevision(Database& db) : db_(db) {}
  std::int64_t get() {
    if (!revision_) revision_ = rows::bump_revision(db_);
    return *revision_;
  }

 private:
  Database& db_;
  std::optional<std::int64_t> revision_;
};

// Inside a transaction: stores the annotation and, for a kAffordance one, adds 1 to its object's
// count of its grasp (creating the object); another is linked to the object if there is one.
Annotation insert(Database& db, const Annotation& annotation, LazyRevision& revision) {
  std::optional<std::int64_t> object_id;
  std::string object = annotation.object;
  std::string task = annotation.task;
  if (annotation.purpose == AnnotationPurpose::kAffordance) {
    ObjectChange change;
    change.name = annotation.object;
    change.match = WriteMatch::kNameOrAlias;  // a label for "cup" counts toward the mug
    change.add_counts[annotation.grasp] = 1.0;
    object = rows::apply_change(db, change, revision.get()).object.name;
    object_id = rows::owner_of(db, name_key(object));
    if (!task.empty()) {
      TaskChange counted;
      counted.object = object;
      counted.task = task;
      counted.match = WriteMatch::kSameSpelling;  // "Drink" counts toward "drink"
      counted.add_counts[annotation.grasp] = 1.0;
      task = rows::apply_task_change(db, counted, revision.get()).task.name;
    }
  } else if (auto owner = rows::key_owner(db, annotation.object)) {
    object_id = owner->id;
    object = owner->name;
  }
  Statement insert(db,
                   "INSERT INTO annotations (object_id, object, grasp, subject, source, "
                   "image_sha256, created_at, feature_model, features, classifier, image, "
                   "purpose, task, mirrored_features, counted, task_counted) "
                   "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16) "
                   "RETURNING id");
  if (object_id) {
    insert.bind(1, *object_id);
  } else {
    insert.bind_null(1);
  }
  insert.bind(2, object)
      .bind(3, annotation.grasp)
      .bind(4, annotation.subject)
      .bind(5, annotation.source)
      .bind(6, annotation.image_sha256)
      .bind(7, utc_now())
      .bind(8, annotation.feature_model)
      .bind_blob(9, blob_codec::encode(annotation.features))
      .bind(10, encode_distribution(annotation.classifier));
  if (annotation.image) {
    insert.bind_blob(11, *annotation.image);
  } else {
    insert.bind_null(11);
  }
  insert.bind(12, std::string(to_string(annotation.purpose)));
  insert.bind(13, task);
  if (annotation.mirrored_features.empty()) {
    insert.bind_null(14);
  } else {
    insert.bind_blob(14, blob_codec::encode(annotation.mirrored_features));
  }
  const bool counts = annotation.purpose == AnnotationPurpose::kAffordance;
  insert.bind(15, static_cast<std::int64_t>(counts));
  insert.bind(16, static_cast<std::int64_t>(counts && !task.empty()));
  insert.step();
  const std::int64_t id = insert.column_int(0);
  Statement read(db, std::string("SELECT ") + kColumns + " FROM annotations WHERE id = ?1");
  read.bind(1, id);
  read.step();
  return read_row(read);
}

// The SQL conditions of an annotation whose count is in its object's counts now (it added one,
// and neither a hand nor a rebuild has replaced them since, nor was the object deleted), and in its
// task's (likewise: the task's counts may be replaced apart from the object's).
constexpr const char* kCounted =
    "CASE WHEN object_id IS NOT NULL AND counted = 1 THEN 1 ELSE 0 END, "
    "CASE WHEN object_id IS NOT NULL AND task_counted = 1 THEN 1 ELSE 0 END";

// Inside a transaction: takes an annotation's count out of its object's counts and/or its task's,
// as they hold it. True when either held it.
bool take_out(Database& db, std::int64_t object_id, const std::string& grasp,
              const std::string& task, bool counted, bool task_counted, LazyRevision& revision) {
  if (counted) rows::add_count(db, object_id, grasp, -1.0);
  if (task_counted) rows::add_task_count(db, object_id, task, grasp, -1.0);
  if (!counted && !task_counted) return false;
  rows::touch(db, object_id, revision.get());
  return true;
}

// Inside a transaction: deletes the annotations with this source, their counts taken out. Returns
// the objects and tasks whose counts moved, for drop_emptied once the transaction's writes are done
// (a replacement may count toward them again).
using Emptied = std::set<std::pair<std::int64_t, std::string>>;
std::size_t erase_source(Database& db, const std::string& source, LazyRevision& revision,
                         Emptied& emptied) {
  struct Row {
    std::int64_t id;
    std::int64_t object_id;
    std::string grasp;
    bool counted;
    bool task_counted;
    std::string task;
  };
  std::vector<Row> found;
  {
    Statement read(db, std::string("SELECT id, object_id, grasp, ") + kCounted +
                           ", task FROM annotations WHERE source = ?1");
    read.bind(1, source);
    while (read.step()) {
      found.push_back({read.column_int(0), read.column_int(1), read.column_text(2),
                       read.column_int(3) != 0, read.column_int(4) != 0, read.column_text(5)});
    }
  }
  for (const Row& row : found) {
    if (take_out(db, row.object_id, row.grasp, row.task, row.counted, row.task_counted, revision)) {
      emptied.emplace(row.object_id, row.task);
    }
    Statement(db, "DELETE FROM annotations WHERE id = ?1").bind(1, row.id).run();
  }
  return found.size();
}

// An object or task whose counts came from labels alone goes with its last label, as it came
// with its first: left with no affordance, a recognition would ignore it and the CSV omit it.
void drop_emptied(Database& db, const Emptied& emptied) {
  std::set<std::int64_t> dropped;
  for (const auto& [object_id, task] : emptied) {
    if (dropped.count(object_id)) continue;
    if (rows::drop_if_empty(db, object_id, task)) dropped.insert(object_id);
  }
}

// Inside rebuild_counts' transaction, after the object's own counts: each task's counts become the
// histogram of the matching labels that carry it (its explicit distribution cleared, a task new to
// the object created), as the object's did. A task no matching label names loses its counts, which
// the labels no longer support, but keeps an explicit distribution; left with neither, it is gone.
void rebuild_task_counts(Database& db, const ObjectAffordance& object, const Where& where,
                         std::int64_t revision) {
  struct Rebuilt {
    std::string name;  // the first spelling the labels use
    GraspDistribution counts;
  };
  std::map<std::string, Rebuilt> by_key;
  Statement histogram(db, "SELECT task, grasp, COUNT(*) FROM annotations" + where.sql +
                              " AND task <> '' GROUP BY task, grasp ORDER BY task, grasp");
  bind_all(histogram, where);
  while (histogram.step()) {
    const std::string task = histogram.column_text(0);
    Rebuilt& rebuilt = by_key.try_emplace(name_key(task), Rebuilt{task, {}}).first->second;
    rebuilt.counts[histogram.column_text(1)] += static_cast<double>(histogram.column_int(2));
  }
  for (const TaskAffordance& held : object.tasks) {
    TaskChange change;
    change.object = object.name;
    change.task = held.name;
    change.create_if_missing = false;
    if (auto found = by_key.find(name_key(held.name)); found != by_key.end()) {
      change.counts = std::move(found->second.counts);
      change.distribution.emplace();
      by_key.erase(found);
    } else if (held.distribution) {
      change.counts.emplace();
    } else {
      rows::remove_task(db, object.name, held.name, {}, revision);
      continue;
    }
    rows::apply_task_change(db, change, revision);
  }
  for (auto& [key, rebuilt] : by_key) {
    TaskChange change;
    change.object = object.name;
    change.task = rebuilt.name;
    change.counts = std::move(rebuilt.counts);
    rows::apply_task_change(db, change, revision);
  }
}

}  // namespace

Annotation SqlAnnotationRepository::add(const Annotation& annotation) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    LazyRevision revision(db);
    Annotation stored = insert(db, annotation, revision);
    transaction.commit();
    return stored;
  });
}

std::vector<Annotation> SqlAnnotationRepository::replace_sources(
    const std::vector<Annotation>& annotations, const std::vector<std::string>& removed) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    LazyRevision revision(db);
    Emptied emptied;
    std::vector<Annotation> stored;
    stored.reserve(annotations.size());
    for (const Annotation& annotation : annotations) {
      erase_source(db, annotation.source, revision, emptied);
      stored.push_back(insert(db, annotation, revision));
    }
    for (const std::string& source : removed) erase_source(db, source, revision, emptied);
    drop_emptied(db, emptied);
    transaction.commit();
    return stored;
  });
}

std::size_t SqlAnnotationRepository::remove_source(const std::string& source) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    // A revision only when something goes, so a repeated delete changes nothing.
    LazyRevision revision(db);
    Emptied emptied;
    const std::size_t removed = erase_source(db, source, revision, emptied);
    if (removed == 0) return removed;
    drop_emptied(db, emptied);
    transaction.commit();
    return removed;
  });
}

std::optional<Annotation> SqlAnnotationRepository::get(std::int64_t id) const {
  return connection_->with([&](Database& db) -> std::optional<Annotation> {
    Statement read(db, std::string("SELECT ") + kColumns + " FROM annotations WHERE id = ?1");
    read.bind(1, id);
    if (!read.step()) return std::nullopt;
    return read_row(read);
  });
}

std::vector<Annotation> SqlAnnotationRepository::list(const AnnotationFilter& filter) const {
  return connection_->with([&](Database& db) {
    const Where where = where_of(db, filter);
    std::string sql =
        std::string("SELECT ") + kColumns + " FROM annotations" + where.sql + " ORDER BY id DESC";
    const int limit_index = static_cast<int>(where.parameters.size()) + 1;
    if (filter.limit > 0) {
      sql +=
          " LIMIT ?" + std::to_string(limit_index) + " OFFSET ?" + std::to_string(limit_index + 1);
    }
    Statement read(db, sql);
    bind_all(read, where);
    if (filter.limit > 0) {
      read.bind(limit_index, static_cast<std::int64_t>(filter.limit));
      read.bind(limit_index + 1, static_cast<std::int64_t>(filter.offset));
    }
    std::vector<Annotation> out;
    while (read.step()) out.push_back(read_row(read));
    return out;
  });
}

std::size_t SqlAnnotationRepository::count(const AnnotationFilter& filter) const {
  return connection_->with([&](Database& db) {
    const Where where = where_of(db, filter);
    Statement read(db, "SELECT COUNT(*) FROM annotations" + where.sql);
    bind_all(read, where);
    read.step();
    return static_cast<std::size_t>(read.column_int(0));
  });
}

bool SqlAnnotationRepository::remove(std::int64_t id) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    Statement read(db, std::string("SELECT object_id, grasp, ") + kCounted +
                           ", task FROM annotations WHERE id = ?1");
    read.bind(1, id);
    if (!read.step()) return false;
    const std::int64_t object_id = read.column_int(0);
    const std::string task = read.column_text(4);
    LazyRevision revision(db);
    const bool counted = take_out(db, object_id, read.column_text(1), task, read.column_int(2) != 0,
                                  read.column_int(3) != 0, revision);
    Statement(db, "DELETE FROM annotations WHERE id = ?1").bind(1, id).run();
    if (counted) rows::drop_if_empty(db, object_id, task);
    transaction.commit();
    return true;
  });
}

ObjectAffordance SqlAnnotationRepository::rebuild_counts(const std::string& object,
                                                         const AnnotationFilter& filter,
                                                         const Precondition& precondition) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    auto id = rows::written_object(db, object, WriteMatch::kExactName);
    if (!id) throw Error(ErrorCode::kNotFound, "no object or alias named '" + object + "'");
    // Before anything the filter says (RFC 9110 13.2.1): a stale ETag is 412 even when no label
    // would match.
    rows::check_precondition(db, precondition, id, object);
    AnnotationFilter scoped = filter;
    scoped.object = object;
    // Only affordance labels are observations: a filter for other purposes matches none.
    const bool asks_affordance = filter.purposes.empty() ||
                                 std::find(filter.purposes.begin(), filter.purposes.end(),
                                           AnnotationPurpose::kAffordance) != filter.purposes.end();
    if (!asks_affordance) {
      throw Error(ErrorCode::kConflict,
                  "no annotations match: only labels with purpose \"affordance\" count toward "
                  "an object; the object is left as it was");
    }
    scoped.purposes = {AnnotationPurpose::kAffordance};
    const Where where = where_of(db, scoped);
    Statement histogram(db,
                        "SELECT grasp, COUNT(*) FROM annotations" + where.sql + " GROUP BY grasp");
    bind_all(histogram, where);
    ObjectChange change;
    change.name = object;
    change.counts.emplace();
    while (histogram.step()) {
      (*change.counts)[histogram.column_text(0)] = static_cast<double>(histogram.column_int(1));
    }
    // Nothing to rebuild from (a filter that matches no label, often a typo): emptying the counts
    // and dropping the distribution would leave an object with no affordance at all.
    if (change.counts->empty()) {
      throw Error(ErrorCode::kConflict, "no annotations match; the object is left as it was");
    }
    // The rebuilt counts are the affordance now, so an explicit distribution no longer applies.
    change.distribution.emplace();
    change.create_if_missing = false;
    change.precondition = precondition;
    const std::int64_t revision = rows::bump_revision(db);
    const WriteResult written = rows::apply_change(db, change, revision);
    // The matching labels are the counts now (apply_change uncounted every label of the object).
    Statement counted(db, "UPDATE annotations SET counted = 1" + where.sql);
    bind_all(counted, where);
    counted.run();
    rebuild_task_counts(db, written.object, where, revision);
    // And their tasks' counts (apply_task_change uncounted the labels of each task it replaced).
    Statement task_counted(
        db, "UPDATE annotations SET task_counted = 1" + where.sql + " AND task <> ''");
    bind_all(task_counted, where);
    task_counted.run();
    transaction.commit();
    return rows::load(db, *id);
  });
}

}  // namespace grasp
