#include "migrations.h"

namespace grasp {

const std::vector<std::string>& schema_migrations() {
  static const std::vector<std::string> kMigrations = {
      // 1: objects, their aliases, observation counts and explicit distributions.
      R"sql(
        CREATE TABLE meta (
          key TEXT PRIMARY KEY,
          value INTEGER NOT NULL
        );
        INSERT INTO meta (key, value) VALUES ('revision', 0);
        CREATE TABLE objects (
          id INTEGER PRIMARY KEY,
          key TEXT NOT NULL UNIQUE,
          name TEXT NOT NULL,
          revision INTEGER NOT NULL
        );
        CREATE TABLE aliases (
          key TEXT PRIMARY KEY,
          alias TEXT NOT NULL,
          object_id INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE
        );
        CREATE INDEX aliases_by_object ON aliases (object_id);
        CREATE TABLE counts (
          object_id INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
          grasp TEXT NOT NULL,
          count REAL NOT NULL CHECK (count > 0),
          PRIMARY KEY (object_id, grasp)
        );
        CREATE TABLE distributions (
          object_id INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
          grasp TEXT NOT NULL,
          probability REAL NOT NULL CHECK (probability > 0),
          PRIMARY KEY (object_id, grasp)
        );
      )sql",
      // 2: annotations (labels with the features seen), learned heads, per-model priors.
      R"sql(
        CREATE TABLE annotations (
          id INTEGER PRIMARY KEY,
          object_id INTEGER REFERENCES objects (id) ON DELETE SET NULL,
          object TEXT NOT NULL,
          grasp TEXT NOT NULL,
          subject TEXT NOT NULL,
          source TEXT NOT NULL,
          image_sha256 TEXT NOT NULL,
          created_at TEXT NOT NULL,
          feature_model TEXT NOT NULL,
          features BLOB,
          classifier TEXT NOT NULL,
          image BLOB
        );
        CREATE INDEX annotations_by_object ON annotations (object_id);
        CREATE INDEX annotations_by_model ON annotations (feature_model);
        CREATE TABLE learned_heads (
          version INTEGER PRIMARY KEY,
          base_model TEXT NOT NULL,
          created_at TEXT NOT NULL,
          labels TEXT NOT NULL,
          prior BLOB NOT NULL,
          mean BLOB NOT NULL,
          scale BLOB NOT NULL,
          weights BLOB NOT NULL,
          examples INTEGER NOT NULL,
          l2 REAL NOT NULL,
          cv_accuracy REAL NOT NULL,
          held_out_accuracy REAL NOT NULL,
          baseline_accuracy REAL NOT NULL
        );
        CREATE INDEX learned_heads_by_base ON learned_heads (base_model);
        CREATE TABLE model_priors (
          model TEXT NOT NULL,
          grasp TEXT NOT NULL,
          probability REAL NOT NULL CHECK (probability > 0),
          PRIMARY KEY (model, grasp)
        );
      )sql",
      // 3: every stored key recomputed by name_key() (the SQL function StoreConnection defines),
      // which now keeps non-ASCII letters and symbols: "über" was stored under "ber", "🍎apple"
      // under "apple". The new keys tell names apart at least as finely as the old (name_key.h), so
      // no two rows collide afterwards and none passes through a key another row still holds
      // (an old key is all ASCII letters and digits, and a new key of that form is the old key).
      // Names that the old keys merged and the new ones tell apart were never both stored: the
      // second was refused, or dropped as a duplicate alias, when it was written.
      R"sql(
        UPDATE objects SET key = name_key(name);
        UPDATE aliases SET key = name_key(alias);
      )sql",
      // 4: what each annotation is for (AnnotationPurpose); every earlier one counted toward its
      // object's affordance, which is what 'affordance' means.
      R"sql(
        ALTER TABLE annotations ADD COLUMN purpose TEXT NOT NULL DEFAULT 'affordance'
          CHECK (purpose IN ('affordance', 'training', 'evaluation'));
        CREATE INDEX annotations_by_purpose ON annotations (purpose);
      )sql",
      // 5: annotation ids are never reused. A plain INTEGER PRIMARY KEY hands a deleted last id to
      // the next row, so a client holding "annotation 17" could later delete someone else's; with
      // AUTOINCREMENT ids only grow (from the largest stored now: ids deleted before this
      // migration above it cannot be known). SQLite cannot add AUTOINCREMENT in place: the table
      // is copied.
      R"sql(
        CREATE TABLE annotations_v5 (
          id INTEGER PRIMARY KEY AUTOINCREMENT,
          object_id INTEGER REFERENCES objects (id) ON DELETE SET NULL,
          object TEXT NOT NULL,
          grasp TEXT NOT NULL,
          subject TEXT NOT NULL,
          source TEXT NOT NULL,
          image_sha256 TEXT NOT NULL,
          created_at TEXT NOT NULL,
          feature_model TEXT NOT NULL,
          features BLOB,
          classifier TEXT NOT NULL,
          image BLOB,
          purpose TEXT NOT NULL DEFAULT 'affordance'
            CHECK (purpose IN ('affordance', 'training', 'evaluation'))
        );
        INSERT INTO annotations_v5 (id, object_id, object, grasp, subject, source, image_sha256,
                                    created_at, feature_model, features, classifier, image, purpose)
          SELECT id, object_id, object, grasp, subject, source, image_sha256, created_at,
                 feature_model, features, classifier, image, purpose FROM annotations;
        DROP TABLE annotations;
        ALTER TABLE annotations_v5 RENAME TO annotations;
        CREATE INDEX annotations_by_object ON annotations (object_id);
        CREATE INDEX annotations_by_model ON annotations (feature_model);
        CREATE INDEX annotations_by_purpose ON annotations (purpose);
      )sql",
      // 6: each annotation's classifier p(g|i) as a JSON object ({"tripod":0.75}) rather than
      // "tripod=0.75;". Grasp ids hold no '=', ';' or '"', so the rewrite is textual. A row
      // whose rewrite is not valid JSON keeps its text, and reading it names the row.
      R"sql(
        UPDATE annotations SET classifier = converted FROM (
          SELECT id AS converted_id,
                 CASE WHEN classifier = '' THEN '{}'
                      ELSE '{"' || replace(replace(rtrim(classifier, ';'), '=', '":'), ';', ',"')
                           || '}' END AS converted
          FROM annotations)
        WHERE id = converted_id AND json_valid(converted);
      )sql",
      // 7: affordances per task of an object (p(g|o,t)): the same counts and distributions as the
      // object's own, under a task name unique within the object by its key.
      R"sql(
        CREATE TABLE tasks (
          id INTEGER PRIMARY KEY,
          object_id INTEGER NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
          key TEXT NOT NULL,
          name TEXT NOT NULL,
          revision INTEGER NOT NULL,
          UNIQUE (object_id, key)
        );
        CREATE TABLE task_counts (
          task_id INTEGER NOT NULL REFERENCES tasks (id) ON DELETE CASCADE,
          grasp TEXT NOT NULL,
          count REAL NOT NULL CHECK (count > 0),
          PRIMARY KEY (task_id, grasp)
        );
        CREATE TABLE task_distributions (
          task_id INTEGER NOT NULL REFERENCES tasks (id) ON DELETE CASCADE,
          grasp TEXT NOT NULL,
          probability REAL NOT NULL CHECK (probability > 0),
          PRIMARY KEY (task_id, grasp)
        );
      )sql",
      // 8: the task an annotation was grasped for ('' for none); a counted one adds to that task's
      // counts as well as its object's.
      R"sql(
        ALTER TABLE annotations ADD COLUMN task TEXT NOT NULL DEFAULT '';
      )sql",
      // 9: the features of the annotation's image mirrored left to right (NULL for none), which
      // training learns from beside the image's own.
      R"sql(
        ALTER TABLE annotations ADD COLUMN mirrored_features BLOB;
      )sql",
      // 10: whether the annotation's count is in its object's counts now. It was until a hand
      // replaced the counts, a rebuild left it out or the object was deleted; inferred as before.
      R"sql(
        ALTER TABLE annotations ADD COLUMN counted INTEGER NOT NULL DEFAULT 0;
        UPDATE annotations SET counted = 1 WHERE object_id IS NOT NULL AND purpose = 'affordance';
      )sql",
      // 11: whether the annotation's count is in its task's counts now, apart from its object's:
      // a hand may replace either. Inferred as the store used it before, from `counted`.
      R"sql(
        ALTER TABLE annotations ADD COLUMN task_counted INTEGER NOT NULL DEFAULT 0;
        UPDATE annotations SET task_counted = counted WHERE task <> '';
      )sql",
      // 12: a learned head taken out of service (DELETE /v1/models/head) is kept but not served.
      R"sql(
        ALTER TABLE learned_heads ADD COLUMN retired INTEGER NOT NULL DEFAULT 0;
      )sql",
  };
  return kMigrations;
}

}  // namespace grasp

