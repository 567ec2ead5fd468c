// The store's schema: its append-only list of migrations (docs/oak.md, "Schema").
#include <vector>

#include "oakink/repo/store.hpp"

namespace oakink::repo {

namespace {

// ---------------------------------------------------------------- schema

// Append-only: a released migration never changes. Migration 2 holds the Ink tables
// (interactions, contacts, handover pairs), referencing objects(id).
const std::vector<Migration>& builtin_migrations() {
  static const std::vector<Migration> m = {
      {1, "oak: objects, parts, phrases, user extensions of the taxonomy and vocabulary", R"SQL(
CREATE TABLE repository_info (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
-- User additions only; the built-in taxonomy and vocabulary live in the program.
CREATE TABLE categories (
  name       TEXT PRIMARY KEY,
  top_class  TEXT NOT NULL CHECK (top_class IN ('maniptool', 'functool')),
  synset     TEXT NOT NULL,
  definition TEXT NOT NULL,
  aliases    TEXT NOT NULL DEFAULT '[]',
  user       TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE TABLE phrases (
  name       TEXT PRIMARY KEY,
  kind       TEXT NOT NULL CHECK (kind IN ('function', 'hand-action')),
  toolkit    TEXT NOT NULL DEFAULT '',
  aliases    TEXT NOT NULL DEFAULT '[]',
  user       TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE TABLE objects (
  id            TEXT PRIMARY KEY,
  name          TEXT NOT NULL,
  category      TEXT NOT NULL,
  source        TEXT NOT NULL,
  scale         REAL NOT NULL,
  num_vertices  INTEGER NOT NULL,
  num_faces     INTEGER NOT NULL,
  extent_x      REAL NOT NULL,
  extent_y      REAL NOT NULL,
  extent_z      REAL NOT NULL,
  mesh_file     TEXT NOT NULL,
  generator     TEXT NOT NULL DEFAULT '',
  seed          INTEGER,
  params        TEXT NOT NULL DEFAULT '{}',
  imported_from TEXT NOT NULL DEFAULT '',
  user          TEXT NOT NULL DEFAULT '',
  created_at    TEXT NOT NULL
);
CREATE INDEX objects_by_category ON objects (category);
CREATE TABLE parts (
  object_id    TEXT NOT NULL REFERENCES objects (id) ON DELETE CASCADE,
  part_index   INTEGER NOT NULL,
  name         TEXT NOT NULL,
  num_vertices INTEGER NOT NULL,
  PRIMARY KEY (object_id, part_index),
  UNIQUE (object_id, name)
);
CREATE TABLE part_phrases (
  object_id  TEXT NOT NULL,
  part_index INTEGER NOT NULL,
  position   INTEGER NOT NULL,
  phrase     TEXT NOT NULL,
  PRIMARY KEY (object_id, part_index, position),
  FOREIGN KEY (object_id, part_index) REFERENCES parts (object_id, part_index) ON DELETE CASCADE
);
CREATE INDEX part_phrases_by_phrase ON part_phrases (phrase, object_id);
)SQL"},
      {2, "ink: interactions, contacts, handover pairs", R"SQL(
-- One hand on one object (ink::Interaction). hand_params: 61 little-endian float64
-- (pose 48 axis-angle rad, shape 10, tsl 3 m) in the object's canonical frame;
-- object_pose: 16 little-endian float64, row-major 4 x 4 (canonical -> world).
CREATE TABLE interactions (
  id                 TEXT PRIMARY KEY,
  object_id          TEXT NOT NULL REFERENCES objects (id),
  hand_side          TEXT NOT NULL CHECK (hand_side IN ('right', 'left')),
  hand_params        BLOB NOT NULL CHECK (length(hand_params) = 488),
  object_pose        BLOB NOT NULL CHECK (length(object_pose) = 128),
  intent             TEXT NOT NULL CHECK (intent IN ('use', 'hold', 'lift-up', 'hand-out', 'receive')),
  subject_id         TEXT NOT NULL DEFAULT '',
  grasp_id           TEXT NOT NULL DEFAULT '',
  provenance         TEXT NOT NULL CHECK (provenance IN ('recorded', 'synthesised', 'transferred', 'imported')),
  source_interaction TEXT NOT NULL DEFAULT '',
  provenance_path    TEXT NOT NULL DEFAULT '',
  source_sequence    TEXT NOT NULL DEFAULT '',
  settings           TEXT NOT NULL DEFAULT '{}',
  metrics            TEXT,
  review_status      TEXT NOT NULL DEFAULT 'pending' CHECK (review_status IN ('pending', 'accepted', 'rejected')),
  reviewer           TEXT NOT NULL DEFAULT '',
  reviewed_at        TEXT NOT NULL DEFAULT '',
  review_comment     TEXT NOT NULL DEFAULT '',
  user               TEXT NOT NULL DEFAULT '',
  created_at         TEXT NOT NULL
);
CREATE INDEX interactions_by_object ON interactions (object_id);
CREATE INDEX interactions_by_intent ON interactions (intent);
CREATE INDEX interactions_by_provenance ON interactions (provenance);
-- Contact on the object's vertices: region int8 (-1 none, 0..16) and contactness
-- little-endian float64 per vertex.
CREATE TABLE contacts (
  interaction_id TEXT PRIMARY KEY REFERENCES interactions (id) ON DELETE CASCADE,
  method         TEXT NOT NULL CHECK (method IN ('paper', 'tink')),
  num_points     INTEGER NOT NULL,
  region         BLOB NOT NULL CHECK (length(region) = num_points),
  contactness    BLOB NOT NULL CHECK (length(contactness) = 8 * num_points),
  computed_at    TEXT NOT NULL
);
CREATE TABLE handover_pairs (
  give_id    TEXT PRIMARY KEY REFERENCES interactions (id) ON DELETE CASCADE,
  receive_id TEXT NOT NULL UNIQUE REFERENCES interactions (id) ON DELETE CASCADE,
  object_id  TEXT NOT NULL REFERENCES objects (id),
  created_at TEXT NOT NULL
);
CREATE INDEX handover_pairs_by_object ON handover_pairs (object_id);
)SQL"},
      {3, "tink: mapped contacts of transferred interactions, review votes", R"SQL(
-- Tink's contact mapped onto the target: num_points points (3 little-endian float64 each,
-- m, canonical frame), region int8 (0..16) and contactness little-endian float64 per point.
CREATE TABLE mapped_contacts (
  interaction_id TEXT PRIMARY KEY REFERENCES interactions (id) ON DELETE CASCADE,
  method         TEXT NOT NULL,
  num_points     INTEGER NOT NULL,
  points         BLOB NOT NULL CHECK (length(points) = 24 * num_points),
  region         BLOB NOT NULL CHECK (length(region) = num_points),
  contactness    BLOB NOT NULL CHECK (length(contactness) = 8 * num_points),
  computed_at    TEXT NOT NULL
);
-- One vote per reviewer and interaction (a later vote replaces the earlier one).
CREATE TABLE review_votes (
  interaction_id TEXT NOT NULL REFERENCES interactions (id) ON DELETE CASCADE,
  reviewer       TEXT NOT NULL CHECK (reviewer <> ''),
  accept         INTEGER NOT NULL CHECK (accept IN (0, 1)),
  comment        TEXT NOT NULL DEFAULT '',
  voted_at       TEXT NOT NULL,
  PRIMARY KEY (interaction_id, reviewer)
);
)SQL"},
      {4, "gen: the provenance 'generated' (interactions rebuilt with the wider CHECK)", R"SQL(
-- SQLite's twelve-step table rebuild (sqlite.org/lang_altertable.html#otheralter), run with
-- foreign keys off so that dropping the old table cascades nowhere; the other tables'
-- REFERENCES interactions (id) clauses name the new table once it is renamed.
CREATE TABLE interactions_v4 (
  id                 TEXT PRIMARY KEY,
  object_id          TEXT NOT NULL REFERENCES objects (id),
  hand_side          TEXT NOT NULL CHECK (hand_side IN ('right', 'left')),
  hand_params        BLOB NOT NULL CHECK (length(hand_params) = 488),
  object_pose        BLOB NOT NULL CHECK (length(object_pose) = 128),
  intent             TEXT NOT NULL CHECK (intent IN ('use', 'hold', 'lift-up', 'hand-out', 'receive')),
  subject_id         TEXT NOT NULL DEFAULT '',
  grasp_id           TEXT NOT NULL DEFAULT '',
  provenance         TEXT NOT NULL CHECK (provenance IN ('recorded', 'synthesised', 'transferred', 'imported',
                                                        'generated')),
  source_interaction TEXT NOT NULL DEFAULT '',
  provenance_path    TEXT NOT NULL DEFAULT '',
  source_sequence    TEXT NOT NULL DEFAULT '',
  settings           TEXT NOT NULL DEFAULT '{}',
  metrics            TEXT,
  review_status      TEXT NOT NULL DEFAULT 'pending' CHECK (review_status IN ('pending', 'accepted', 'rejected')),
  reviewer           TEXT NOT NULL DEFAULT '',
  reviewed_at        TEXT NOT NULL DEFAULT '',
  review_comment     TEXT NOT NULL DEFAULT '',
  user               TEXT NOT NULL DEFAULT '',
  created_at         TEXT NOT NULL
);
INSERT INTO interactions_v4 SELECT * FROM interactions;
DROP TABLE interactions;
ALTER TABLE interactions_v4 RENAME TO interactions;
CREATE INDEX interactions_by_object ON interactions (object_id);
CREATE INDEX interactions_by_intent ON interactions (intent);
CREATE INDEX interactions_by_provenance ON interactions (provenance);
)SQL", true},
      {5, "review: perceptual survey ratings (1-5 per reviewer and interaction)", R"SQL(
-- The perceptual survey (paper supplementary D): a reviewer's 1-5 Likert answer to "the hand
-- is interacting naturally with the object"; a later answer of the same reviewer replaces
-- the earlier one.
CREATE TABLE survey_ratings (
  interaction_id TEXT NOT NULL REFERENCES interactions (id) ON DELETE CASCADE,
  reviewer       TEXT NOT NULL CHECK (reviewer <> ''),
  score          INTEGER NOT NULL CHECK (score BETWEEN 1 AND 5),
  rated_at       TEXT NOT NULL,
  PRIMARY KEY (interaction_id, reviewer)
);
)SQL"},
  };
  return m;
}

}  // namespace

const std::vector<Migration>& schema_migrations() { return builtin_migrations(); }

int latest_schema_version() { return schema_migrations().back().version; }

}  // namespace oakink::repo
