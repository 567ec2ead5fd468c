find_package(SQLite3 REQUIRED)
# The store holds Oak objects and (schema migration 2) Ink interactions, so repo depends on
# oak and ink; neither of them depends on repo.
oakink_add_module(repo SOURCES store.cpp schema.cpp interactions.cpp ratings.cpp review.cpp export.cpp importers.cpp copy.cpp DEPS oakink::oak oakink::ink PRIVATE_DEPS SQLite::SQLite3
  PACKAGES "SQLite3")