namespace grasp {

const std::vector<std::string>& postgres_migrations() {
  // Types as SQLite stores them: REAL is a double (DOUBLE PRECISION, not PostgreSQL's 4-byte
  // REAL), BLOB is BYTEA, names compare byte for byte (COLLATE "C", as SQLite's BINARY) so lists
  // come back in the same order from either back end.
  static const std::vector<std::string> kMigrations = {
      // 1: schema 6 of the SQLite file, and the notifications.
      R"sql(
        CREATE TABLE schema_version (version INTEGER NOT NULL);
        INSERT INTO schema_version (version) VALUES (0);
        CREATE TABLE meta (
          key TEXT COLLATE "C" PRIMARY KEY,
          value BIGINT NOT NULL
        );
        INSERT INTO meta (key, value) VALUES ('revision', 0);
        CREATE TABLE objects (
          id BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY,
          key TEXT COLLATE "C" NOT NULL UNIQUE,
          name TEXT COLLATE "C" NOT NULL,
          revision BIGINT NOT NULL
        );
        CREATE TABLE aliases (
          key TEXT COLLATE "C" PRIMARY KEY,
          alias TEXT COLLATE "C" NOT NULL,
          object_id BIGINT NOT NULL REFERENCES objects (id) ON DELETE CASCADE
        );
        CREATE INDEX aliases_by_object ON aliases (object_id);
        CREATE TABLE counts (
          object_id BIGINT NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
          grasp TEXT COLLATE "C" NOT NULL,
          count DOUBLE PRECISION NOT NULL CHECK (count > 0),
          PRIMARY KEY (object_id, grasp)
        );
        CREATE TABLE distributions (
          object_id BIGINT NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
          grasp TEXT COLLATE "C" NOT NULL,
          probability DOUBLE PRECISION NOT NULL CHECK (probability > 0),
          PRIMARY KEY (object_id, grasp)
        );
        CREATE TABLE annotations (
          id BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
          object_id BIGINT REFERENCES objects (id) ON DELETE SET NULL,
          object TEXT COLLATE "C" NOT NULL,
          grasp TEXT COLLATE "C" NOT NULL,
          subject TEXT COLLATE "C" NOT NULL,
          source TEXT COLLATE "C" NOT NULL,
          image_sha256 TEXT NOT NULL,
          created_at TEXT NOT NULL,
          feature_model TEXT COLLATE "C" NOT NULL,
          features BYTEA,
          classifier TEXT NOT NULL,
          image BYTEA,
          purpose TEXT NOT NULL DEFAULT 'affordance'
            CHECK (purpose IN ('affordance', 'training', 'evaluation'))
        );
        CREATE INDEX annotations_by_object ON annotations (object_id);
        CREATE INDEX annotations_by_model ON annotations (feature_model);
        CREATE INDEX annotations_by_purpose ON annotations (purpose);
        CREATE INDEX annotations_by_source ON annotations (source);
        CREATE TABLE learned_heads (
          version INTEGER GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
          base_model TEXT COLLATE "C" NOT NULL,
          created_at TEXT NOT NULL,
          labels TEXT NOT NULL,
          prior BYTEA NOT NULL,
          mean BYTEA NOT NULL,
          scale BYTEA NOT NULL,
          weights BYTEA NOT NULL,
          examples BIGINT NOT NULL,
          l2 DOUBLE PRECISION NOT NULL,
          cv_accuracy DOUBLE PRECISION NOT NULL,
          held_out_accuracy DOUBLE PRECISION NOT NULL,
          baseline_accuracy DOUBLE PRECISION NOT NULL
        );
        CREATE INDEX learned_heads_by_base ON learned_heads (base_model);
        CREATE TABLE model_priors (
          model TEXT COLLATE "C" NOT NULL,
          grasp TEXT COLLATE "C" NOT NULL,
          probability DOUBLE PRECISION NOT NULL CHECK (probability > 0),
          PRIMARY KEY (model, grasp)
        );
        CREATE FUNCTION grasp_store_changed() RETURNS trigger LANGUAGE plpgsql AS $$
        BEGIN
          PERFORM pg_notify('grasp_store', TG_TABLE_NAME);
          RETURN NULL;
        END
        $$;
        CREATE TRIGGER meta_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON meta
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER objects_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON objects
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER aliases_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON aliases
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER counts_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON counts
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER distributions_changed
          AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON distributions
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER learned_heads_changed
          AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON learned_heads
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER model_priors_changed
          AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON model_priors
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
      )sql",
      // 2: SQLite's 7 and 8: affordances per task of an object, and the task of an annotation.
      R"sql(
        CREATE TABLE tasks (
          id BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY,
          object_id BIGINT NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
          key TEXT COLLATE "C" NOT NULL,
          name TEXT COLLATE "C" NOT NULL,
          revision BIGINT NOT NULL,
          UNIQUE (object_id, key)
        );
        CREATE TABLE task_counts (
          task_id BIGINT NOT NULL REFERENCES tasks (id) ON DELETE CASCADE,
          grasp TEXT COLLATE "C" NOT NULL,
          count DOUBLE PRECISION NOT NULL CHECK (count > 0),
          PRIMARY KEY (task_id, grasp)
        );
        CREATE TABLE task_distributions (
          task_id BIGINT NOT NULL REFERENCES tasks (id) ON DELETE CASCADE,
          grasp TEXT COLLATE "C" NOT NULL,
          probability DOUBLE PRECISION NOT NULL CHECK (probability > 0),
          PRIMARY KEY (task_id, grasp)
        );
        ALTER TABLE annotations ADD COLUMN task TEXT COLLATE "C" NOT NULL DEFAULT '';
        CREATE TRIGGER tasks_changed AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON tasks
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER task_counts_changed
          AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON task_counts
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
        CREATE TRIGGER task_distributions_changed
          AFTER INSERT OR UPDATE OR DELETE OR TRUNCATE ON task_distributions
          FOR EACH STATEMENT EXECUTE FUNCTION grasp_store_changed();
      )sql",
      // 3: SQLite's 9: the features of an annotation's image mirrored.
      R"sql(
        ALTER TABLE annotations ADD COLUMN mirrored_features BYTEA;
      )sql",
      // 4: SQLite's 10: whether the annotation's count is in its object's counts now.
      R"sql(
        ALTER TABLE annotations ADD COLUMN counted INTEGER NOT NULL DEFAULT 0;
        UPDATE annotations SET counted = 1 WHERE object_id IS NOT NULL AND purpose = 'affordance';
      )sql",
      // 5: SQLite's 11: whether the annotation's count is in its task's counts now.
      R"sql(
        ALTER TABLE annotations ADD COLUMN task_counted INTEGER NOT NULL DEFAULT 0;
        UPDATE annotations SET task_counted = counted WHERE task <> '';
      )sql",
      // 6: SQLite's 12: a learned head taken out of service.
      R"sql(
        ALTER TABLE learned_heads ADD COLUMN retired INTEGER NOT NULL DEFAULT 0;
      )sql",
  };
  return kMigrations;
}

}  // namespace grasp
